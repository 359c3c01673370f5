# Every state layout on urban_outages (nav/error_state.hpp; `build/insmc gate
# scenarios/gates/layouts.yaml --threads 2`, run by scripts/test after ci.yaml). urban_outages'
# truth holds only the errors the 15-state filter models: no scale factor, no g-sensitivity, no
# correlated GPS error. A larger layout must then be the 15-state filter with its added states
# idle at zero sigma (ekf48: its drift state idle too, the truth's Gauss-Markov drift in the
# in-run drift state, which is that drift's own model), so it is held to the same bounds as
# ci.yaml's urban_ekf15 (that file says what each stands on): the trial-mean NEES of every window within 5 % of the dof and the NIS
# within 2 %, the whole-state ANEES and the ANIS inside on the binomial limit of their epochs,
# and the outage drift P95 bounds. No baseline: ci.yaml's ekf15 baseline already pins the numbers.
name: layouts
bootstrap: {resamples: 2000, seed: 20261214}
checks:
  - name: urban_ekf18_gps
    scenario: ../urban_outages.yaml
    trials: 200
    seed: 3
    estimator: ekf18_gps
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
  - name: urban_ekf21_sf
    scenario: ../urban_outages.yaml
    trials: 200
    seed: 3
    estimator: ekf21_sf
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
  - name: urban_ekf24
    scenario: ../urban_outages.yaml
    trials: 200
    seed: 3
    estimator: ekf24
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
  - name: urban_ekf27_gs
    scenario: ../urban_outages.yaml
    trials: 200
    seed: 3
    estimator: ekf27_gs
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
  - name: urban_ekf33
    scenario: ../urban_outages.yaml
    trials: 200
    seed: 3
    estimator: ekf33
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
  - name: urban_ekf48
    scenario: ../urban_outages.yaml
    trials: 200
    seed: 3
    estimator: ekf48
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
  # The gyro states of the largest layout where the truth has what they stand for: on
  # urban_outages_full_errors (g-sensitivity, scale factor, the 0.16 deg/s turn-on) ekf33's drift,
  # scale-factor and g-sensitivity blocks inside their band on the binomial limit of their epochs.
  # Before the start covariance held the g-sensitivity (nav::startCovariance) the drift block was
  # inside on 0.5 % of epochs (the x/y drift sigma 87-96 deg/h against an error of 330-380); now
  # 100 / 100 / 92.8 %. The velocity and attitude blocks of this scenario are targets.yaml's.
  - name: full_errors_ekf33_gyro_states
    scenario: ../urban_outages_full_errors.yaml
    trials: 200
    seed: 4
    estimator: ekf33
    anees_inside_min: binomial
    anees_effective_epochs: 25
    anees_groups: [gyro, gyro_scale, gyro_gsens]
  # Issue 14's acceptance for the best state layout on paper_drive, the scenario's own trials and
  # seed: position, velocity and attitude block ANEES each inside its 95 % band on at least 90 % of
  # epochs, the ANIS on at least 90 %, the horizontal RMS within 15 % of its sigma (the issue's
  # figures). ekf48 100 / 93.0 / 98.8 %, ANIS 96.5 %, RMS 2.6 % below; ekf33 had velocity 88.3 %
  # (the drift's in-run wander as a random walk: README, layouts).
  - name: paper_drive_ekf48
    scenario: ../paper_drive.yaml
    trials: 300
    seed: 20180611
    estimator: ekf48
    anees_inside_min: 0.90
    anees_groups: [position, velocity, attitude]
    anis_inside_min: 0.90
    rms_sigma_tolerance: 0.15
