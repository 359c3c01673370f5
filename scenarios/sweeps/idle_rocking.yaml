# A stopped car's rocking (vehicle: idle_mps) on urban_outages_nhc, for the NHC + ZUPT filter: from
# a car exactly still at its four stops (0: the stops' zero-velocity and constraint updates are then
# measurements without error, and no R > 0 is consistent, README "Land-vehicle aiding") to 2 and
# 5 mm/s per axis, correlated over 0.25 s (the ZUPT's 0.5 s windows then see nearly independent
# errors) or 1 s (the scenario's: correlated across windows, which the updates weight as white
# noise of the same low-frequency power, a first-order treatment). The filter is told the truth's
# rocking by the rule of sim::filterConfigOf (filter.idle_* follow vehicle.idle_*), so each point
# shows the consistency the model buys and what the detector (which does not know the rocking)
# still calls stationary.
# Same 100 trials on seed 3 at every point (common random numbers).
# Run: build/insmc sweep scenarios/sweeps/idle_rocking.yaml --threads 2
name: idle_rocking
base: ../urban_outages_nhc.yaml
estimator: ekf15_nhc_zupt
trials: 100
seed: 3
set:
  filter.estimators: [ekf15_nhc_zupt]
grid:
  vehicle.idle_mps: [0, 0.002, 0.005]
  vehicle.idle_tau_s: [0.25, 1]
consistency:
  min_inside_fraction: binomial
  effective_epochs: 25
  trial_mean: {nees_tolerance: 0.05, nis_tolerance: 0.02, family_alpha: 0.05}
