# Q/R scale grid on urban_outages: the filter's process noise (all four groups together: attitude,
# velocity, gyro drift, accel bias) against its GPS measurement noise (position and velocity
# together), each from a quarter to four times the matched value. urban_outages' truth holds only
# what the filter models, so the matched point (1, 1) should be consistent; too little Q or R makes
# the filter optimistic (ANEES above its bounds), too much pessimistic (below), and the outage
# drift shows what each costs. Every point runs the same 100 trials on seed 3 (common random
# numbers), so the differences between points are the tuning's, not the noise's.
# Keys are scenario key paths; a comma-separated key sets every path to the same value.
# Run: build/insmc sweep scenarios/sweeps/urban_qr_grid.yaml --threads 2 --report
name: urban_qr_grid
base: ../urban_outages.yaml
estimator: ekf15_full
trials: 100
seed: 3
set:
  filter.estimators: [ekf15_full]   # the only one tabulated; the others would only cost time
grid:
  filter.q_scale_attitude,filter.q_scale_velocity,filter.q_scale_gyro,filter.q_scale_accel: [0.25, 0.5, 1, 2, 4]
  filter.r_scale_position,filter.r_scale_velocity: [0.25, 0.5, 1, 2, 4]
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
