# expect: 5: key 'segments[1].accelerate.accel_mps2': missing required value
alignment_s: 30
segments:
  - wait: {duration_s: 10}
  - accelerate: {speed_mps: 10}
  - cruise: {duration_s: 20}
