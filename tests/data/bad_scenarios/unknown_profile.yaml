# expect: 5: key 'imu.profile': unknown IMU profile 'mpu9250' (one of: mpu6050, mpu6050_raw, tactical, navigation)
segments:
  - wait: {duration_s: 10}
imu:
  profile: mpu9250
