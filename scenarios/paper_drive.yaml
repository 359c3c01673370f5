# paper_drive: the paper's experiment (Marei & Ibrahim, section 3.2 and Table 1). Tests that the
# INS/GPS filters end where GPS does while the free-inertial (INS-only) solution drifts tens of km,
# as the paper's MPU-6050 did.
#
# The drive. From the paper's start (lat 30.093283, lon 31.376692, h 101.4 m) to its end point
# (lat 30.094885, lon 31.376750, h 94.2 m), which is E 5.59 m, N 177.59 m, U -7.20 m from the start
# (WGS-84, nav::earth::enuOffset): 177.68 m along azimuth 1.803 deg. The paper gives no path, so the
# car drives straight along that azimuth at 3 m/s (a campus road) in three legs with two stops,
# and the 7.2 m of descent are three -6.04 % slopes. Flat-earth kinematics of the segments, with
# each speed change lasting |dv|/a + jerk_time (the truth generator's ramps):
#   each leg: accelerate 0 -> 3 m/s at 0.6 m/s^2 (6 s, 9 m) + slope + brake at 0.75 m/s^2 (5 s, 7.5 m)
#   slopes of 14, 14 and 14.8 s at 3 m/s: 128.4 m along the road, 128.2 m horizontal; the grade
#   ramps in and out over 1 s each, so the drop is 3 m/s * 0.0604 * (13 + 13 + 13.8) s = 7.2 m
#   horizontal total 3 * 16.5 m + 128.2 m = 177.7 m. sim::planDrive integrates the same segments to
#   E 5.59, N 177.60, U -7.20 m, 1 cm from the paper's end; tests/sim/test_scenario_io.cpp checks
#   that, and the truth generator's own profile, against the paper's end point.
# Timing: 60 s alignment, then 170 s: 33 s of speed changes, 42.8 s of slopes, stops of 30 s and
# 30 s, 34.2 s parked at the end.
#
# Why INS-only drifts tens of km (Table 1: it ended at lat 30.32560, lon 31.55968, 25.6 km north
# and 17.6 km east of the true end, 31.1 km). With the mpu6050 profile (sim/imu_profiles.cpp) the
# at-rest x/y gyro bias is the residual turn-on bias 0.16 deg/s root-sum-squared with the
# g-sensitivity 0.1 deg/s/g x 1 g: 0.189 deg/s = 3.29e-3 rad/s per axis; the 11 deg/h Gauss-Markov
# drift and the 0.3 deg/sqrt(h) angle random walk are small beside it. A tilt error growing at
# eps rad/s leaks gravity into the horizontal channels: dp = g eps T^3 / 6 per axis (Schuler period
# 84 min: the cubic holds to 0.2 % at 170 s). The accelerometer bias (1.1 mg turn-on, 1 mg from
# misalignment) is absorbed by the levelling at the end of the alignment, and would add only
# 0.5 b T^2 = 0.2 km anyway. Free inertial from the end of the alignment, T = 170 s:
# sigma = 9.79 m/s^2 * 3.29e-3 rad/s * (170 s)^3 / 6 = 26 km per axis, so the horizontal miss is
# Rayleigh distributed with median 31 km and 90 % of the trials between 8.5 and 65 km: the
# paper's 31.1 km is a typical outcome. (An INS-only solution free from t = 0 runs 230 s: x 2.5.)
name: paper_drive
description: >-
  The paper's 178 m drive north with a 7.2 m descent, MPU-6050 at 50 Hz, GPS at 1 Hz;
  INS-only drifts tens of km, the integrated filters follow GPS.
start: {lat_deg: 30.093283, lon_deg: 31.376692, h_m: 101.4, azimuth_deg: 1.803}
alignment_s: 60
segments:
  - accelerate: {speed_mps: 3, accel_mps2: 0.6}
  - climb: {grade_pct: -6.04, duration_s: 14}
  - brake: {accel_mps2: 0.75}
  - wait: {duration_s: 30}
  - accelerate: {speed_mps: 3, accel_mps2: 0.6}
  - climb: {grade_pct: -6.04, duration_s: 14}
  - brake: {accel_mps2: 0.75}
  - wait: {duration_s: 30}
  - accelerate: {speed_mps: 3, accel_mps2: 0.6}
  - climb: {grade_pct: -6.04, duration_s: 14.8}
  - brake: {accel_mps2: 0.75}
  - wait: {duration_s: 34.2}
imu:
  profile: mpu6050  # calibrated as the paper describes
  rate_hz: 50       # the paper's 20 ms
gps:
  rate_hz: 1        # the paper's 1 s; noise: the NEO-6 defaults
# 11 500 IMU epochs x 11 filters x 300 trials = 38 M estimator-epochs (~38 s at 1 us each).
trials: 300
seed: 20180611
filter:
  estimators: [ins_only, gps_only, ekf9_paper, ekf15_paper, ekf15_full, ekf9_full, ekf18_gps, ekf21_sf, ekf24, ekf27_gs, ekf33, ekf48, iekf48]
  # The paper does not say how its initial azimuth was found; a MEMS gyro cannot gyrocompass, so
  # it is taken as given (the road's known direction) to 2 deg.
  azimuth: given
  azimuth_sigma_deg: 2
