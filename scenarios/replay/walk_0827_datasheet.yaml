# Replay of ../shared/data/walk_0827 (rtklibexplorer/GNSS_IMU, BSD 3-Clause; see its README there)
# with the filter derived from the sensor's datasheet alone: no filter noise key, no q_scale, no
# p0 key. Compare scenarios/replay/walk_0827.yaml, whose process noise is hand-tuned on this log.
#   insmc replay --config scenarios/replay/walk_0827_datasheet.yaml [--outage 50:10]
#
# How each filter value follows (the rule: sim/effective_error.hpp, sim/filter_setup.cpp):
#   - white noise: the publisher's noise densities below (ARW, VRW), plus the quantisation of the
#     profile's LSB;
#   - the errors the 15-state filter does not carry (scale factor +-3 %, cross-axis +-2 % and the
#     gyro g-sensitivity of the uncalibrated datasheet profile) are mapped through this log's own
#     measured motion (the replay measures the mean and covariance of the rates and specific forces
#     over the replayed span, and their correlation time): the constant part becomes bias sigma, the
#     fluctuation an equivalent white noise (PSD 2 tau var). For a hand-held unit turning at 30-60
#     deg/s that is ~0.02 rad/s and ~0.04 m/s^2 correlated over ~1 s, far above the sensor noise;
#   - the bias models: the profile's Gauss-Markov bias instability; the initial bias sigmas: the
#     rule's sigma, for the gyro without its turn-on tolerance, which the static mean at rest
#     measures (alignment below), plus that mean's noise ARW / sqrt(level_s);
#   - the receiver sigma floors: nav/filter_config.hpp's defaults (0.17 m, 0.028 m/s), and the
#     unknown lever arm's (gnss_log.noise below).
# Measured (the README's replay section): GNSS-available horizontal RMS 0.185 m with 9 of 475 fixes
# gated; a 10 s outage at 50 s drifts 19.9 m against the filter's own sigma_h of 25.3 m (NEES_h
# 1.2 for 2 dof), i.e. the derived filter is honest about its outage error, where the hand-tuned
# one drifts 4.8 m against a sigma_h of 1.33 m (NEES_h 26, overconfident).
name: walk_0827_datasheet
description: handheld consumer MEMS + RTK walk (rtklibexplorer walk_0827), ekf15_full, filter from the datasheet

imu_log:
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
    # The IMU-to-antenna lever arm of the hand-held unit is not published (zero below); in the hand
    # it is within about 5 cm, and turning at ~1 rad/s that moves the antenna 5 cm/s: floors of
    # the fixes' sigmas (the filter's own floors, 0.17 m and 0.028 m/s, apply on top).
    min_pos_sigma_m: 0.05
    min_vel_sigma_mps: 0.05

reference_log:
  # The RTK-fixed epochs (Q = 1, ~1-2 cm) of the same solution are the reference.
  file: ../../../shared/data/walk_0827/gnss_1730_sf.pos
  format: rtklib_pos
  max_quality: 1

imu:
  # The sensor is an unnamed consumer MEMS; the MPU-6050 datasheet's uncalibrated tolerances stand
  # in for its datasheet (scale factor +-3 %, cross-axis +-2 %, zero-rate +-20 deg/s, zero-g +-50 mg,
  # taken as 1 sigma), with the publisher's own noise densities.
  profile: mpu6050_raw
  gyro_arw_dps_rthz: 0.0038
  accel_vrw_ug_rthz: 70
  # IMU x = left, y = back, z = up (publisher's roll/pitch/yaw 180, 0, -90 deg against
  # forward-right-down): a 180 deg yaw into the right-forward-up body.
  mounting_rpy_deg: [0, 0, 180]

lever_arm_m: [0, 0, 0]

alignment:
  # At rest for the first ~11 s: level over 8 s and take the mean rate at rest (less the Earth's
  # rate) as the gyro bias.
  level_s: 8
  gyro_bias_from_static: true

filter:
  estimators: [ekf15_full]
  # Not noise: when to take the azimuth from the GNSS course. Walking pace ~1.2 m/s; above 0.8 m/s
  # the course sigma is 0.05 m/s / 0.8 m/s = 3.6 deg.
  alignment_speed_mps: 0.8
  azimuth: gps

output:
  interval_s: 0
