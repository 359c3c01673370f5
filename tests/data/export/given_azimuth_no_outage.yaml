# Export closure fixture (tests/study/test_export.cpp): the drive of modelled_outage.yaml without
# a GPS outage, the azimuth given (1 deg, drawn per trial) instead of taken from the GPS course,
# the paper's 9-state filter and a covariance decimation of 5.
name: export_given_azimuth_no_outage
start: {lat_deg: 30.093283, lon_deg: 31.376692, h_m: 101.4, azimuth_deg: 30}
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
  gyro_turn_on_dps: 0
  accel_turn_on_mg: 0
  gyro_scale_factor_ppm: 0
  accel_scale_factor_ppm: 0
  gyro_misalignment_mrad: 0
  accel_misalignment_mrad: 0
  gyro_g_sensitivity_dps_per_g: 0
gps:
  rate_hz: 1
trials: 10
seed: 12
filter:
  estimators: [ekf9_paper, ekf15_full]
  azimuth: given
  azimuth_sigma_deg: 1
  covariance_decimation: 5
