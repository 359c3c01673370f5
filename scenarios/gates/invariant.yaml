# The invariant EKF and the observability-constrained heading (issue 15; `build/insmc gate
# scenarios/gates/invariant.yaml --threads 2`, run by scripts/test after layouts.yaml).
# - urban_iekf15, urban_ekf15_oc: on urban_outages (a truth of the errors the filter models, the
#   gate of issue 9) each must pass what ci.yaml's urban_ekf15 passes, with the same bounds (that
#   file says what each stands on): neither may cost the case the paper's EKF already handles.
# - mpu6050_gyro_bias_iekf: urban_outages_mpu6050, where ekf15_full fails the trial-mean NEES in
#   the 40 s after the 60 s outage (targets.yaml's mpu6050_gyro_bias): iekf15 on the same trials
#   with the consistency statistics alone (the drift bounds are urban_outages' for a 0.05 deg/s
#   gyro, which no filter meets with 0.16) and the ANIS inside on at least 90 % of epochs.
# - unknown_heading_iekf_gsf, unknown_heading_ekf_gsf: unknown_heading (azimuth uniform in
#   +-180 deg), the invariant and the standard EKF with the yaw bank: the heading within 3 deg
#   (for 10 s) no later than 60 s after the start on at least 99 % of trials (issue 15's figure),
#   the heading, position, velocity and attitude ANEES inside their bands on the binomial share of
#   epochs (n = 25 effective epochs, as above) and ANIS as well. Heading and attitude pass near
#   that share's edge (84-87 % against 84 %): the heading NEES is 0.55-0.8 (pessimistic) for the
#   20 s after the handover, and 0.75 at the final stop (every estimator, a given azimuth too).
# - highway_1h_ekf15_oc: highway_1h (an hour of 850 s straights, heading unobservable on them):
#   what ekf15_oc holds there since its bias estimates follow their Gauss-Markov mean
#   (nav/ekf.cpp): issue 15's per-epoch figure, the heading NEES inside its band on at least 90 %
#   of epochs (97.1 %; 81.6 % with the estimates held), and the trial-mean heading NEES within
#   0.05 of 1 by the t test (1.06 +- 0.06; the bound and its statistics are ci.yaml's). Issue 15's
#   "no trial beyond 5 sigma" is not met since that change (trial 51: 5.10, 4.49 before; its true
#   z bias climbs 4 sigma of its increment over the last straight, which no estimate follows there,
#   README) and stays in targets.yaml.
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
  - name: unknown_heading_iekf_gsf
    scenario: ../unknown_heading.yaml
    trials: 200
    seed: 16
    estimator: iekf15_gsf
    heading_converged: {within_s: 60, min_fraction: 0.99}
    anees_inside_min: binomial
    anees_effective_epochs: 25
    anees_groups: [heading, position, velocity, attitude]
    anis_inside_min: binomial
  - name: unknown_heading_ekf_gsf
    scenario: ../unknown_heading.yaml
    trials: 200
    seed: 16
    estimator: ekf15_gsf
    heading_converged: {within_s: 60, min_fraction: 0.99}
    anees_inside_min: binomial
    anees_effective_epochs: 25
    anees_groups: [heading, position, velocity, attitude]
    anis_inside_min: binomial
  - name: highway_1h_ekf15_oc
    scenario: ../highway_1h.yaml
    trials: 200
    seed: 15
    estimator: ekf15_oc
    anees_inside_min: 0.90
    anees_groups: [heading]
    trial_mean_nees: {windows: [all], groups: [heading], tolerance: 0.05}
