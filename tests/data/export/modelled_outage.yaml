# Export closure fixture (tests/study/test_export.cpp): tests/report/short_drive.yaml's drive (30 s
# alignment, 150 s town drive with a corner) with one 30 s GPS outage across the corner, truth
# errors the filter models (mpu6050 noise and Gauss-Markov biases, white GPS noise of the NEO-6's
# 2.5 m CEP = 2.12 m per axis, references.md). ekf15_full and ekf9_paper beside the two the replay
# cannot run.
name: export_modelled_outage
start: {lat_deg: 30.093283, lon_deg: 31.376692, h_m: 101.4, azimuth_deg: 0}
alignment_s: 30
segments:
  - accelerate: {speed_mps: 12, accel_mps2: 1.5}
  - cruise: {duration_s: 40}
  - accelerate: {speed_mps: 6, accel_mps2: 1.5}
  - turn: {angle_deg: 90, radius_m: 15}            # about t = 85-90 s: inside the outage
  - accelerate: {speed_mps: 12, accel_mps2: 1.5}
  - cruise: {duration_s: 60}
  - brake: {accel_mps2: 2}
  - wait: {duration_s: 10}
imu:
  profile: mpu6050
  rate_hz: 50
  gyro_turn_on_dps: 0
  accel_turn_on_mg: 0
  gyro_gm_sigma_dps: 0.05
  gyro_gm_tau_s: 3600
  accel_gm_sigma_mg: [1.12, 1.12, 1.32]
  accel_gm_tau_s: 3600
  gyro_scale_factor_ppm: 0
  accel_scale_factor_ppm: 0
  gyro_misalignment_mrad: 0
  accel_misalignment_mrad: 0
  gyro_g_sensitivity_dps_per_g: 0
  gyro_full_scale_dps: 0
  accel_full_scale_g: 0
gps:
  rate_hz: 1
  pos_sigma_h_m: 2.12
  pos_sigma_v_m: 4.24
  vel_sigma_mps: 0.1
  gm_sigma_h_m: 0
  gm_sigma_v_m: 0
  outages:
    - {start_s: 75, duration_s: 30}
trials: 10
seed: 11
filter:
  estimators: [ins_only, ekf15_full, ekf9_paper, gps_only]
  azimuth: gps
