# Input of the replay memory figure (issue 13, README "Measured figures"): a 760 s drive at a
# 100 Hz IMU with one 600 s GPS outage, exported by `insmc export` (truth.nav at every IMU epoch,
# i.e. a 100 Hz reference) and replayed:
#   build/insmc export bench/replay_memory_100hz.yaml --trial 0 --out /tmp/mem
#   /usr/bin/time -v build/insmc replay --config /tmp/mem/replay.yaml --out /tmp/mem/replay
# Not a consistency scenario: the truth is urban_outages' modelled errors, the drive long straights.
name: replay_memory_100hz
description: 100 Hz IMU and reference, one 600 s outage (replay memory figure)
start: {lat_deg: 30.093283, lon_deg: 31.376692, h_m: 101.4, azimuth_deg: 0}
alignment_s: 60
segments:
  - accelerate: {speed_mps: 12, accel_mps2: 1.5}
  - cruise: {duration_s: 200}
  - accelerate: {speed_mps: 6, accel_mps2: 1.5}
  - turn: {angle_deg: 90, radius_m: 15}
  - accelerate: {speed_mps: 12, accel_mps2: 1.5}
  - cruise: {duration_s: 300}
  - turn: {angle_deg: -90, radius_m: 30}
  - cruise: {duration_s: 170}
imu:
  profile: mpu6050
  rate_hz: 100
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
    - {start_s: 140, duration_s: 600}
trials: 1
seed: 13
filter:
  estimators: [ekf15_full]
  azimuth: gps
