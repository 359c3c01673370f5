# The invariant EKF and the observability-constrained heading (issue 15; `build/insmc gate
# scenarios/gates/invariant.yaml --threads 2`, run by scripts/test after layouts.yaml).
# - urban_iekf15, urban_ekf15_oc: on urban_outages (a truth of the errors the filter models, the
#   gate of issue 9) each must pass what ci.yaml's urban_ekf15 passes, with the same bounds (that
#   file says what each stands on): neither may cost the case the paper's EKF already handles.
# - mpu6050_gyro_bias_iekf: urban_outages_mpu6050, where ekf15_full fails the trial-mean NEES in
#   the 40 s after the 60 s outage (targets.yaml's mpu6050_gyro_bias): iekf15 on the same trials
#   with the consistency statistics alone (the drift bounds are urban_outages' for a 0.05 deg/s
#   gyro, which no filter meets with 0.16) and the ANIS inside on at least 90 % of epochs.
name: invariant
bootstrap: {resamples: 2000, seed: 20261214}
checks:
  - name: urban_iekf15
    scenario: ../urban_outages.yaml
    trials: 200
    seed: 3
    estimator: iekf15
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
  - name: urban_ekf15_oc
    scenario: ../urban_outages.yaml
    trials: 200
    seed: 3
    estimator: ekf15_oc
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
  - name: mpu6050_gyro_bias_iekf
    scenario: ../urban_outages_mpu6050.yaml
    trials: 200
    seed: 3
    estimator: iekf15
    anees_inside_min: binomial
    anees_effective_epochs: 25
    anis_inside_min: 0.90
    trial_mean_nees: {windows: every, tolerance: 0.05}
    trial_mean_nis: {tolerance: 0.02}
