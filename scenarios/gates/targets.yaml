# Targets: gates today's filters do NOT pass, kept so that the failure stays visible and a later
# filter can be held to them (`build/insmc gate scenarios/gates/targets.yaml --threads 2`, exit 3
# today). Not run by scripts/test; the README gives today's figures.
#
# - mpu6050_gyro_bias: urban_outages_mpu6050.yaml, the urban_outages drive with the MPU-6050
#   profile's 0.16 deg/s gyro bias, a truth of errors the filter models. The same trial-mean
#   consistency and drift assertions as ci.yaml's urban_ekf15 (see that file for every bound). The
#   paper's EKF is optimistic after the 60 s outage (second-order gravity leak of the tilt the
#   bias wander drives) and drifts past the 30 s and 60 s bounds.
name: targets
bootstrap: {resamples: 2000, seed: 20261214}
checks:
  - name: mpu6050_gyro_bias
    scenario: ../urban_outages_mpu6050.yaml
    trials: 200
    seed: 3
    estimator: ekf15_full
    anees_inside_min: binomial
    anees_effective_epochs: 25
    anis_inside_min: binomial
    trial_mean_nees: {windows: every, tolerance: 0.05}
    trial_mean_nis: {tolerance: 0.02}
    outage_p95:
      - {outage: 0, at_s: 10, max_m: 6.2}
      - {outage: 1, at_s: 30, max_m: 41.6}
      - {outage: 2, at_s: 30, max_m: 41.6}
      - {outage: 2, at_s: 60, max_m: 187}
