# The CI regression gates: `build/insmc gate scenarios/gates/ci.yaml --threads 2` (scripts/test runs it
# after ctest; exit 3 fails the test command). About 10 s on 2 cores in Release.
#
# What each bound stands on:
# - Consistency (Bar-Shalom et al. 2001, sec. 5.4, references.md): urban_outages' truth holds only the
#   errors the filter models, so ekf15_full must keep its whole-state ANEES and its ANIS inside the
#   95 % chi-square bounds on at least the binomial 2.5 % limit of its epochs. The ANIS epochs are
#   independent (white innovations): n = 498, limit 93.0 %. The ANEES epochs are correlated: over
#   seeds 1-10 the correct filter spreads 86.3-98.7 % (sd 4.4 %), a binomial spread with n = 25
#   independent epochs, limit 84 % (app/sweep.hpp). A filter a factor 2 off in Q or R falls to
#   0.2-7 % (scenarios/sweeps/urban_qr_grid.yaml).
# - Outage drift (the requirement): no worse at P95 than the consumer-MEMS closed-form estimate of
#   references.md, whose upper ends, 3 m at 10 s, 20 m at 30 s and 90 m at 60 s, are typical
#   (median-like) errors; a Rayleigh-distributed horizontal error has P95 / median =
#   sqrt(-2 ln 0.05) / sqrt(2 ln 2) = 2.08, so the P95 bounds are 6.2, 41.6 and 187 m. Asserted on
#   the upper end of a bootstrap 95 % CI of the P95 (B = 2000), so a pass is not luck of the sample.
# - RMS (the requirement): with GPS throughout, the filter must beat the fixes it is given: their
#   horizontal RMS is sqrt(2) x 2.12 m = 3.0 m (urban_outages' white 2.12 m per axis).
# - Baselines: paired one-sided t test per trial (same seed, same trials) of current minus baseline
#   against a margin of 2 % of the baseline mean, alpha 0.01. 2 % is the smallest worsening worth
#   blocking: a factor-2 mistuning of R costs +2.4 to +2.6 % RMS on urban_outages (urban_qr_grid).
#   Identical code gives differences of exactly zero (p = 1).
name: ci
bootstrap: {resamples: 2000, seed: 20261214}
checks:
  - name: urban_ekf15
    scenario: ../urban_outages.yaml
    trials: 100
    seed: 3
    estimator: ekf15_full
    anees_inside_min: binomial
    anees_effective_epochs: 25
    anis_inside_min: binomial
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
    trials: 100
    seed: 3
    estimator: ekf15_full
    anees_inside_min: binomial
    anees_effective_epochs: 25
    anis_inside_min: binomial
    rms_h_max_m: 3.0
    baseline: {file: ../../results/baselines/ci_urban_gps_always.json, margin_pct: 2, alpha: 0.01}
