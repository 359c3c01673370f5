# Filter-vs-truth Gauss-Markov mismatch on urban_outages: the truth's gyro and accelerometer biases
# are first-order Gauss-Markov with tau = 3600 s (gyro sigma 0.05 deg/s, accel 1.12-1.32 mg); the
# filter is given correlation times from 60 s to 10 h and a gyro sigma from half to four times the
# truth's. references.md: accelerometer bias correlation times are not well published, sweep them
# (100 s, 1000 s, 3600 s); this shows what a wrong guess costs in consistency and outage drift.
# Same 100 trials on seed 3 at every point (common random numbers).
# Run: build/insmc sweep scenarios/sweeps/gm_tau_mismatch.yaml --threads 2 --report
name: gm_tau_mismatch
base: ../urban_outages.yaml
estimator: ekf15_full
trials: 100
seed: 3
set:
  filter.estimators: [ekf15_full]
grid:
  filter.gyro_gm_tau_s,filter.accel_gm_tau_s: [60, 360, 3600, 36000]
  filter.gyro_gm_sigma_dps: [0.025, 0.05, 0.1, 0.2]
# Consistent: ANEES and ANIS inside their 95 % bounds on at least the binomial 2.5 % limit of their
# epochs. The ANIS epochs are independent (white innovations): n = 498, limit 93.0 %. The ANEES
# epochs are not: over seeds 1-10 the matched filter's inside fraction spreads 86.3-98.7 % (sd
# 4.4 %), the spread of a binomial with n = 25 independent epochs, whose limit is 84 %. And the
# trial-mean tests of scenarios/gates/ci.yaml (whole-state NEES of every window within 5 %, NIS
# within 2 %, at a Bonferroni family level of 5 %), whose power grows with the trials.
consistency:
  min_inside_fraction: binomial
  effective_epochs: 25
  trial_mean: {nees_tolerance: 0.05, nis_tolerance: 0.02, family_alpha: 0.05}
