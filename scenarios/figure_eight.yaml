# figure_eight: six figure-eights (a right-hand and a left-hand 25 m circle each) at 8 m/s, with
# a 20 s GPS outage spanning one circle. Tests heading and z-gyro bias estimation under
# sustained yaw rate (18 deg/s, 2.6 m/s^2 lateral), the gyro scale-factor residual (0.2 %: 0.7 deg
# of heading per circle) that cancels over a right and a left circle but not within one, and the
# accelerometer misalignment under steady lateral acceleration.
# Work: 19 100 IMU epochs x 5 estimators x 100 trials = 9.6 M estimator-epochs.
name: figure_eight
description: >-
  Six figure-eights of 25 m radius at 8 m/s, with a 20 s outage spanning one circle.
start: {lat_deg: 30.093283, lon_deg: 31.376692, h_m: 101.4, azimuth_deg: 90}
alignment_s: 60
segments:
  - accelerate: {speed_mps: 8, accel_mps2: 1.0}     # t = 60-69 s
  - cruise: {duration_s: 20}
  # Each circle: 360 deg at 8 / 25 = 0.32 rad/s, 20.6 s.
  - turn: {angle_deg: 360, radius_m: 25}
  - turn: {angle_deg: -360, radius_m: 25}
  - turn: {angle_deg: 360, radius_m: 25}
  - turn: {angle_deg: -360, radius_m: 25}
  - turn: {angle_deg: 360, radius_m: 25}
  - turn: {angle_deg: -360, radius_m: 25}           # t = 192-213 s: the 20 s outage
  - turn: {angle_deg: 360, radius_m: 25}
  - turn: {angle_deg: -360, radius_m: 25}
  - turn: {angle_deg: 360, radius_m: 25}
  - turn: {angle_deg: -360, radius_m: 25}
  - turn: {angle_deg: 360, radius_m: 25}
  - turn: {angle_deg: -360, radius_m: 25}
  - cruise: {duration_s: 20}
  - brake: {accel_mps2: 1.5}
  - wait: {duration_s: 20}
imu:
  profile: mpu6050
  rate_hz: 50
gps:
  rate_hz: 1
  outages:
    - {start_s: 193, duration_s: 20}
trials: 100
seed: 6
filter:
  estimators: [ekf15_full, ekf15_paper, ekf9_paper, ins_only, gps_only]
  azimuth: gps
