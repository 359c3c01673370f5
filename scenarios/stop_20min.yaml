# stop_20min: ten minutes of town driving, then twenty minutes parked with the engine off, then
# away again (issue 16). At rest GPS says nothing about heading and the z-gyro drift turns it
# freely: ekf15_full's heading drifts by its drift estimate's error times the stop, while the
# zero-rate update (ekf15_zupt, nav/zupt.hpp) measures that drift and should leave only the angle
# random walk, ARW sqrt(T) = 0.17 deg over 1200 s for the MPU-6050. The stop detector sees only the
# IMU: the road's roughness (vehicle: block) makes a moving car vibrate, as a real one does, and a
# parked car is still. The truth holds only errors the filter models (urban_outages' sizes).
name: stop_20min
description: >-
  Ten minutes of town driving, twenty minutes parked, then away: the heading drift at rest with
  and without the zero-velocity and zero-rate updates; the stop detector scored against the truth.
vehicle:
  slip_deg_per_g: 1.5
  slip_noise_mps: 0.03
  roughness_mps: 0.03
start: {lat_deg: 30.093283, lon_deg: 31.376692, h_m: 101.4, azimuth_deg: 0}
alignment_s: 60
segments:
  - accelerate: {speed_mps: 12, accel_mps2: 1.5}
  - cruise: {duration_s: 60}
  - accelerate: {speed_mps: 6, accel_mps2: 1.5}
  - turn: {angle_deg: 90, radius_m: 15}
  - accelerate: {speed_mps: 12, accel_mps2: 1.5}
  - cruise: {duration_s: 60}
  - brake: {accel_mps2: 2}
  - wait: {duration_s: 20}                         # lights
  - accelerate: {speed_mps: 12, accel_mps2: 1.5}
  - cruise: {duration_s: 40}
  - accelerate: {speed_mps: 6, accel_mps2: 1.5}
  - turn: {angle_deg: -90, radius_m: 15}
  - accelerate: {speed_mps: 12, accel_mps2: 1.5}
  - cruise: {duration_s: 120}
  - accelerate: {speed_mps: 6, accel_mps2: 1.5}
  - turn: {angle_deg: 90, radius_m: 15}
  - accelerate: {speed_mps: 12, accel_mps2: 1.5}
  - cruise: {duration_s: 60}
  - brake: {accel_mps2: 2}
  - wait: {duration_s: 1200}                       # parked
  - accelerate: {speed_mps: 12, accel_mps2: 1.5}
  - cruise: {duration_s: 60}
  - brake: {accel_mps2: 2}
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
trials: 200
seed: 21
filter:
  estimators: [ekf15_full, ekf15_zupt, ekf15_nhc_zupt]
  zupt: {window_s: 0.5, false_alarm: 0.01, max_speed_mps: 1}
  azimuth: gps
