# The CI regression gates: `build/insmc gate scenarios/gates/ci.yaml --threads 2` (scripts/test runs it
# after ctest; exit 3 fails the test command). About 6 s on 2 cores in Release.
#
# What each bound stands on:
# - Trial-mean consistency (study/gate.hpp, analysis/trial_consistency.hpp): urban_outages' truth holds
#   only the errors the filter models, so ekf15_full's NEES and NIS must average to their dof. Per
#   trial, the time average of the whole-state NEES over each window (the whole run, each outage, the
#   40 s after GPS returns) and of the NIS over the run, divided by the dof; the mean over 200 trials
#   has a standard error from the trial-to-trial spread (capped at the largest a consistent filter
#   can have), so its power grows with the trials. A window fails when the mean is, at 1 - 0.05 / m
#   (Bonferroni over the check's m tests), further from 1 than its tolerance:
#     NEES 5 %: the linearised filter's own second-order excess after the 60 s outage, measured over
#       10 seeds x 200 trials of this check, is +2.0 +- 0.8 % (single seeds 0.98-1.07); 5 % is the
#       smallest covariance error worth blocking above it (sigma 2.5 % optimistic);
#     NIS 2 %: the innovations carry no such excess (matched: +0.12 +- 0.05 %); R 2 % off is caught.
#   Measured on this check: the 0.16 deg/s gyro bias (urban_outages_mpu6050's truth) gives 1.19 after
#   the 60 s outage and fails; bias Q x0.8 gives 1.20 in that outage and fails; R x1.1 gives NIS 0.91
#   and fails. White Q x1.4 or x0.8 moves the ratios by only 3-4 %: the baseline's paired test below
#   catches them (tests/study/test_gate.cpp runs every one of these faults and 10 seeds).
# - Inside fractions (kept beside the trial means; Bar-Shalom et al. 2001, sec. 5.4, references.md): the
#   whole-state ANEES and the ANIS inside their 95 % chi-square bounds on at least the binomial 2.5 %
#   limit of their epochs. The ANIS epochs are independent (white innovations): n = 498, limit 93.0 %.
#   The ANEES epochs are correlated: over seeds 1-10 the matched filter spreads like a binomial with
#   n = 25 independent epochs, limit 84 % (study/sweep.hpp).
# - Outage drift (the requirement): no worse at P95 than the consumer-MEMS closed-form estimate of
#   references.md, whose upper ends, 3 m at 10 s, 20 m at 30 s and 90 m at 60 s, are typical
#   (median-like) errors; a Rayleigh-distributed horizontal error has P95 / median =
#   sqrt(-2 ln 0.05) / sqrt(2 ln 2) = 2.08, so the P95 bounds are 6.2, 41.6 and 187 m. Asserted on
#   the upper end of a bootstrap 95 % CI of the P95 (B = 2000), so a pass is not luck of the sample.
# - RMS (the requirement): with GPS throughout, the filter must beat the fixes it is given: their
#   horizontal RMS is sqrt(2) x 2.12 m = 3.0 m (urban_outages' white 2.12 m per axis).
# - Baselines: paired per trial (same seed, same trials) against the committed run, margin 2 % of the
#   baseline mean, alpha 0.01: one-sided for the errors (RMS, each outage's end: no worsening), two-
#   sided for the trial-mean NEES and NIS ratios of every window above (a covariance that grew is as
#   much a change as one that shrank). 2 % is the smallest change worth blocking: a factor-2 mistuning
#   of R costs +2.4 to +2.6 % RMS on urban_outages (urban_qr_grid); white Q x1.4 moves the ratios by
#   -4 %, x0.8 by +2.5 % with a paired sd of 0.4-2 %. Identical code gives differences of exactly 0.
# - Every check also fails when its run has warnings (trials not started, non-finite estimates,
#   failed NEES solves).
name: ci
bootstrap: {resamples: 2000, seed: 20261214}
checks:
  - name: urban_ekf15
    scenario: ../urban_outages.yaml
    trials: 200
    seed: 3
    estimator: ekf15_full
    anees_inside_min: binomial
    anees_effective_epochs: 25
    anis_inside_min: binomial
    trial_mean_nees: {windows: every, tolerance: 0.05}
    trial_mean_nis: {tolerance: 0.02}
    outage_p95:
      - {outage: 0, at_s: 10, max_m: 6.2}    # the 10 s outage on a straight
      - {outage: 1, at_s: 30, max_m: 41.6}   # the 30 s outage across a corner
      - {outage: 2, at_s: 30, max_m: 41.6}   # 30 s into the 60 s outage
      - {outage: 2, at_s: 60, max_m: 187}    # its end (the last epoch without GPS, 59 s in)
    baseline: {file: ../../results/baselines/ci_urban_ekf15.json, margin_pct: 2, alpha: 0.01}
  - name: urban_gps_always
    scenario: ../urban_outages.yaml
    set:
      gps.outages: []
    trials: 200
    seed: 3
    estimator: ekf15_full
    anees_inside_min: binomial
    anees_effective_epochs: 25
    anis_inside_min: binomial
    trial_mean_nees: {windows: every, tolerance: 0.05}
    trial_mean_nis: {tolerance: 0.02}
    rms_h_max_m: 3.0
    baseline: {file: ../../results/baselines/ci_urban_gps_always.json, margin_pct: 2, alpha: 0.01}
