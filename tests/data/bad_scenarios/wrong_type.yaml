# expect: 5: key 'imu.mounting_rpy_deg': expected a list [x, y, z], got '90'
segments:
  - wait: {duration_s: 10}
imu:
  mounting_rpy_deg: 90
