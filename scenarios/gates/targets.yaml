# Targets: gates today's filters do NOT pass, kept so that the failure stays visible and a later
# filter can be held to them (`build/insmc gate scenarios/gates/targets.yaml --threads 2`, exit 3
# today). Not run by scripts/test; the README gives today's figures.
#
# - mpu6050_gyro_bias: urban_outages_mpu6050.yaml, the urban_outages drive with the MPU-6050
#   profile's 0.16 deg/s gyro bias, a truth of errors the filter models. The same trial-mean
#   consistency and drift assertions as ci.yaml's urban_ekf15 (see that file for every bound). The
#   paper's EKF is optimistic after the 60 s outage (second-order gravity leak of the tilt the
#   bias wander drives) and drifts past the 30 s and 60 s bounds.
# - layouts_full_errors: issue 14's acceptance for the best state layout (iekf48,
#   nav/error_state.hpp) on urban_outages_full_errors, the scenario's own trials and seed: the
#   position, velocity and attitude block ANEES each inside its 95 % band on at least 90 % of
#   epochs, the ANIS on at least 90 %, the horizontal RMS within 15 % of its sigma. Today 100 /
#   92.7 / 89.5 % (attitude above the band between the second and fifth corners; ekf48 67.4 %,
#   ekf33 81.1 % below it: README, layouts). The same acceptance on paper_drive, which ekf48
#   passes, is layouts.yaml's paper_drive_ekf48 (ekf33 missed it on velocity, 88.3 %).
# - highway_1h_heading: highway_1h.yaml (issue 15), an hour of 850 s straights: the heading NEES
#   (1 dof) inside its 95 % band on at least 90 % of epochs and no trial's heading error beyond
#   5 sigma, for ekf15_oc and iekf15. ekf15_oc, whose bias estimates follow their Gauss-Markov
#   mean (nav/ekf.cpp; held constant they made it 81.6 %), is inside on 97.1 % of epochs
#   (invariant.yaml checks it) with a trial-mean heading NEES of 1.06 +- 0.06, but trial 51 ends
#   5.10 sigma off (4.49 with the estimates held): its true z bias climbs 4 sigma of its increment
#   over the last straight, where the heading tells the filter nothing; three trials exceed 4.3
#   sigma, more than a consistent filter shows (README). iekf15 5.6 %: the invariant filter's own
#   false heading information (README).
# - unknown_heading_ekf15: unknown_heading.yaml (issue 15). ekf15_full without the yaw bank
#   converges within 60 s on 134 of 200 trials (the flipped basin), against the 99 % asked; with
#   it (ekf15_gsf, iekf15_gsf) on 200 of 200, which invariant.yaml checks.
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
  - name: layouts_full_errors
    scenario: ../urban_outages_full_errors.yaml
    trials: 200
    seed: 4
    estimator: iekf48
    anees_inside_min: 0.90
    anees_groups: [position, velocity, attitude]
    anis_inside_min: 0.90
    rms_sigma_tolerance: 0.15
  - name: highway_1h_heading_oc
    scenario: ../highway_1h.yaml
    trials: 200
    seed: 15
    estimator: ekf15_oc
    anees_inside_min: 0.90
    anees_groups: [heading]
    heading_z_max: 5
  - name: highway_1h_heading_iekf
    scenario: ../highway_1h.yaml
    trials: 200
    seed: 15
    estimator: iekf15
    anees_inside_min: 0.90
    anees_groups: [heading]
    heading_z_max: 5
  - name: unknown_heading_ekf15
    scenario: ../unknown_heading.yaml
    trials: 200
    seed: 16
    estimator: ekf15_full
    heading_converged: {within_s: 60, min_fraction: 0.99}
