// The one translation from a scenario's filter and alignment keys to the flight code's
// configuration (nav::FilterConfig, nav::AlignmentSettings). The Monte Carlo and the replay both
// call it, so a key means the same thing in both, and a key is read in one place (scenario_io.cpp)
// and reaches the filter only through here.
//
// Units SI in and out.
#pragma once

#include <string>

#include "nav/alignment.hpp"
#include "nav/filter_config.hpp"
#include "sim/effective_error.hpp"
#include "sim/scenario.hpp"

namespace sim {

// The filter configuration the scenario's filter settings describe, for the given error model:
// noise from the filter keys or, where a key is unset, from the IMU truth by the rule of
// sim/effective_error.hpp (the bias states' sigma and tau cover the turn-on, Gauss-Markov,
// g-sensitivity, scale-factor and misalignment terms at the drive's `motion`; the white noise
// gains the quantisation), tuning scales, chi-square gates from gate_probability (Boost.Math), the
// lever arm, covariance decimation, the initial sensor-error sigmas. static_gyro_average_s > 0:
// the alignment takes the mean rate at rest over that long as the initial gyro-drift estimate
// (nav::AlignmentSettings::gyro_bias_from_static), so unless a key gives it the initial gyro sigma
// is the rule's without the turn-on term, which that mean measured, plus the mean's own noise
// ARW / sqrt(T).
// layout: the filter's state count (nav/error_state.hpp). With scale-factor states (21, 24, 33)
// the rule leaves the scale factor out of the bias and white noise and gives the scale-factor
// states the truth's sigma per body axis (the sensor axes' variances through the mounting, as the
// biases), as random constants; with g-sensitivity states (27, 33) the same for G, each element
// the truth's sigma.
nav::FilterConfig filterConfigOf(const Scenario& sc, nav::ErrorModel model, const DriveMotion& motion,
                                 double static_gyro_average_s = 0.0, int layout = nav::state::kFull);

// The options an estimator's name adds to the configuration filterConfigOf gives: the iekf*
// estimators the invariant error model (nav/invariant_error.hpp), the ekf*_oc estimators (ekf15_oc) get the observability-constrained heading (nav/filter_config.hpp), its
// threshold three times the root-sum-square of the horizontal accelerometer-bias sigmas of cfg,
// the *_gsf estimators the heading-hypothesis bank with 8 hypotheses (nav/yaw_bank.hpp), and the
// *_so estimators the second-order tilt term of the vertical channel (nav/filter_config.hpp).
// Other names leave cfg as it is.
void applyEstimatorOptions(const std::string& estimator, nav::FilterConfig& cfg);
// Whether applyEstimatorOptions gives the estimator a yaw bank (the *_gsf estimators).
bool hasYawBank(const std::string& estimator);

// The alignment of the scenario: static levelling over alignment_s, the azimuth given (its sigma)
// or from the GPS course above alignment_speed_mps, the p0 keys in place of the derived sigmas.
nav::AlignmentSettings alignmentSettingsOf(const Scenario& sc);

}  // namespace sim
