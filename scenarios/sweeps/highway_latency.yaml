# GPS latency on the highway drive (30 m/s): the receiver delivers each fix 0 to 300 ms after its
# time of validity, and ekf15_full takes it at that time from its state history (nav::Ekf::updateGps,
# nav/state_history.hpp). The horizontal RMS should not move with the latency beyond the information
# delay itself (a fix valid at an output epoch arrives after it). 200 trials on seed 5 at every
# point (common random numbers), so the points differ by the latency alone.
# Run: build/insmc sweep scenarios/sweeps/highway_latency.yaml --threads 2
# The same grid with filter.gps_latency_s: 0 added to `set` is a filter that takes each fix as
# valid on arrival: +130-150 % RMS at 200 ms (tests/mc/test_latency.cpp).
name: highway_latency
base: ../highway.yaml
estimator: ekf15_full
trials: 200
seed: 5
set:
  filter.estimators: [ekf15_full]
grid:
  gps.latency_s: [0, 0.05, 0.1, 0.2, 0.3]
consistency:
  min_inside_fraction: binomial
  effective_epochs: 25
  trial_mean: {nees_tolerance: 0.05, nis_tolerance: 0.02, family_alpha: 0.05}
