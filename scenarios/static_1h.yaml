# static_1h: one hour at rest. Tests long-term filter behaviour without motion: the tilt and
# horizontal gyro biases are observable through the stationary GPS position and velocity, the
# heading and z-gyro bias are not (no horizontal acceleration), so the filter's heading sigma must
# grow with the z-gyro bias sigma while its NEES stays bounded; INS-only shows the Schuler-bounded
# horizontal drift (84 min period) of a 0.19 deg/s tilt-rate error over most of a period, and the
# unbounded vertical channel. The NEO-6's correlated GPS error (60 s) looks like a slow wander.
# Work: 180 000 IMU epochs x 5 estimators x 20 trials = 18 M estimator-epochs.
name: static_1h
description: >-
  One hour stationary: bias observability at rest, unobservable heading, Schuler-bounded INS drift.
start: {lat_deg: 30.093283, lon_deg: 31.376692, h_m: 101.4, azimuth_deg: 0}
alignment_s: 60
segments:
  - wait: {duration_s: 3540}
imu:
  profile: mpu6050
  rate_hz: 50
gps:
  rate_hz: 1
trials: 20
seed: 7
filter:
  estimators: [ekf15_full, ekf15_paper, ekf9_paper, ins_only, gps_only]
  # The vehicle never moves, so no GPS azimuth: given to 1 deg (a surveyed parking direction).
  azimuth: given
  azimuth_sigma_deg: 1
