# Export closure fixture of the land-vehicle aids (tests/study/test_export.cpp): modelled_outage's
# drive and sensors in urban_outages_nhc's car (cornering slip, random slip and roughness per trial,
# rocking at rest, the IMU 1 deg pitched and 2 deg yawed, calibrated), with a 10 s stop at the
# end. The replay of
# an exported trial must run the NHC, the stop detector and the wheel odometer (read from the
# exported odometer.csv) as the trial did.
name: export_nhc_zupt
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
  estimators: [ekf15_full, ekf15_nhc_zupt, ekf17_nhc, ekf19_nhc, ekf16_odo_nhc]
  nhc: {rate_hz: 10, mounting_rpy_deg: [0, 1, 2]}
  azimuth: gps
