# urban_outages_full_errors: the urban_outages drive and outages with every MPU-6050 error the
# sensor model knows, whether the filter models it or not, and correlated GPS error. Tests how far
# the filters' accuracy and consistency degrade from the consistency reference (urban_outages.yaml)
# when the truth is the real calibrated sensor: the turn-on bias as a true constant, scale factor,
# cross-axis misalignment and g-sensitivity residuals, quantisation at +-250 deg/s / +-2 g and
# saturation, rate random walk, and the NEO-6 receiver's time-correlated position error.
#
# The filter is told what this truth is, by the documented rule of sim/effective_error.hpp (no
# filter noise keys): its white noise is the profile's density with the quantisation added, and its
# Gauss-Markov bias states have the root-sum-square of every error they absorb as their sigma (gyro:
# the 0.16 deg/s turn-on residual, the 10 deg/h instability, the 0.1 deg/s/g g-sensitivity at the
# drive's specific force and the 0.2 % scale / 1 mrad misalignment at its rates, about 0.19 deg/s
# per axis; accelerometer: the 1.1-1.3 mg turn-on, 0.1 mg instability and 0.1 % scale / 1 mrad
# misalignment at 1 g, about 1.2-1.6 mg) and the truth's in-run driving noise as their Q, which
# makes tau = 2 sigma^2 / q long (days): the turn-on parts are constants. What the filter cannot
# follow is the part that moves with the motion (scale factor in turns, g-sensitivity and
# misalignment as the attitude changes against gravity) and the NEO-6's correlated position error,
# which the receiver's reported sigma treats as white: this file measures what that costs.
# Work: 33 000 IMU epochs x 10 filters x 200 trials = 66 M estimator-epochs.
name: urban_outages_full_errors
description: >-
  The urban_outages drive with every MPU-6050 error (modelled or not) and correlated GPS error.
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
  profile: mpu6050   # all of its errors (sim/imu_profiles.cpp)
  rate_hz: 50
  # Rate random walk: no published MPU-6050 figure; nominal consumer-MEMS levels that exercise the
  # term (over 11 min they add ~4 deg/h and ~0.02 mg, small beside the turn-on residual).
  gyro_rrw_dph_rth: 10
  accel_rrw_mg_rth: 0.05
gps:
  rate_hz: 1
  # The defaults are the NEO-6: 0.8 m white + 1.96 m Gauss-Markov (60 s) per horizontal axis,
  # 2.5 m CEP together; the receiver reports the combined sigma.
  outages:
    - {start_s: 205, duration_s: 10}
    - {start_s: 280, duration_s: 30}
    - {start_s: 490, duration_s: 60}
trials: 200
seed: 4
filter:
  # The larger layouts (nav/error_state.hpp): ekf18_gps carries the receiver's Gauss-Markov error as
  # states, ekf21_sf the scale factors, ekf24 both, ekf27_gs the GPS error and the g-sensitivity,
  # ekf33 all of those, ekf48 also the misalignments and the gyro's in-run drift, iekf48 its
  # invariant error.
  estimators: [ekf15_full, ekf18_gps, ekf21_sf, ekf24, ekf27_gs, ekf33, ekf48, iekf48, ekf15_paper, ekf9_paper, ins_only, gps_only]
  azimuth: gps
