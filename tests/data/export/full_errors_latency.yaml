# Export closure fixture (tests/study/test_export.cpp): errors the i2Nav format has no field for.
# The mpu6050 profile's every error (turn-on biases, scale factor, misalignment, g-sensitivity,
# full scale with its quantisation, rate random walk), the NEO-6's correlated GPS error, 2 %
# outliers of 15 m (the gate rejects them), a roof antenna 1.2 m ahead of and 1.4 m above the IMU
# and a 0.2 s GPS latency: fixes reach the filter 0.2 s after their time of validity, and 0.2 s
# is a fraction whose GPST calendar time reads back a fraction of a microsecond late (the case
# replay/replay.cpp's fix-to-epoch rule is for). One 20 s outage; the paper's 15-state model.
# ekf24 (GPS error and scale-factor states) and ekf33 (and g-sensitivity) are replayed too: their
# extra filter keys must round-trip.
name: export_full_errors_latency
start: {lat_deg: 30.093283, lon_deg: 31.376692, h_m: 101.4, azimuth_deg: 0}
alignment_s: 30
segments:
  - accelerate: {speed_mps: 12, accel_mps2: 1.5}
  - cruise: {duration_s: 40}
  - accelerate: {speed_mps: 6, accel_mps2: 1.5}
  - turn: {angle_deg: 90, radius_m: 15}
  - accelerate: {speed_mps: 12, accel_mps2: 1.5}
  - cruise: {duration_s: 60}
  - brake: {accel_mps2: 2}
  - wait: {duration_s: 10}
imu:
  profile: mpu6050
  rate_hz: 50
  gyro_rrw_dph_rth: 10
  accel_rrw_mg_rth: 0.05
gps:
  rate_hz: 1
  lever_arm_m: [0.0, 1.2, 1.4]
  latency_s: 0.2
  outliers: {rate: 0.02, size_m: 15}
  outages:
    - {start_s: 80, duration_s: 20}
trials: 10
seed: 13
filter:
  estimators: [ekf15_paper, ekf15_full, ekf24, ekf33, gps_only]
  azimuth: gps
