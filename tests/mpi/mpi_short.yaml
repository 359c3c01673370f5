# A short drive for the MPI tests: 2.5 min with a turn and one 15 s outage, 23 trials (not a
# multiple of any block size, so the last block is partial and blocks split unevenly over ranks).
name: mpi_short
start: {lat_deg: 30.093283, lon_deg: 31.376692, h_m: 101.4, azimuth_deg: 0}
alignment_s: 30
segments:
  - accelerate: {speed_mps: 10, accel_mps2: 1.5}
  - cruise: {duration_s: 30}
  - turn: {angle_deg: 90, radius_m: 20}
  - cruise: {duration_s: 40}
imu: {profile: mpu6050, rate_hz: 50}
gps:
  outages:
    - {start_s: 60, duration_s: 15}
trials: 23
seed: 5
filter:
  estimators: [ekf15_full, ekf15_paper, ins_only, gps_only]
