# highway_1h: an hour on a motorway with long straights, where heading and the z-gyro bias are
# not observable (issue 15). At constant speed on a straight the specific force is gravity alone,
# so a heading error leaves no trace in the GPS velocity or position: a filter may only keep its
# heading sigma, never shrink it, until the next turn or speed change. A filter linearised at its
# own estimate can gain spurious heading information there (false observability); the heading NEES
# (1 dof) and the largest |heading error| / sigma per trial show it.
#
# The truth holds only errors the filter models (white noise, Gauss-Markov biases, white GPS
# noise), at urban_outages' size: the gyro bias 0.05 deg/s (180 deg/h, 1 h), so any inconsistency
# is the filter's. No lever arm and no latency: the heading can be learnt only from accelerations.
# With the MPU-6050 profile's 0.16 deg/s the z bias alone turns the heading by up to 136 deg over
# one straight, far outside any linearisation; that case's figures are in the README (measured
# with gyro_gm_sigma_dps: 0.16), not a scenario of its own.
#
# Timing (from the start; 60 s alignment): on-ramp to 30 m/s (t = 60-86 s), straights of 850 s at
# 30 m/s (25.5 km each) joined by two 1 km radius curves and one speed change, and 60 s outages
# after a long straight (t = 900 s, heading least known), just after a curve (t = 1820 s) and in
# the middle of the last straight (t = 3000 s), each with at least 10 minutes of GPS before the next.
# Work: 183 000 IMU epochs x 4 estimators x 200 trials = 146 M estimator-epochs (~40 s on 2 cores).
name: highway_1h
description: >-
  One hour at motorway speed on 850 s straights joined by two curves; 60 s outages after a long
  straight, after a curve and mid-straight; MPU-6050 noise with a 0.05 deg/s gyro bias, every error
  one the filter models.
start: {lat_deg: 30.093283, lon_deg: 31.376692, h_m: 101.4, azimuth_deg: 60}
alignment_s: 60
segments:
  - accelerate: {speed_mps: 30, accel_mps2: 1.2}   # on-ramp, t = 60-86 s
  - cruise: {duration_s: 850}                       # t = 86-936 s: outage 900-960 s at its end
  - cruise: {duration_s: 40}
  - turn: {angle_deg: 90, radius_m: 1000}           # 0.9 m/s^2 lateral, 52 s, t = 976-1028 s
  - cruise: {duration_s: 850}                       # t = 1028-1878 s: outage 1820-1880 s
  - accelerate: {speed_mps: 20, accel_mps2: 0.5}    # traffic, t = 1878-1898 s
  - cruise: {duration_s: 120}
  - accelerate: {speed_mps: 30, accel_mps2: 0.5}    # t = 2018-2038 s
  - turn: {angle_deg: -60, radius_m: 1000}          # t = 2038-2073 s
  - cruise: {duration_s: 1450}                      # t = 2073-3523 s: outage 3000-3060 s
  - accelerate: {speed_mps: 15, accel_mps2: 1.5}    # off-ramp
  - brake: {accel_mps2: 1.5}
  - wait: {duration_s: 60}
imu:
  profile: mpu6050
  rate_hz: 50
  # Gauss-Markov biases, 1 h: the gyro at urban_outages' 0.05 deg/s, the accelerometer at the
  # profile's turn-on residual; the profile's white noise; nothing else.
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
  gyro_full_scale_dps: 0   # no saturation, no quantisation
  accel_full_scale_g: 0
gps:
  rate_hz: 1
  pos_sigma_h_m: 2.12
  pos_sigma_v_m: 4.24
  vel_sigma_mps: 0.1
  gm_sigma_h_m: 0
  gm_sigma_v_m: 0
  outages:
    - {start_s: 900, duration_s: 60}
    - {start_s: 1820, duration_s: 60}
    - {start_s: 3000, duration_s: 60}
trials: 200
seed: 15
filter:
  estimators: [ekf15_full, ekf15_oc, iekf15, gps_only]
  azimuth: gps   # from the GPS velocity once above alignment_speed_mps
