# expect: 6: key 'gps.pos_sigma_h': unknown key (did you mean 'pos_sigma_h_m'?)
# A unit suffix forgotten.
segments:
  - wait: {duration_s: 10}
gps:
  pos_sigma_h: 2.0
