# unknown_heading: a start with no idea of the heading (issue 15). The filter levels at rest as
# usual, but its initial azimuth is drawn uniformly in +-180 deg per trial and it is told so (the
# uniform's 1-sigma, 104 deg, as its heading variance: `filter.azimuth: unknown`). A car that then
# drives makes heading observable only through its accelerations: the first turns and speed
# changes. Tests whether a filter recovers from a heading error far outside any small-angle
# linearisation: the standard EKF's F rotates the specific force by the wrong heading, the
# invariant EKF's does not (nav/invariant_error.hpp).
#
# Timing (from the start; 30 s alignment): a first minute of town driving with two corners and two
# speed changes (t = 30-90 s: the 60 s in which the heading must converge to 3 deg), then the
# urban_outages errors and a 30 s outage on a later straight to check the consistency after.
# Truth: the errors the filter models at urban_outages' size (0.05 deg/s gyro bias), so any
# inconsistency is the filter's.
# Estimators: the paper's EKF, its observability-constrained variant and the invariant EKF alone,
# then the standard and the invariant EKF each with the heading-hypothesis bank (*_gsf,
# nav/yaw_bank.hpp), all on the same trials.
# Work: 16 000 IMU epochs x 5 estimators x 200 trials = 16 M estimator-epochs (~6 s on 2 cores).
name: unknown_heading
description: >-
  Levelled at rest, initial azimuth uniform in +-180 deg (the filter told so), then a minute of
  town driving with corners; errors the filter models.
start: {lat_deg: 30.093283, lon_deg: 31.376692, h_m: 101.4, azimuth_deg: 0}
alignment_s: 30
segments:
  - accelerate: {speed_mps: 8, accel_mps2: 1.5}    # t = 30-35 s
  - cruise: {duration_s: 8}
  - turn: {angle_deg: 90, radius_m: 20}            # t = 43-47 s, 3.2 m/s^2 lateral
  - accelerate: {speed_mps: 12, accel_mps2: 1.0}
  - cruise: {duration_s: 15}
  - accelerate: {speed_mps: 6, accel_mps2: 1.5}
  - turn: {angle_deg: -90, radius_m: 15}           # t = 74-78 s
  - accelerate: {speed_mps: 12, accel_mps2: 1.5}
  - cruise: {duration_s: 60}                       # t = 82-142 s
  - accelerate: {speed_mps: 6, accel_mps2: 1.5}
  - turn: {angle_deg: 90, radius_m: 15}
  - accelerate: {speed_mps: 12, accel_mps2: 1.5}
  - cruise: {duration_s: 80}                       # the 30 s outage at t = 200 s
  - brake: {accel_mps2: 2}
  - wait: {duration_s: 20}
imu:
  profile: mpu6050
  rate_hz: 50
  # As urban_outages: Gauss-Markov biases (gyro 0.05 deg/s, 1 h), the profile's white noise.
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
    - {start_s: 200, duration_s: 30}
trials: 200
seed: 16
filter:
  estimators: [ekf15_full, ekf15_oc, iekf15, ekf15_gsf, iekf15_gsf]
  azimuth: unknown
