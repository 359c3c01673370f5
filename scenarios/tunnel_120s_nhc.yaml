# tunnel_120s_nhc: the same tunnel in the car of urban_outages_nhc (cornering slip, random slip and
# roughness, rocking at rest, the IMU 1 deg pitched and 2 deg yawed, calibrated) with its wheel odometer: the drift
# at the tunnel exit of the land-vehicle aids (issue 16) beside ekf15_full's.
# The drive of tunnel_120s: a 120 s tunnel at 20 m/s with a curve and a slow-down inside, and multipath
# outliers on the GPS. Tests a long outage (2.4 km without GPS; the consumer-MEMS anchor of
# references.md, 40-90 m at 60 s, grows roughly with the cube of the outage: hundreds of metres at
# 120 s) and the recovery after it: the first fixes after the exit carry innovations of that size,
# which the chi-square gate must accept because the filter's covariance has grown with them, while
# it still rejects the 15 m multipath outliers (about one fix in 50, anywhere in the run).
name: tunnel_120s_nhc
description: >-
  120 s tunnel at 20 m/s with a curve and a slow-down inside, GPS outliers, in a car that slips and
  bounces; NHC and wheel odometer against ekf15_full.
vehicle:
  slip_deg_per_g: 1.5
  slip_noise_mps: 0.03
  slip_noise_tau_s: 1
  roughness_mps: 0.03
  roughness_tau_s: 0.2
  idle_mps: 0.002
  idle_tau_s: 1
  mounting_error_deg: [0, 1, 2]
odometer:
  rate_hz: 10
  wheel_radius_m: 0.31
  pulses_per_rev: 96
  scale_factor_sigma_pct: 0.5
  speed_noise_mps: 0.02
  dropout_probability: 0.01
start: {lat_deg: 30.093283, lon_deg: 31.376692, h_m: 101.4, azimuth_deg: 120}
alignment_s: 60
segments:
  - accelerate: {speed_mps: 20, accel_mps2: 1.5}    # t = 60-74 s
  - cruise: {duration_s: 60}
  - turn: {angle_deg: 30, radius_m: 500}
  - cruise: {duration_s: 90}                        # t = 148-238 s: enters the tunnel at 200 s
  - climb: {grade_pct: -4, duration_s: 20}          # down into it
  - turn: {angle_deg: -45, radius_m: 400}           # inside the tunnel
  - accelerate: {speed_mps: 12, accel_mps2: 1.0}    # traffic inside the tunnel
  - cruise: {duration_s: 20}
  - accelerate: {speed_mps: 20, accel_mps2: 1.0}
  - climb: {grade_pct: 4, duration_s: 20}           # up out of it, t = 313-333 s: exit at 320 s
  - cruise: {duration_s: 100}
  - turn: {angle_deg: 20, radius_m: 300}
  - cruise: {duration_s: 30}
  - brake: {accel_mps2: 2}
  - wait: {duration_s: 15}
imu:
  profile: mpu6050
  rate_hz: 50
gps:
  rate_hz: 1
  outages:
    - {start_s: 200, duration_s: 120}
  outliers: {rate: 0.02, size_m: 15}   # about one multipath fix in 50
trials: 200
seed: 8
filter:
  estimators: [ekf15_full, ekf15_nhc, ekf16_odo_nhc, gps_only]
  nhc: {rate_hz: 10, mounting_rpy_deg: [0, 1, 2]}
  azimuth: gps
