# urban_outages_nhc: the urban_outages drive (same segments, IMU, GPS and outages) in a car that
# does not obey the non-holonomic constraint exactly (issue 16): its rear axle slides out of the
# turns with a cornering compliance of 1.5 deg of slip per g, plus 0.03 m/s of random lateral
# velocity (correlated over 1 s) and 0.03 m/s of vertical velocity from road roughness (0.2 s);
# at its stops it rocks and creeps at 2 mm/s per axis (correlated over 1 s, a few millimetres to a
# centimetre: so the stops' zero-velocity and constraint updates are not error-free either);
# and the IMU sits 1 deg pitched and 2 deg yawed against the car. The *_nhc estimators apply the
# constraint at 10 Hz with the car's mounting as calibrated (filter.nhc.mounting_rpy_deg, the same
# 1 and 2 deg) and noise from the slip model by the rule of sim::filterConfigOf (README, NHC);
# the slip and roughness are what they cannot know; ekf17_nhc and ekf19_nhc estimate them as
# first- and second-order states from the same model. ekf16_odo_nhc adds the car's wheel odometer
# (96 edges per revolution of a 0.31 m wheel, read at 10 Hz: 2 cm pulses; a tyre radius 0.5 % off
# per trial, 0.02 m/s of tyre slip, 1 % of readings lost) with its scale factor as a state.
# ekf15_full on the same trials is the reference.
name: urban_outages_nhc
description: >-
  The urban_outages drive in a car that slips in turns, bounces on a rough road and carries its
  IMU 1 deg pitched and 2 deg yawed; ekf15_nhc and ekf16_odo_nhc (with the wheel odometer)
  against ekf15_full on the same trials.
vehicle:
  slip_deg_per_g: 1.5
  slip_noise_mps: 0.03
  slip_noise_tau_s: 1
  roughness_mps: 0.03
  roughness_tau_s: 0.2
  idle_mps: 0.002
  idle_tau_s: 1
  mounting_error_deg: [0, 1, 2]
odometer:
  rate_hz: 10
  wheel_radius_m: 0.31
  pulses_per_rev: 96
  scale_factor_sigma_pct: 0.5
  speed_noise_mps: 0.02
  dropout_probability: 0.01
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
  estimators: [ekf15_full, ekf15_nhc, ekf15_nhc_zupt, ekf17_nhc, ekf19_nhc, ekf16_odo_nhc, gps_only]
  nhc: {rate_hz: 10, mounting_rpy_deg: [0, 1, 2]}
  azimuth: gps   # from the GPS velocity once above alignment_speed_mps
