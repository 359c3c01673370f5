# expect: 8: key 'gps.outages[0].duration_s': outage ends at 130 s, after the end of the drive (120 s)
alignment_s: 60
segments:
  - wait: {duration_s: 60}
gps:
  outages:
    - start_s: 100
      duration_s: 30
