# expect: 5: key 'segments[1].turn.radius_m': give either rate_dps or radius_m, not both
segments:
  - accelerate: {speed_mps: 10, accel_mps2: 1}
  - turn: {angle_deg: 90,
           rate_dps: 10, radius_m: 50}
  - brake: {accel_mps2: 1}
