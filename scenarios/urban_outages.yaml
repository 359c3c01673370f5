# urban_outages: the consistency reference. A 10 minute town drive with turns, stops and GPS
# outages of 10, 30 and 60 s, in which the truth contains ONLY the errors the filter models, with
# the filter's own parameters: white sensor noise, first-order Gauss-Markov sensor biases and
# white GPS noise. No turn-on constant, scale factor, misalignment, g-sensitivity, quantisation or
# saturation, no correlated GPS error, outliers, latency or lever arm. A correctly implemented
# ekf15_full must therefore be consistent here: its NEES and NIS inside the chi-square bounds of
# references.md (Bar-Shalom ch. 5.4). The other estimators (ekf15_paper with the paper's
# simplified error model, ekf9_paper without sensor-error states, ins_only, gps_only) are compared
# on the same trials. urban_outages_full_errors.yaml drives the same route with every error.
#
# IMU truth: the mpu6050 profile's noise, with a gyro bias of 0.05 deg/s and the profile's
# accelerometer turn-on residual (1.1-1.3 mg, sim/imu_profiles.cpp) as Gauss-Markov biases with a
# 1 h correlation time: over an 11 minute run such a process is nearly the constant the real sensor
# has, but it is one the filter models exactly (its initial bias sigma is the GM sigma). 0.05 deg/s
# is what the at-rest calibration leaves on a warmed-up board: the ZRO temperature coefficient
# (0.16 deg/s per degC, datasheet) over the +-0.3 degC such a board drifts in minutes. Not the
# profile's 0.16 deg/s (a full 1 degC): as a 1 h Gauss-Markov process that sigma also implies an
# in-run wander of sigma sqrt(2 t / tau) = 0.03 deg/s (110 deg/h) per minute, far above the
# published bias instability (4-16 deg/h, references.md), and through the 60 s outage it drives the
# position-velocity error into a direction the linearised filter tracks 15 % too optimistically
# (measured: whole-state ANEES 16-18 against a 95 % upper bound of 15.8 for 200 trials).
# That case is not hidden: urban_outages_mpu6050.yaml is this file with the profile's 0.16 deg/s,
# the target the filter does not yet meet (its figures are in the README). This file stays the
# reference for "a correct filter on a truth it models": at 0.05 deg/s the same second-order
# effect is smaller but still measurable after the 60 s outage (whole-state trial-mean NEES
# +7 +- 2 % over its dof in the 40 s after GPS returns, 200 trials; README).
# The filter: section leaves the noise keys unset, so the filter copies these truth values (matched).
#
# Timing (from the scenario start; the drive is 60 s alignment + 600 s): outages on a straight
# at 12 m/s (10 s), across a corner with its slow-down (30 s), and across the rise, a corner and the
# re-acceleration (60 s), each after at least 60 s of GPS to reconverge.
# Work: 33 000 IMU epochs x 5 estimators x 200 trials = 33 M estimator-epochs (~33 s at 1 us).
name: urban_outages
description: >-
  Consistency reference: 10 min town drive, outages of 10, 30 and 60 s, truth errors limited to
  what the filter models (white noise, Gauss-Markov biases, white GPS noise).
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
  # Gauss-Markov biases: the calibrated residual (see the header), 1 h.
  gyro_turn_on_dps: 0
  accel_turn_on_mg: 0
  gyro_gm_sigma_dps: 0.05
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
  estimators: [ekf15_full, ekf15_paper, ekf9_paper, ins_only, gps_only]
  azimuth: gps   # from the GPS velocity once above alignment_speed_mps
