# highway: 11 minutes at motorway speed (30 m/s), with lane changes, long gentle curves, grades,
# an overpass and a 30 s GPS outage. Tests the filters at high speed, where along-track errors are
# largest: the receiver's 0.1 s latency (unmodelled by the filter: 3 m along-track at 30 m/s), the
# lever arm of a roof antenna (modelled), Coriolis and transport-rate terms, and the weak heading
# observability of long straight stretches with few accelerations.
# Work: 36 400 IMU epochs x 5 estimators x 50 trials = 9 M estimator-epochs.
name: highway
description: >-
  Motorway drive at 30 m/s with lane changes, 1 km radius curves, grades, GPS latency and a 30 s
  outage.
start: {lat_deg: 30.093283, lon_deg: 31.376692, h_m: 101.4, azimuth_deg: 45}
alignment_s: 60
segments:
  - accelerate: {speed_mps: 15, accel_mps2: 1.5}    # on-ramp
  - turn: {angle_deg: -20, radius_m: 200}
  - accelerate: {speed_mps: 30, accel_mps2: 1.0}    # merge, t = 77-93 s
  - cruise: {duration_s: 60}
  # Lane change to the left: 3 deg out and back, about 4 m sideways.
  - turn: {angle_deg: -3, rate_dps: 3}
  - cruise: {duration_s: 1.5}
  - turn: {angle_deg: 3, rate_dps: 3}
  - cruise: {duration_s: 60}
  - turn: {angle_deg: 40, radius_m: 1000}           # 1.7 deg/s, 0.9 m/s^2 lateral, 24 s
  - cruise: {duration_s: 45}
  - climb: {grade_pct: 3, duration_s: 30}
  - cruise: {duration_s: 30}                        # t = 317-347 s: the overpass (5 s outage)
  - climb: {grade_pct: -3, duration_s: 30}
  - turn: {angle_deg: 3, rate_dps: 3}               # lane change back to the right
  - cruise: {duration_s: 1.5}
  - turn: {angle_deg: -3, rate_dps: 3}
  - cruise: {duration_s: 90}                        # t = 383-473 s: the 30 s outage
  - turn: {angle_deg: -35, radius_m: 1000}
  - cruise: {duration_s: 120}
  - accelerate: {speed_mps: 25, accel_mps2: 0.5}    # traffic
  - cruise: {duration_s: 60}
  - accelerate: {speed_mps: 15, accel_mps2: 1.5}    # off-ramp
  - turn: {angle_deg: 30, radius_m: 150}
  - brake: {accel_mps2: 2}
  - wait: {duration_s: 20}
imu:
  profile: mpu6050
  rate_hz: 50
gps:
  rate_hz: 1
  lever_arm_m: [0.0, 1.2, 1.4]   # roof antenna ahead of and above the IMU (body x right, y forward, z up)
  latency_s: 0.1
  outages:
    - {start_s: 320, duration_s: 5}
    - {start_s: 420, duration_s: 30}
trials: 50
seed: 5
filter:
  estimators: [ekf15_full, ekf15_paper, ekf9_paper, ins_only, gps_only]
  azimuth: gps
