# walk_0827_zupt: walk_0827.yaml with the stop detector and zero-velocity / zero-rate updates
# (ekf15_zupt, nav/zupt.hpp; filter.zupt's defaults: 0.5 s windows, 1 % false alarms, no update
# above 1 m/s of the filter's own speed): the detector on a log it was not written for, scored by
# the solution file's `stationary` column. README, "Real logs".
#   insmc replay --config scenarios/replay/walk_0827_zupt.yaml
# Replay of ../shared/data/walk_0827 (rtklibexplorer/GNSS_IMU, BSD 3-Clause; see its README there):
# a handheld consumer-MEMS IMU (about 167 Hz) and RTK GNSS at 4 Hz, about 134 s of walking tight
# turns in a backyard. Used by tests/replay/test_replay_walk.cpp and the README.
#   insmc replay --config scenarios/replay/walk_0827.yaml [--outage 50:10]
name: walk_0827_zupt
description: handheld consumer MEMS + RTK walk (rtklibexplorer walk_0827), ekf15_zupt

imu_log:
  # Relative to this file: scenarios/replay/ -> the checkout -> ../shared/data beside it.
  file: ../../../shared/data/walk_0827/imu_1730_sf.csv
  format: csv
  delimiter: ","
  # time [s, GPST since 1970], specific force x y z [g], rate x y z [rad/s]; columns 7-10 unused.
  columns: {time: 0, accel: [1, 2, 3], gyro: [4, 5, 6]}
  time_unit: s
  accel_unit: g
  gyro_unit: rad_s
  # The intervals jitter between 6 and 9 ms (measured); twice the mean flags a lost sample or more.
  gap_factor: 2

gnss_log:
  file: ../../../shared/data/walk_0827/gnss_1730_sf.pos
  format: rtklib_pos
  noise:
    # RTKLIB reports the same ~1 cm for its float (Q = 2) epochs as for fixed ones; RTK float is
    # good to decimetres, so its sigmas are taken 10 times larger.
    quality_scale: {1: 1, 2: 10}
    # The IMU-to-antenna lever arm of the handheld unit is not published (set to zero below); a
    # unit carried in the hand puts them within about 5 cm, which the floor covers, and the velocity
    # floor covers that lever arm turning at ~1 rad/s in the tight turns (5 cm x 1 rad/s).
    min_pos_sigma_m: 0.05
    min_vel_sigma_mps: 0.05

reference_log:
  # The RTK-fixed epochs (Q = 1, ~1-2 cm) of the same solution are the reference.
  file: ../../../shared/data/walk_0827/gnss_1730_sf.pos
  format: rtklib_pos
  max_quality: 1

imu:
  profile: mpu6050
  # The publisher's mounting is roll/pitch/yaw = 180, 0, -90 deg of the IMU against a
  # forward-right-down body: v_frd = Rz(-90) Rx(180) v_imu, i.e. IMU x = left, y = back, z = up
  # (z up agrees with the +1.01 g at rest). Into the right-forward-up body that is a 180 deg yaw.
  mounting_rpy_deg: [0, 0, 180]

lever_arm_m: [0, 0, 0]

alignment:
  # The log is at rest for its first ~11 s (GNSS speed < 0.02 m/s); level over the first 8 s.
  level_s: 8
  gyro_bias_from_static: true

filter:
  estimators: [ekf15_zupt]
  # Publisher's noise figures: gyro 0.0038 deg/s/sqrt(Hz), accelerometer 70 ug/sqrt(Hz).
  gyro_arw_dps_rthz: 0.0038
  accel_vrw_ug_rthz: 70
  # Consumer MEMS in-run bias: 50 deg/h (the consumer-MEMS anchor of references.md) over 100 s, and
  # 5 mg over 1000 s (accelerometer bias drift is not published; a tenth of the MPU-6050 zero-g
  # tolerance of +-50 mg).
  gyro_gm_sigma_dph: 50
  gyro_gm_tau_s: 100
  accel_gm_sigma_mg: 5
  accel_gm_tau_s: 1000
  # After removing the mean rate at rest the gyro bias left is the horizontal Earth rate
  # (15.04 deg/h x cos 40.1 deg = 11.5 deg/h) plus in-run change: 20 deg/h. The accelerometer
  # turn-on bias is unknown: the MPU-6050 zero-g tolerance +-50 mg (references.md) as 3 sigma ~ 20 mg.
  p0_gyro_bias_dph: 20
  p0_accel_bias_mg: 20
  # Walking pace is ~1.2 m/s: take the course once faster than 0.8 m/s (course sigma
  # 0.05 m/s / 0.8 m/s = 3.6 deg).
  alignment_speed_mps: 0.8
  azimuth: gps
  # The filter models white noise plus Gauss-Markov biases only. Carried in the hand the unit turns
  # at 30-60 deg/s and sees +-0.2 g of step accelerations, which excite what it does not model:
  # MPU-class scale-factor (+-3 %) and cross-axis (+-2 %) errors (references.md) make ~0.02 rad/s and
  # ~0.04 m/s^2 of error correlated over ~1 s, a white equivalent 50-400 times the sensor noise in
  # sigma. The process noise is raised 10 times in sigma (100 in variance): chosen on this log from
  # its innovations (NIS ~ 9-13 for 6 dof with the bare sensor noise, after which the gate starts
  # rejecting and the filter diverges); it is a tuning, inside that derived range, not a datasheet value.
  q_scale_attitude: 100
  q_scale_velocity: 100

output:
  interval_s: 0
