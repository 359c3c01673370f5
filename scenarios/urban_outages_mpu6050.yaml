# urban_outages_mpu6050: urban_outages.yaml with the MPU-6050's gyro bias at the profile's size. The
# same drive, outages, seed and matched filter; the truth still holds only errors the filter
# models (white noise, Gauss-Markov biases, white GPS noise), but the gyro bias is the 0.16 deg/s
# of the mpu6050 profile (sim/imu_profiles.cpp: the ZRO temperature coefficient times 1 degC)
# instead of urban_outages' 0.05 deg/s. It is NOT tuned to pass. With today's ekf15_full the
# filter is measurably optimistic in and after the 60 s outage: the x/y gyro-bias wander drives the
# tilt to about 1 deg RMS, the gravity leak -g <theta^2> / 2 is second order and not in the
# linearised model, and after GPS returns the update leaves a systematic accel-z bias error. It is
# the target a later filter (issue 15: invariant EKF, second-order or Q-inflation mitigations) must
# meet; the README gives its measured figures.
#
# Timing (from the scenario start; the drive is 60 s alignment + 600 s): outages on a straight
# at 12 m/s (10 s), across a corner with its slow-down (30 s), and across the rise, a corner and the
# re-acceleration (60 s), each after at least 60 s of GPS to reconverge.
# Estimators: ekf15_so is ekf15_full with the second-order tilt term of the vertical channel
# (nav/filter_config.hpp), the mitigation of that gravity leak.
# Work: 33 000 IMU epochs x 7 estimators x 200 trials = 46 M estimator-epochs (~30 s on 2 cores).
name: urban_outages_mpu6050
description: >-
  urban_outages with the MPU-6050 profile's 0.16 deg/s gyro bias (Gauss-Markov, 1 h), every error
  the filter models at the datasheet's size; a target the paper's EKF does not yet meet.
start: {lat_deg: 30.093283, lon_deg: 31.376692, h_m: 101.4, azimuth_deg: 0}
alignment_s: 60
# A 5.5 km town loop at 12-13 m/s: six 90 deg corners (slowing to 6 m/s, 15 m radius, 2.4 m/s^2
# lateral), three stops at lights, one 4 % rise.
segments:
  - accelerate: {speed_mps: 12, accel_mps2: 1.5}   # t = 60-69 s
  - cruise: {duration_s: 45}
  - accelerate: {speed_mps: 6, accel_mps2: 1.5}    # slow down for the corner
  - turn: {angle_deg: 90, radius_m: 15}            # t = 119-124 s, now heading east
  - accelerate: {speed_mps: 12, accel_mps2: 1.5}
  - cruise: {duration_s: 30}
  - brake: {accel_mps2: 2}
  - wait: {duration_s: 20}                         # lights, t = 166-186 s
  - accelerate: {speed_mps: 12, accel_mps2: 1.5}
  - cruise: {duration_s: 40}                       # t = 195-235 s: the 10 s outage
  - accelerate: {speed_mps: 6, accel_mps2: 1.5}
  - turn: {angle_deg: -90, radius_m: 15}           # left, t = 240-245 s
  - accelerate: {speed_mps: 13, accel_mps2: 1.5}
  - cruise: {duration_s: 35}
  - accelerate: {speed_mps: 6, accel_mps2: 1.5}    # t = 286-291 s
  - turn: {angle_deg: 90, radius_m: 15}            # t = 291-296 s: inside the 30 s outage
  - accelerate: {speed_mps: 12, accel_mps2: 1.5}
  - cruise: {duration_s: 50}
  - brake: {accel_mps2: 2}
  - wait: {duration_s: 25}                         # lights, t = 358-383 s
  - accelerate: {speed_mps: 12, accel_mps2: 1.5}
  - cruise: {duration_s: 30}
  - accelerate: {speed_mps: 6, accel_mps2: 1.5}
  - turn: {angle_deg: 90, radius_m: 15}            # t = 427-432 s, now heading south
  - accelerate: {speed_mps: 12, accel_mps2: 1.5}
  - cruise: {duration_s: 40}
  - climb: {grade_pct: 4, duration_s: 20}          # t = 477-497 s, 9.1 m up
  - cruise: {duration_s: 20}
  - accelerate: {speed_mps: 6, accel_mps2: 1.5}
  - turn: {angle_deg: -90, radius_m: 15}           # left, t = 522-527 s: inside the 60 s outage
  - accelerate: {speed_mps: 12, accel_mps2: 1.5}
  - cruise: {duration_s: 40}
  - brake: {accel_mps2: 2}
  - wait: {duration_s: 20}                         # lights, t = 579-599 s
  - accelerate: {speed_mps: 10, accel_mps2: 1.5}
  - cruise: {duration_s: 30}
  - brake: {accel_mps2: 2}
  - wait: {duration_s: 17.365}                     # parked until t = 660 s
imu:
  profile: mpu6050
  rate_hz: 50
  # Gauss-Markov biases, 1 h: the gyro at the profile's 0.16 deg/s, the accelerometer at the
  # profile's turn-on residual (1.1-1.3 mg).
  gyro_turn_on_dps: 0
  accel_turn_on_mg: 0
  gyro_gm_sigma_dps: 0.16
  gyro_gm_tau_s: 3600
  accel_gm_sigma_mg: [1.12, 1.12, 1.32]
  accel_gm_tau_s: 3600
  # Nothing the filter does not model.
  gyro_scale_factor_ppm: 0
  accel_scale_factor_ppm: 0
  gyro_misalignment_mrad: 0
  accel_misalignment_mrad: 0
  gyro_g_sensitivity_dps_per_g: 0
  gyro_full_scale_dps: 0   # no saturation, no quantisation
  accel_full_scale_g: 0
gps:
  rate_hz: 1
  # The NEO-6's 2.5 m CEP (2.12 m per axis, references.md) as white noise; vertical twice that.
  pos_sigma_h_m: 2.12
  pos_sigma_v_m: 4.24
  vel_sigma_mps: 0.1
  gm_sigma_h_m: 0
  gm_sigma_v_m: 0
  outages:
    - {start_s: 205, duration_s: 10}
    - {start_s: 280, duration_s: 30}
    - {start_s: 490, duration_s: 60}
trials: 200
seed: 3
filter:
  estimators: [ekf15_full, iekf15, ekf15_so, ekf15_paper, ekf9_paper, ins_only, gps_only]
  azimuth: gps   # from the GPS velocity once above alignment_speed_mps
