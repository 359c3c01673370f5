# expect: 11: key 'gps.outages[1].duration_s': must be > 0, got -5
segments:
  - accelerate: {speed_mps: 10, accel_mps2: 1}
  - cruise: {duration_s: 200}
  - brake: {accel_mps2: 1}
gps:
  outages:
    - start_s: 100
      duration_s: 10
    - start_s: 150
      duration_s: -5
