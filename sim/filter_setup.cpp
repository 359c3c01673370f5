#include "sim/filter_setup.hpp"

#include <algorithm>
#include <cmath>

#include <boost/math/distributions/chi_squared.hpp>

#include "nav/zupt.hpp"
#include "sim/imu_model.hpp"
#include "sim/scenario_io.hpp"
#include "sim/vehicle_motion.hpp"

namespace sim {

nav::FilterConfig filterConfigOf(const Scenario& sc, nav::ErrorModel model, const DriveMotion& motion,
                                 double static_gyro_average_s, int layout) {
  const FilterSettings& f = sc.filter;
  const ImuErrors& e = sc.imu.errors;
  nav::FilterConfig c;
  c.model = model;
  // The bias states and the white noise carry every error the compensated measurement still has
  // (sim/effective_error.hpp).
  const nav::LayoutBlocks blocks = nav::layoutBlocks(layout);
  const bool scale_states = blocks.gyro_scale.dof > 0;
  const bool g_states = blocks.gyro_g_sensitivity.dof > 0;
  const Eigen::Matrix3d R_bs_mount = mountingRotation(sc.imu.mounting_rpy);
  const bool misalign_states = blocks.gyro_misalign.dof > 0, wander_states = blocks.gyro_wander.dof > 0;
  const MatchedBiasModels rule = matchedBiasModel(e, R_bs_mount, motion, scale_states, g_states, misalign_states, wander_states);
  if (misalign_states) {
    // Each off-diagonal element i.i.d. with the truth's sigma (a rotated mounting mixes it with
    // the scale factor's diagonal, which this leaves in the bias: sim/imu_model.hpp).
    c.imu.gyro_misalign_sigma = e.gyro_misalign_sigma;
    c.imu.accel_misalign_sigma = e.accel_misalign_sigma;
  }
  if (wander_states) {
    c.imu.gyro_wander.sigma = rule.gyro_wander.sigma;
    c.imu.gyro_wander.tau = rule.gyro_wander.tau;
  }
  if (g_states) {
    // The truth draws every element of G independently with one sigma, a distribution the
    // mounting rotation leaves unchanged (R_bs G R_sb has the same i.i.d. elements).
    c.imu.gyro_g_sensitivity_sigma.setConstant(f.gyro_g_sensitivity_sigma.value_or(e.gyro_g_sensitivity));
  }
  if (scale_states) {
    c.imu.gyro_scale.sigma =
        f.gyro_scale_sigma.value_or((R_bs_mount.cwiseAbs2() * e.gyro_scale_sigma.cwiseAbs2()).cwiseSqrt());
    c.imu.accel_scale.sigma =
        f.accel_scale_sigma.value_or((R_bs_mount.cwiseAbs2() * e.accel_scale_sigma.cwiseAbs2()).cwiseSqrt());
  }
  // White noise: the sensor's density, its quantisation (white with variance LSB^2 / 12 per sample,
  // i.e. PSD LSB^2 dt / 12) and the fluctuating motion-dependent errors (the rule's extra PSD).
  const double dt = 1.0 / sc.imu.rate_hz;
  const auto white = [&](const Eigen::Vector3d& n, double lsb, const Eigen::Vector3d& extra_psd) {
    return (n.array().square() + lsb * lsb * dt / 12.0 + extra_psd.array()).sqrt().matrix().eval();
  };
  c.imu.gyro_arw = f.gyro_arw.value_or(white(e.gyro_arw, e.gyro_lsb, rule.gyro_extra_psd));
  c.imu.accel_vrw = f.accel_vrw.value_or(white(e.accel_vrw, e.accel_lsb, rule.accel_extra_psd));
  c.imu.gyro_drift.sigma = f.gyro_gm_sigma.value_or(rule.gyro.sigma);
  c.imu.gyro_drift.tau = f.gyro_gm_tau.value_or(rule.gyro.tau);
  c.imu.accel_bias.sigma = f.accel_gm_sigma.value_or(rule.accel.sigma);
  c.imu.accel_bias.tau = f.accel_gm_tau.value_or(rule.accel.tau);
  c.q_scale_velocity = f.q_scale_velocity;
  c.q_scale_attitude = f.q_scale_attitude;
  c.q_scale_gyro = f.q_scale_gyro;
  c.q_scale_accel = f.q_scale_accel;
  c.r_scale_position = f.r_scale_position;
  c.r_scale_velocity = f.r_scale_velocity;
  namespace bm = boost::math;
  c.gate_chi2_pos_vel = bm::quantile(bm::chi_squared(6.0), f.gate_probability);
  c.gate_chi2_pos = bm::quantile(bm::chi_squared(3.0), f.gate_probability);
  c.gps_reset_after = f.gps_reset_after;
  if (f.gps_min_pos_sigma) c.gps_min_pos_sigma = *f.gps_min_pos_sigma;
  if (f.gps_min_vel_sigma) c.gps_min_vel_sigma = *f.gps_min_vel_sigma;
  c.lever_arm_b = sc.gps.lever_arm_b;
  // The receiver's coloured error, for the layouts that carry it (18, 24, 27, 33):
  // the truth's own Gauss-Markov model (sim/gps_model.hpp), horizontal per axis and vertical.
  // The filter keys gps_error_* replace it (a replay's only source).
  const double gm_h = f.gps_error_sigma_h.value_or(sc.gps.gm_sigma_h);
  c.gps_pos_error.sigma = Eigen::Vector3d(gm_h, gm_h, f.gps_error_sigma_v.value_or(sc.gps.gm_sigma_v));
  if (f.gps_error_tau) c.gps_pos_error.tau.setConstant(*f.gps_error_tau);
  else if (sc.gps.gm_tau > 0.0) c.gps_pos_error.tau.setConstant(sc.gps.gm_tau);
  c.covariance_decimation = f.covariance_decimation;
  c.p0.gyro_drift = f.p0_gyro_bias.value_or(c.imu.gyro_drift.sigma);
  if (!f.p0_gyro_bias && !f.gyro_gm_sigma && static_gyro_average_s > 0.0) {
    // The static mean rate has measured the turn-on bias: what is left uncertain at the start is
    // the rest of the rule's sigma and the mean's own noise, ARW / sqrt(T). The turn-on variances
    // follow the mounting into body axes (element-wise squared R_bs).
    const Eigen::Matrix3d R_bs = mountingRotation(sc.imu.mounting_rpy);
    const Eigen::Vector3d turn_on_var_b = R_bs.cwiseAbs2() * e.gyro_turn_on.cwiseAbs2();
    for (int i = 0; i < 3; ++i) {
      const double rest = std::max(0.0, c.imu.gyro_drift.sigma(i) * c.imu.gyro_drift.sigma(i) - turn_on_var_b(i));
      c.p0.gyro_drift(i) = std::sqrt(rest + c.imu.gyro_arw(i) * c.imu.gyro_arw(i) / static_gyro_average_s);
    }
  }
  c.p0.accel_bias = f.p0_accel_bias.value_or(c.imu.accel_bias.sigma);
  // The non-holonomic constraint (on for the *_nhc estimators, applyEstimatorOptions).
  const NhcSettings& n = f.nhc;
  c.nhc.every_samples = std::max(1, static_cast<int>(std::lround(sc.imu.rate_hz / n.rate_hz)));
  // The noise is the truth's own vehicle model (sim/scenario.hpp): the random lateral and vertical
  // velocities with their correlation times, and the cornering compliance (whose slip holds through
  // a turn; it takes the lateral tau). The random parts fade out at walking speed in the truth; the
  // filter keeps them, a conservative R when slow. A truth without slip or roughness still needs
  // an R: the filter's velocity resolution, the same floor as a GPS velocity's (gps_min_vel_sigma).
  const VehicleConfig& car = sc.vehicle;
  const double floor = c.gps_min_vel_sigma;
  c.nhc.sigma_lateral = n.sigma_lateral.value_or(std::max(floor, car.slip_noise_sigma));
  c.nhc.sigma_vertical = n.sigma_vertical.value_or(std::max(floor, car.roughness_sigma));
  c.nhc.tau_lateral = n.tau_lateral.value_or(
      car.slip_noise_sigma > 0.0 || car.slip_per_lateral_accel > 0.0 ? car.slip_noise_tau : 0.0);
  c.nhc.tau_vertical = n.tau_vertical.value_or(car.roughness_sigma > 0.0 ? car.roughness_tau : 0.0);
  c.nhc.slip_per_lateral_accel = n.slip_per_lateral_accel.value_or(car.slip_per_lateral_accel);
  // The 17-state layout's slip states: the same sigmas with the truth's correlation times and fade.
  c.nhc.state_tau_lateral = car.slip_noise_tau;
  c.nhc.state_tau_vertical = car.roughness_tau;
  // The 19-state layout's second-order pairs: the truth's spectrum matched in three moments.
  c.nhc.pair_tau_lateral = slipPairLags(car.slip_noise_tau);
  c.nhc.pair_tau_vertical = slipPairLags(car.roughness_tau);
  c.nhc.fade_speed = kSlipFadeSpeed;
  c.nhc.residual_sigma = 0.1 * c.imu.accel_vrw.maxCoeff() * std::sqrt(c.nhc.every_samples / sc.imu.rate_hz);
  if (n.mounting_rpy) c.nhc.R_vb = mountingRotation(*n.mounting_rpy);
  c.nhc.lever_arm_b = n.lever_arm_b;
  c.nhc.gate_chi2 = bm::quantile(bm::chi_squared(2.0), f.gate_probability);
  // Stops (nav/zupt.hpp): the window in samples, the SHOE threshold at the chi-square(6 W) / W
  // quantile of a stationary window, and the ZUPT sigma VRW sqrt(W dt): the velocity the window's
  // white accelerometer noise leaves unresolved.
  const ZuptSettings& z = f.zupt;
  // (Both loaders refuse a window outside [2, kMaxWindow] samples for a *_zupt estimator:
  // sim::zuptWindowProblem; the clamp serves the estimators without a detector.)
  c.zupt.window_samples =
      std::clamp(static_cast<int>(std::lround(z.window * sc.imu.rate_hz)), 2, nav::StopDetector::kMaxWindow);
  const double W = c.zupt.window_samples;
  c.zupt.false_alarm = z.false_alarm;
  c.zupt.threshold = z.threshold.value_or(bm::quantile(bm::chi_squared(6.0 * W), 1.0 - z.false_alarm) / W);
  c.zupt.max_speed = z.max_speed;
  // A stopped car's rocking (sim/scenario.hpp vehicle: idle_*, or the filter keys), which every
  // aid's R then holds at rest (nav::IdleMotionConfig), fading in below the slip's fade speed as
  // the truth's does. With it the ZUPT's own sigma is only a floor that keeps S conditioned, a
  // tenth of the VRW rule above (1 % of its variance); without it, a car at rest is exactly
  // still, no R is consistent (filter_config.hpp), and the VRW rule is the conservative choice.
  c.idle.sigma = f.idle_sigma.value_or(car.idle_sigma);
  c.idle.tau = f.idle_tau.value_or(car.idle_tau);
  c.idle.fade_speed = kSlipFadeSpeed;
  const double vrw_window = c.imu.accel_vrw.maxCoeff() * std::sqrt(W / sc.imu.rate_hz);
  c.zupt.sigma_velocity = z.sigma_velocity.value_or(c.idle.sigma > 0.0 ? 0.1 * vrw_window : vrw_window);
  // The wheel odometer (nav/odometer.hpp): the truth's own sensor model (sim/odometer_model.hpp):
  // its speed noise per reading interval, the pulse quantum, the effective-radius sigma as the
  // scale factor's (a random constant). A replay's scenario has no odometer block: the filter keys.
  const OdometerSensor& odo = sc.odometer;
  c.odometer.nominal_interval = 1.0 / odo.rate_hz;
  c.odometer.quantum = odo.present ? odo.quantum() : 0.0;
  // (No floor as the GPS velocity's: the readings are valid over their stated interval, which the
  // state history resolves; the truth's slip fades at walking speed, so does the filter's noise.)
  c.odometer.sigma_speed = f.odometer.sigma_speed.value_or(odo.speed_noise);
  c.odometer.slip_fade_speed = kSlipFadeSpeed;
  c.odometer.scale_sigma = f.odometer.scale_sigma.value_or(odo.scale_sigma);
  // The update window (nav/land_aids.hpp): half a second unless set, which the filter's state
  // history (64 samples) covers up to a 100 Hz IMU with lost readings to spare; a tenth of a
  // second's readings, one in six at 10 Hz, falls between windows. A reading (or window) may cover
  // a few lost ones; beyond a second more the mean speed says little about any instant.
  c.odometer.window = f.odometer.window.value_or(0.5);
  c.odometer.max_interval = std::max(1.0, 10.0 / odo.rate_hz) + c.odometer.window;
  c.odometer.gate_chi2 = bm::quantile(bm::chi_squared(1.0), f.gate_probability);
  if (f.p0_pos) c.p0.pos_enu = *f.p0_pos;
  if (f.p0_vel) c.p0.vel_enu = *f.p0_vel;
  if (f.p0_att) c.p0.att_enu = *f.p0_att;
  return c;
}

nav::AlignmentSettings alignmentSettingsOf(const Scenario& sc) {
  const FilterSettings& f = sc.filter;
  nav::AlignmentSettings a;
  a.level_s = sc.alignment_duration;
  a.azimuth_given = f.azimuth_given;
  a.azimuth_sigma = f.azimuth_sigma;
  a.alignment_speed = f.alignment_speed;
  if (f.p0_pos) a.p0_pos_enu = *f.p0_pos;
  if (f.p0_vel) a.p0_vel_enu = *f.p0_vel;
  if (f.p0_att) a.p0_att_enu = *f.p0_att;
  return a;
}

void applyEstimatorOptions(const std::string& estimator, nav::FilterConfig& cfg) {
  if (estimator.starts_with("iekf")) cfg.model = nav::ErrorModel::kInvariant;
  if (hasYawBank(estimator)) cfg.yaw_bank.models = 8;  // 45 deg sectors: nav/filter_config.hpp
  if (estimator.ends_with("_so")) cfg.second_order_tilt = true;
  if (estimator.ends_with("_nhc") || estimator.ends_with("_nhc_zupt")) cfg.nhc.on = true;
  if (estimator.ends_with("_zupt")) cfg.zupt.on = true;
  if (estimatorLayout(estimator) == nav::state::kOdo) cfg.odometer.on = true;
  if (estimator.ends_with("_oc"))
    cfg.heading_coupling_min_accel = 3.0 * cfg.imu.accel_bias.sigma.head<2>().norm();
}

bool hasYawBank(const std::string& estimator) { return estimator.ends_with("_gsf"); }

}  // namespace sim
