# expect: 8: key 'filter.estimators[1]': unknown estimator 'ukf15'
segments:
  - wait: {duration_s: 10}
filter:
  azimuth: given
  estimators:
    - ekf15_full
    - ukf15
