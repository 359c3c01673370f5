# tunnel_120s: a 120 s tunnel at 20 m/s with a curve and a slow-down inside, and multipath
# outliers on the GPS. Tests a long outage (2.4 km without GPS; the consumer-MEMS anchor of
# references.md, 40-90 m at 60 s, grows roughly with the cube of the outage: hundreds of metres at
# 120 s) and the recovery after it: the first fixes after the exit carry innovations of that size,
# which the chi-square gate must accept because the filter's covariance has grown with them, while
# it still rejects the 15 m multipath outliers (about one fix in 50, anywhere in the run).
# Work: 24 800 IMU epochs x 5 estimators x 100 trials = 12 M estimator-epochs.
name: tunnel_120s
description: >-
  120 s tunnel at 20 m/s with a curve and a slow-down inside; GPS outliers (multipath).
start: {lat_deg: 30.093283, lon_deg: 31.376692, h_m: 101.4, azimuth_deg: 120}
alignment_s: 60
segments:
  - accelerate: {speed_mps: 20, accel_mps2: 1.5}    # t = 60-74 s
  - cruise: {duration_s: 60}
  - turn: {angle_deg: 30, radius_m: 500}
  - cruise: {duration_s: 90}                        # t = 148-238 s: enters the tunnel at 200 s
  - climb: {grade_pct: -4, duration_s: 20}          # down into it
  - turn: {angle_deg: -45, radius_m: 400}           # inside the tunnel
  - accelerate: {speed_mps: 12, accel_mps2: 1.0}    # traffic inside the tunnel
  - cruise: {duration_s: 20}
  - accelerate: {speed_mps: 20, accel_mps2: 1.0}
  - climb: {grade_pct: 4, duration_s: 20}           # up out of it, t = 313-333 s: exit at 320 s
  - cruise: {duration_s: 100}
  - turn: {angle_deg: 20, radius_m: 300}
  - cruise: {duration_s: 30}
  - brake: {accel_mps2: 2}
  - wait: {duration_s: 15}
imu:
  profile: mpu6050
  rate_hz: 50
gps:
  rate_hz: 1
  outages:
    - {start_s: 200, duration_s: 120}
  outliers: {rate: 0.02, size_m: 15}   # about one multipath fix in 50
trials: 100
seed: 8
filter:
  estimators: [ekf15_full, ekf15_paper, ekf9_paper, ins_only, gps_only]
  azimuth: gps
