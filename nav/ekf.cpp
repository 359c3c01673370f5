#include "nav/ekf.hpp"

#include <algorithm>
#include <cmath>

#include "nav/attitude.hpp"
#include "nav/earth.hpp"
#include "nav/invariant_error.hpp"

namespace nav {

const char* toString(Status s) {
  switch (s) {
    case Status::kOk: return "ok";
    case Status::kNotInitialised: return "not initialised";
    case Status::kRejectedByGate: return "rejected by the innovation gate";
    case Status::kNumericalError: return "numerical error";
    case Status::kResetToFix: return "reset to the fix after a run of rejected fixes";
    case Status::kBadInput: return "bad input";
    case Status::kFixTooOld: return "fix older than the state history";
    case Status::kFixInFuture: return "fix valid after the current filter time";
  }
  return "unknown";
}

namespace {

bool positive(const Eigen::Vector3d& v) { return (v.array() > 0.0).all() && v.allFinite(); }
bool nonNegative(const Eigen::Vector3d& v) { return (v.array() >= 0.0).all() && v.allFinite(); }

Eigen::Vector3d orIfZero(const Eigen::Vector3d& v, const Eigen::Vector3d& fallback) {
  Eigen::Vector3d out;
  for (int i = 0; i < 3; ++i) out(i) = v(i) > 0.0 ? v(i) : fallback(i);
  return out;
}

}  // namespace

template <int N>
Eigen::Matrix<double, N, N> initialCovariance(const FilterConfig& cfg, const NavState& s0) {
  const earth::Radii r = earth::radii(s0.lat);
  Eigen::Matrix<double, N, 1> sd;
  sd(0) = cfg.p0.pos_enu.y() / (r.M + s0.h);
  sd(1) = cfg.p0.pos_enu.x() / ((r.N + s0.h) * std::cos(s0.lat));
  sd(2) = cfg.p0.pos_enu.z();
  sd.template segment<3>(state::kVel.index) = cfg.p0.vel_enu;
  sd.template segment<3>(state::kAtt.index) = cfg.p0.att_enu;
  using L = StateLayout<N>;
  if constexpr (L::kHasBias) {
    sd.template segment<3>(L::kGyroDrift.index) = orIfZero(cfg.p0.gyro_drift, cfg.imu.gyro_drift.sigma);
    sd.template segment<3>(L::kAccelBias.index) = orIfZero(cfg.p0.accel_bias, cfg.imu.accel_bias.sigma);
  }
  if constexpr (L::kHasGpsError)
    sd.template segment<3>(L::kGpsError.index) = orIfZero(cfg.p0.gps_error, cfg.gps_pos_error.sigma);
  if constexpr (L::kHasScale) {
    sd.template segment<3>(L::kGyroScale.index) = orIfZero(cfg.p0.gyro_scale, cfg.imu.gyro_scale.sigma);
    sd.template segment<3>(L::kAccelScale.index) = orIfZero(cfg.p0.accel_scale, cfg.imu.accel_scale.sigma);
  }
  if constexpr (L::kHasGSens)
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j)
        sd(L::kGyroGSens.index + 3 * i + j) = cfg.p0.gyro_g_sensitivity(i, j) > 0.0 ? cfg.p0.gyro_g_sensitivity(i, j)
                                                                                    : cfg.imu.gyro_g_sensitivity_sigma(i, j);
  if constexpr (L::kHasMisalign) {
    sd.template segment<6>(L::kGyroMisalign.index).setConstant(cfg.imu.gyro_misalign_sigma);
    sd.template segment<6>(L::kAccelMisalign.index).setConstant(cfg.imu.accel_misalign_sigma);
  }
  if constexpr (L::kHasGyroWander) sd.template segment<3>(L::kGyroWander.index) = cfg.imu.gyro_wander.sigma;
  if constexpr (L::kHasOdoScale) sd(L::kOdoScale.index) = cfg.odometer.scale_sigma;
  if constexpr (L::kHasSlip) {
    // The slip process's stationary sigma (before the fade at walking speed, which the NHC's
    // measurement applies: nav/nhc.hpp).
    sd(L::kSlip.index) = cfg.nhc.sigma_lateral;
    sd(L::kSlip.index + 1) = cfg.nhc.sigma_vertical;
    // The rates of a second-order pair: stationary sigma * sqrt(p), uncorrelated with the velocity.
    if constexpr (L::kSlipOrder == 2)
      for (int i = 0; i < 2; ++i) sd(L::kSlip.index + 2 + i) = cfg.nhc.pairRateSigma(i);
  }
  return sd.cwiseProduct(sd).asDiagonal();
}

template <int N>
Status Ekf<N>::initialise(const FilterConfig& cfg, const NavState& s0, const Eigen::Vector3d& gyro_drift0_b,
                          const Eigen::Vector3d& accel_bias0_b) {
  return initialise(cfg, s0, gyro_drift0_b, accel_bias0_b, initialCovariance<N>(cfg, s0));
}

template <int N>
Status Ekf<N>::initialise(const FilterConfig& cfg, const NavState& s0, const Eigen::Vector3d& gyro_drift0_b,
                          const Eigen::Vector3d& accel_bias0_b, const Matrix& P0) {
  initialised_ = false;
  const ImuNoiseModel& m = cfg.imu;
  if (!positive(m.gyro_drift.tau) || !positive(m.accel_bias.tau) || !nonNegative(m.gyro_arw) ||
      !nonNegative(m.accel_vrw) || !nonNegative(m.gyro_drift.sigma) || !nonNegative(m.accel_bias.sigma) ||
      cfg.covariance_decimation < 1 || !(cfg.gate_chi2_pos_vel > 0.0) || !(cfg.gate_chi2_pos > 0.0) ||
      !(cfg.gps_reset_after >= 0.0) || !std::isfinite(cfg.gps_reset_after) ||
      !(cfg.gps_min_pos_sigma >= 0.0) || !std::isfinite(cfg.gps_min_pos_sigma) ||
      !(cfg.gps_min_vel_sigma >= 0.0) || !std::isfinite(cfg.gps_min_vel_sigma) ||
      !(cfg.heading_coupling_min_accel >= 0.0) || !std::isfinite(cfg.heading_coupling_min_accel) ||
      cfg.covariance_full_check_interval < 1 || !(cfg.covariance_ceilings.pos_sigma_m > 0.0) ||
      !(cfg.covariance_ceilings.vel_sigma_mps > 0.0) || !(cfg.covariance_ceilings.att_sigma_rad > 0.0) ||
      !(cfg.covariance_ceilings.sensor_sigma_factor > 0.0) ||
      !P0.allFinite() || (P0.diagonal().array() < 0.0).any() || !gyro_drift0_b.allFinite() ||
      !accel_bias0_b.allFinite()) {
    return Status::kBadInput;
  }
  using L = StateLayout<N>;
  // The second-order term is written for the standard attitude error (filter_config.hpp).
  if (cfg.second_order_tilt && cfg.model == ErrorModel::kInvariant) return Status::kBadInput;
  if constexpr (L::kHasGpsError)
    if (!positive(cfg.gps_pos_error.tau) || !nonNegative(cfg.gps_pos_error.sigma)) return Status::kBadInput;
  if constexpr (L::kHasScale)
    if (!positive(m.gyro_scale.tau) || !positive(m.accel_scale.tau) || !nonNegative(m.gyro_scale.sigma) ||
        !nonNegative(m.accel_scale.sigma))
      return Status::kBadInput;
  if constexpr (L::kHasGSens)
    if (!(m.gyro_g_sensitivity_tau > 0.0) || !std::isfinite(m.gyro_g_sensitivity_tau) ||
        !m.gyro_g_sensitivity_sigma.allFinite() || (m.gyro_g_sensitivity_sigma.array() < 0.0).any())
      return Status::kBadInput;
  if constexpr (L::kHasMisalign)
    if (!(m.gyro_misalign_sigma >= 0.0) || !std::isfinite(m.gyro_misalign_sigma) || !(m.accel_misalign_sigma >= 0.0) ||
        !std::isfinite(m.accel_misalign_sigma))
      return Status::kBadInput;
  if constexpr (L::kHasGyroWander)
    if (!positive(m.gyro_wander.tau) || !nonNegative(m.gyro_wander.sigma)) return Status::kBadInput;
  if constexpr (L::kHasOdoScale)
    if (!(cfg.odometer.scale_sigma >= 0.0) || !std::isfinite(cfg.odometer.scale_sigma) || !(cfg.odometer.scale_tau > 0.0) ||
        !std::isfinite(cfg.odometer.scale_tau))
      return Status::kBadInput;
  if constexpr (L::kHasSlip)
    if (!(cfg.nhc.state_tau_lateral > 0.0) || !(cfg.nhc.state_tau_vertical > 0.0) ||
        !std::isfinite(cfg.nhc.state_tau_lateral + cfg.nhc.state_tau_vertical) ||
        !(cfg.nhc.sigma_lateral > 0.0) || !(cfg.nhc.sigma_vertical > 0.0) ||
        !std::isfinite(cfg.nhc.sigma_lateral + cfg.nhc.sigma_vertical) || !(cfg.nhc.fade_speed >= 0.0))
      return Status::kBadInput;
  // The second-order pair needs two distinct poles (error_model.hpp: tau_fast < tau / 1.05).
  if constexpr (L::kSlipOrder == 2)
    for (const Eigen::Vector2d& t : {cfg.nhc.pair_tau_lateral, cfg.nhc.pair_tau_vertical})
      if (!(t(1) > 0.0) || !(t(1) * 1.05 < t(0)) || !std::isfinite(t(0))) return Status::kBadInput;
  cfg_ = cfg;
  mech_.reset(s0);
  P_ = 0.5 * (P0 + P0.transpose());
  // The reset's inflation floor stays in the standard coordinates P0 is given in (resetToFix works there).
  p0_diag_ = P_.diagonal();
  if (invariant()) mapNavigationBlock(invariantFromStandard(s0), P_);
  gyro_drift_b_ = gyro_drift0_b;
  accel_bias_b_ = accel_bias0_b;
  gyro_drift0_b_ = gyro_drift0_b;
  accel_bias0_b_ = accel_bias0_b;
  yaw_bank_disagreement_ = std::numeric_limits<double>::quiet_NaN();
  yaw_bank_reset_ = false;
  {
    const Eigen::Matrix2d P_vel_en = P0.template block<2, 2>(state::kVel.index, state::kVel.index);
    const double tilt_var = 0.5 * (P0(state::kAtt.index, state::kAtt.index) + P0(state::kAtt.index + 1, state::kAtt.index + 1));
    yaw_bank_.stop();
    if (cfg.yaw_bank.models > 0) {
      yaw_bank_.start(cfg, s0, P_vel_en, tilt_var);
      if (!yaw_bank_.running()) return Status::kBadInput;
    }
  }
  omega_ib_b_.setZero();
  gps_error_enu_.setZero();
  gyro_scale_b_.setZero();
  accel_scale_b_.setZero();
  gyro_g_sens_b_.setZero();
  gyro_misalign_b_.setZero();
  accel_misalign_b_.setZero();
  gyro_wander_b_.setZero();
  odo_scale_ = 0.0;
  slip_v_.setZero();
  slip_a_.setZero();
  decay_ = MeanDecay{};  // the configuration's correlation times may differ from the last run's
  pending_dt_ = 0.0;
  pending_dvel_l_.setZero();
  pending_dtheta_b_.setZero();
  pending_dvel_b_.setZero();
  pending_samples_ = 0;
  rejected_since_ = std::numeric_limits<double>::quiet_NaN();
  prev_rejected_t_ = std::numeric_limits<double>::quiet_NaN();
  history_.clear();
  pushHistory(Eigen::Vector3d::Zero());
  // The sensor states' ceilings scale with the largest sigma they were given (covariance_health.hpp).
  Vector sensor_sigma = P_.diagonal().cwiseSqrt();
  const auto atLeast = [&](StateBlock b, const Eigen::Vector3d& gm_sigma, const Eigen::Vector3d& p0) {
    sensor_sigma.template segment<3>(b.index) = sensor_sigma.template segment<3>(b.index).cwiseMax(gm_sigma.cwiseMax(p0));
  };
  if constexpr (L::kHasBias) {
    atLeast(L::kGyroDrift, cfg.imu.gyro_drift.sigma, cfg.p0.gyro_drift);
    atLeast(L::kAccelBias, cfg.imu.accel_bias.sigma, cfg.p0.accel_bias);
  }
  if constexpr (L::kHasGpsError) atLeast(L::kGpsError, cfg.gps_pos_error.sigma, cfg.p0.gps_error);
  if constexpr (L::kHasScale) {
    atLeast(L::kGyroScale, cfg.imu.gyro_scale.sigma, cfg.p0.gyro_scale);
    atLeast(L::kAccelScale, cfg.imu.accel_scale.sigma, cfg.p0.accel_scale);
  }
  if constexpr (L::kHasGSens)
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) {
        double& s = sensor_sigma(L::kGyroGSens.index + 3 * i + j);
        s = std::max({s, cfg.imu.gyro_g_sensitivity_sigma(i, j), cfg.p0.gyro_g_sensitivity(i, j)});
      }
  if constexpr (L::kHasMisalign)
    for (int k = 0; k < 6; ++k) {
      double& sg = sensor_sigma(L::kGyroMisalign.index + k);
      sg = std::max(sg, cfg.imu.gyro_misalign_sigma);
      double& sa = sensor_sigma(L::kAccelMisalign.index + k);
      sa = std::max(sa, cfg.imu.accel_misalign_sigma);
    }
  if constexpr (L::kHasGyroWander) atLeast(L::kGyroWander, cfg.imu.gyro_wander.sigma, Eigen::Vector3d::Zero());
  if constexpr (L::kHasOdoScale) {
    double& s = sensor_sigma(L::kOdoScale.index);
    s = std::max(s, cfg.odometer.scale_sigma);
  }
  if constexpr (L::kHasSlip) {
    sensor_sigma(L::kSlip.index) = std::max(sensor_sigma(L::kSlip.index), cfg.nhc.sigma_lateral);
    sensor_sigma(L::kSlip.index + 1) = std::max(sensor_sigma(L::kSlip.index + 1), cfg.nhc.sigma_vertical);
    if constexpr (L::kSlipOrder == 2)
      for (int i = 0; i < 2; ++i) {
        double& s = sensor_sigma(L::kSlip.index + 2 + i);
        s = std::max(s, cfg.nhc.pairRateSigma(i));
      }
  }
  Vector ceilings = ceilingVariances<N>(cfg.covariance_ceilings, s0.lat, s0.h, sensor_sigma);
  // The invariant position error is in metres (body axes); velocity and attitude keep their units.
  if (invariant())
    ceilings.template head<3>().setConstant(cfg.covariance_ceilings.pos_sigma_m * cfg.covariance_ceilings.pos_sigma_m);
  guard_.reset(P_, ceilings, cfg.covariance_full_check_interval);
  // P0 through the full check: a well-formed one is left as it is; anything else is repaired
  // like any other P, and counted.
  guard_.check(P_, s0.t, true);
  initialised_ = true;
  return Status::kOk;
}

template <int N>
Status Ekf<N>::predict(const ImuIncrement& imu) {
  if (!initialised_) return Status::kNotInitialised;
  if (!(imu.dt > 0.0) || !imu.dtheta_b.allFinite() || !imu.dvel_b.allFinite()) return Status::kBadInput;
  using L = StateLayout<N>;
  // Every sensor state is a Gauss-Markov process about the value it was initialised with (zero,
  // or the bias the static alignment measured: error_model.cpp has F = -1 / tau on its error).
  // That error model holds only if the estimate follows the process's conditional mean,
  // b' = -(b - b0) / tau, between updates: held constant, as it was, the true error e = b - b_hat
  // gains the forcing -(b_hat - b0) / tau that P does not carry. On highway_1h's 1450 s straight
  // the z-gyro error grew to 148 deg/h RMS against the filter's 129-134 (the held estimate
  // predicts 149, the decayed one 137), and the heading with it.
  if (imu.dt != decay_.dt) {  // a log's jittering clock recomputes them, so only the layout's own
    const auto e = [&](const Eigen::Vector3d& tau) { return (-imu.dt / tau.array()).exp().matrix().eval(); };
    const ImuNoiseModel& m = cfg_.imu;
    decay_.dt = imu.dt;
    if constexpr (L::kHasBias) {
      decay_.gyro_drift = e(m.gyro_drift.tau);
      decay_.accel_bias = e(m.accel_bias.tau);
    }
    if constexpr (L::kHasScale) {
      decay_.gyro_scale = e(m.gyro_scale.tau);
      decay_.accel_scale = e(m.accel_scale.tau);
    }
    if constexpr (L::kHasGpsError) decay_.gps_error = e(cfg_.gps_pos_error.tau);
    if constexpr (L::kHasGSens) decay_.gyro_g_sens = std::exp(-imu.dt / m.gyro_g_sensitivity_tau);
    if constexpr (L::kHasOdoScale) decay_.odo_scale = std::exp(-imu.dt / cfg_.odometer.scale_tau);
    if constexpr (L::kHasGyroWander) decay_.gyro_wander = e(m.gyro_wander.tau);
    if constexpr (L::kSlipOrder == 1) {
      decay_.slip_lateral = std::exp(-imu.dt / cfg_.nhc.state_tau_lateral);
      decay_.slip_vertical = std::exp(-imu.dt / cfg_.nhc.state_tau_vertical);
    }
  }
  if constexpr (L::kHasBias) {
    gyro_drift_b_ = gyro_drift0_b_ + (gyro_drift_b_ - gyro_drift0_b_).cwiseProduct(decay_.gyro_drift);
    accel_bias_b_ = accel_bias0_b_ + (accel_bias_b_ - accel_bias0_b_).cwiseProduct(decay_.accel_bias);
  }
  if constexpr (L::kHasScale) {
    gyro_scale_b_ = gyro_scale_b_.cwiseProduct(decay_.gyro_scale);
    accel_scale_b_ = accel_scale_b_.cwiseProduct(decay_.accel_scale);
  }
  if constexpr (L::kHasGSens) gyro_g_sens_b_ *= decay_.gyro_g_sens;
  // The misalignments are random constants: nothing to decay. The in-run drift's mean is zero.
  if constexpr (L::kHasGyroWander) gyro_wander_b_ = gyro_wander_b_.cwiseProduct(decay_.gyro_wander);
  if constexpr (L::kHasOdoScale) odo_scale_ *= decay_.odo_scale;
  if constexpr (L::kHasGpsError) gps_error_enu_ = gps_error_enu_.cwiseProduct(decay_.gps_error);
  ImuIncrement c = imu;
  c.dtheta_b -= gyro_drift_b_ * imu.dt;
  c.dvel_b -= accel_bias_b_ * imu.dt;
  if constexpr (L::kHasGyroWander) c.dtheta_b -= gyro_wander_b_ * imu.dt;
  if constexpr (L::kHasScale) {
    // measured = (1 + s) true + b: the bias first, then the scale.
    c.dtheta_b = c.dtheta_b.cwiseQuotient(Eigen::Vector3d::Ones() + gyro_scale_b_);
    c.dvel_b = c.dvel_b.cwiseQuotient(Eigen::Vector3d::Ones() + accel_scale_b_);
  }
  // measured = (I + S + M) true: the cross-axis coupling of the scale-compensated increment, to
  // first order (M ~ 1e-3); the accelerometer's before the g-sensitivity uses the force.
  if constexpr (L::kHasMisalign) {
    c.dtheta_b -= gyro_misalign_b_ * c.dtheta_b;
    c.dvel_b -= accel_misalign_b_ * c.dvel_b;
  }
  // The g-sensitivity acts on the specific force the gyro feels: w = w_meas - G f, f compensated.
  if constexpr (L::kHasGSens) c.dtheta_b -= gyro_g_sens_b_ * c.dvel_b;
  if constexpr (L::kSlipOrder == 1) {
    slip_v_(0) *= decay_.slip_lateral;
    slip_v_(1) *= decay_.slip_vertical;
  } else if constexpr (L::kSlipOrder == 2) {
    // The pair's mean follows its own dynamics (error_model.hpp), exactly over the sample.
    for (int i = 0; i < 2; ++i) {
      const Eigen::Vector2d m =
          slipPairTransition(cfg_.nhc.pairP(i), cfg_.nhc.pairS(i), imu.dt) * Eigen::Vector2d(slip_v_(i), slip_a_(i));
      slip_v_(i) = m(0);
      slip_a_(i) = m(1);
    }
  }
  omega_ib_b_ = c.dtheta_b / imu.dt;
  mech_.update(c);
  if (yaw_bank_.running()) {
    // The bank takes the filter's compensated increment and its bias sigmas (yaw_bank.hpp); a
    // layout without sensor states has none to learn: the configured Gauss-Markov sigmas.
    Eigen::Vector3d var_g = cfg_.imu.gyro_drift.sigma.cwiseProduct(cfg_.imu.gyro_drift.sigma);
    Eigen::Vector3d var_a = cfg_.imu.accel_bias.sigma.cwiseProduct(cfg_.imu.accel_bias.sigma);
    if constexpr (L::kHasBias) {
      var_g = P_.diagonal().template segment<3>(L::kGyroDrift.index);
      var_a = P_.diagonal().template segment<3>(L::kAccelBias.index);
    }
    yaw_bank_.predict(c, var_g, var_a);
  }
  if (cfg_.second_order_tilt) {
    // filter_config.hpp: the mean of the specific force's second-order error, taken off.
    const Eigen::Matrix3d P_ee = P_.template block<3, 3>(state::kAtt.index, state::kAtt.index);
    const Eigen::Vector3d f_l = mech_.lastSpecificForceL();
    Eigen::Vector3d mean = 0.5 * (P_ee * f_l - P_ee.trace() * f_l);
    if constexpr (L::kHasBias) {
      const Eigen::Matrix3d C =
          P_.template block<3, 3>(state::kAtt.index, L::kAccelBias.index) * mech_.state().q_lb.toRotationMatrix().transpose();
      mean += Eigen::Vector3d(C(1, 2) - C(2, 1), C(2, 0) - C(0, 2), C(0, 1) - C(1, 0));
    }
    NavState s = mech_.state();
    s.v_l -= mean * imu.dt;
    mech_.correct(s);
  }
  pushHistory(c.dvel_b / imu.dt);
  pending_dt_ += imu.dt;
  pending_dvel_l_ += mech_.lastSpecificForceL() * imu.dt;
  if (L::kHasScale || L::kHasGSens || invariant()) {
    pending_dtheta_b_ += c.dtheta_b;
    pending_dvel_b_ += c.dvel_b;
  }
  if (++pending_samples_ >= cfg_.covariance_decimation) flushCovariance();
  return Status::kOk;
}

template <int N>
void Ekf<N>::pushHistory(const Eigen::Vector3d& f_ib_b) {
  HistorySample h;
  h.state = mech_.state();
  h.omega_ib_b = omega_ib_b_;
  h.f_ib_b = f_ib_b;
  h.f_ib_l = mech_.lastSpecificForceL();
  history_.push(h);
}

template <int N>
void Ekf<N>::flushCovariance() {
  if (pending_samples_ == 0) return;
  propagatePending(P_);
  guard_.check(P_, mech_.state().t);
  pending_dt_ = 0.0;
  pending_dvel_l_.setZero();
  pending_dtheta_b_.setZero();
  pending_dvel_b_.setZero();
  pending_samples_ = 0;
}

template <int N>
void Ekf<N>::propagatePending(Matrix& P) const {
  const NavState& s = mech_.state();
  const Eigen::Vector3d f_l = pending_dvel_l_ / pending_dt_;
  const Eigen::Vector3d f_b = pending_dvel_b_ / pending_dt_;
  Matrix F, Qc;
  layoutModel<N>(cfg_.model, s, f_l, pending_dtheta_b_ / pending_dt_, f_b, cfg_, F, Qc);
  if (cfg_.heading_coupling_min_accel > 0.0) {
    // The observability-constrained heading (filter_config.hpp): no heading column where the
    // horizontal specific force is within three sigma of what this interval's errors put in it:
    // the configured accelerometer-bias part, the white noise averaged over the interval
    // (VRW / sqrt(dt)) and, in l, the tilt's g sigma_tilt, which grows without bound in an outage.
    // The invariant filter's f is the body-frame measurement, which no tilt error enters.
    const Eigen::Vector3d& f = invariant() ? f_b : f_l;
    const Eigen::Vector3d& vrw = cfg_.imu.accel_vrw;
    double min_accel2 = cfg_.heading_coupling_min_accel * cfg_.heading_coupling_min_accel +
                        9.0 * (vrw(0) * vrw(0) + vrw(1) * vrw(1)) / pending_dt_;
    if (!invariant()) {
      const double g = earth::normalGravity(s.lat, s.h).g;
      min_accel2 += 9.0 * g * g * (P(state::kAtt.index, state::kAtt.index) + P(state::kAtt.index + 1, state::kAtt.index + 1));
    }
    if (f.template head<2>().squaredNorm() < min_accel2) {
      F(state::kVel.index + 0, state::kAtt.index + 2) = 0.0;
      F(state::kVel.index + 1, state::kAtt.index + 2) = 0.0;
    }
  }
  // Phi P Phi^T + Qd, block by block: third-order in the navigation states, exact in the Gauss-Markov ones.
  propagateCovariance<N>(F, Qc, pending_dt_, P, &gm_cache_);
}

template <int N>
typename Ekf<N>::Matrix Ekf<N>::currentCovariance() const {
  Matrix P = P_;
  if (pending_samples_ > 0) propagatePending(P);
  toStandard(P);
  return P;
}

template <int N>
typename Ekf<N>::Matrix Ekf<N>::standardCovariance() const {
  Matrix P = P_;
  toStandard(P);
  return P;
}

template <int N>
void Ekf<N>::toStandard(Matrix& P) const {
  if (invariant()) mapNavigationBlock(standardFromInvariant(mech_.state()), P);
}

template <int N>
void Ekf<N>::mapNavigationBlock(const Eigen::Matrix<double, 9, 9>& J, Matrix& P) {
  Eigen::Matrix<double, 9, N> JP;
  JP.noalias() = J * P.template topRows<9>();
  const Eigen::Matrix<double, 9, 9> Pnn = JP.template leftCols<9>() * J.transpose();
  P.template topRows<9>() = JP;
  P.template leftCols<9>() = JP.transpose();
  P.template topLeftCorner<9, 9>() = 0.5 * (Pnn + Pnn.transpose());
}

template <int N>
void Ekf<N>::feedback(const Vector& dx) {
  correct(dx);
  if (invariant()) mapNavigationBlock(invariantResetJacobian(dx.template head<9>()), P_);
}

template <int N>
void Ekf<N>::correct(const Vector& dx) {
  // The invariant filter moves the state on the group; its history takes the standard
  // equivalent of the same correction.
  Eigen::Matrix<double, 9, 1> dx_std = dx.template head<9>();
  NavState s = mech_.state();
  if (invariant()) {
    dx_std = standardFromInvariant(s) * dx_std;
    s = invariantRetract(s, dx.template head<9>());
  } else {
    s.lat -= dx_std(0);
    s.lon -= dx_std(1);
    s.h -= dx_std(2);
    s.v_l -= dx_std.template segment<3>(state::kVel.index);
    // R_true = exp(-[eps x]) R_computed.
    s.q_lb = (quatFromRotationVector(-dx_std.template segment<3>(state::kAtt.index)) * s.q_lb).normalized();
  }
  mech_.correct(s);
  // The same correction for the history, each sample at its own time (ekf.hpp).
  const Eigen::Vector3d mpu = earth::metresPerPositionUnit(s.lat, s.h, earth::radii(s.lat));
  const Eigen::Vector3d dv = dx_std.template segment<3>(state::kVel.index);
  const Eigen::Vector3d eps = dx_std.template segment<3>(state::kAtt.index);
  const Eigen::Quaterniond dq = quatFromRotationVector(-eps);
  Eigen::Vector3d db_a = Eigen::Vector3d::Zero();
  if constexpr (StateLayout<N>::kHasBias) db_a = dx.template segment<3>(StateLayout<N>::kAccelBias.index);
  // The integral of f_l over (t_i, now], as StateHistory::carryIntegral; the bias term with
  // today's R_lb (its rotation over the history is second order: db_a tau is ~0.1 mm/s).
  Eigen::Vector3d I_f = Eigen::Vector3d::Zero();
  const Eigen::Vector3d R_db_a = s.q_lb * db_a;
  for (int i = 0; i < history_.size(); ++i) {
    HistorySample& hs = history_.fromNewest(i);
    NavState& h = hs.state;
    const double tau = s.t - h.t;
    if (i > 0) {
      const HistorySample& newer = history_.fromNewest(i - 1);
      const double dt = newer.state.t - h.t;
      I_f += newer.f_ib_l * dt;
    }
    h.lat -= dx_std(0) - dv(state::kPosRowAxis[0]) * tau / mpu(0);
    h.lon -= dx_std(1) - dv(state::kPosRowAxis[1]) * tau / mpu(1);
    h.h -= dx_std(2) - dv(state::kPosRowAxis[2]) * tau;
    // The velocity error tau earlier, through the dominant terms of F (error_model.hpp): the
    // attitude error times the specific force and the accelerometer bias, dv' = -[f_l x] eps +
    // R_lb db_a (the wheel odometer's mean over its window takes the same carry, odometer.cpp).
    // Its cost: 64 samples per update, ~0.2 us per NHC update.
    h.v_l -= dv + I_f.cross(eps) - tau * R_db_a;
    h.q_lb = (dq * h.q_lb).normalized();
  }
  if (history_.size() > 0) history_.fromNewest(0).state = mech_.state();
  using L = StateLayout<N>;
  if constexpr (L::kHasBias) {
    // The states are residual errors (true minus estimate), so the estimates grow by them.
    gyro_drift_b_ += dx.template segment<3>(L::kGyroDrift.index);
    accel_bias_b_ += dx.template segment<3>(L::kAccelBias.index);
  }
  // The GPS error state is estimate minus truth, like position; the scale factors are residuals.
  if constexpr (L::kHasGpsError) gps_error_enu_ -= dx.template segment<3>(L::kGpsError.index);
  if constexpr (L::kHasScale) {
    gyro_scale_b_ += dx.template segment<3>(L::kGyroScale.index);
    accel_scale_b_ += dx.template segment<3>(L::kAccelScale.index);
  }
  if constexpr (L::kHasGSens)
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) gyro_g_sens_b_(i, j) += dx(L::kGyroGSens.index + 3 * i + j);
  if constexpr (L::kHasMisalign)
    for (int k = 0; k < 6; ++k) {
      gyro_misalign_b_(state::kMisalignRow[k], state::kMisalignCol[k]) += dx(L::kGyroMisalign.index + k);
      accel_misalign_b_(state::kMisalignRow[k], state::kMisalignCol[k]) += dx(L::kAccelMisalign.index + k);
    }
  if constexpr (L::kHasGyroWander) gyro_wander_b_ += dx.template segment<3>(L::kGyroWander.index);
  if constexpr (L::kHasOdoScale) odo_scale_ += dx(L::kOdoScale.index);
  // The slip state is estimate minus truth, like the GPS error.
  if constexpr (L::kHasSlip) slip_v_ -= dx.template segment<2>(L::kSlip.index);
  if constexpr (L::kSlipOrder == 2) slip_a_ -= dx.template segment<2>(L::kSlip.index + 2);
}

template <int N>
template <int M>
void Ekf<N>::josephUpdate(const Eigen::Matrix<double, N, M>& K, const Eigen::Matrix<double, M, N>& H,
                          const Eigen::Matrix<double, M, M>& R) {
  // The Joseph form (I - K H) P (I - K H)^T + K R K^T, evaluated through M-column products instead
  // of two N x N x N ones: T = P - K (H P), then P = T - (T H^T - K R) K^T. lazyProduct: at these
  // sizes Eigen's coefficient-based product beats its blocked GEMM, whose packing dominates.
  Eigen::Matrix<double, M, N> HP;
  HP.noalias() = H.lazyProduct(P_);
  Matrix T = P_;
  T.noalias() -= K.lazyProduct(HP);
  Eigen::Matrix<double, N, M> W;  // T H^T - K R
  W.noalias() = T.lazyProduct(H.transpose());
  W.noalias() -= K.lazyProduct(R);
  P_ = T;
  P_.noalias() -= W.lazyProduct(K.transpose());
  P_ = 0.5 * (P_ + P_.transpose()).eval();
}

template <int N>
template <int M>
void Ekf<N>::josephUpdate(const Eigen::Matrix<double, N, M>& K, const Eigen::Matrix<double, M, N>& H,
                          const Eigen::Matrix<double, M, M>& R, const Eigen::Matrix<double, N, M>& C) {
  // D = (I - K H) C K^T = (C - K (H C)) K^T; the terms are -(D + D^T), symmetric.
  Eigen::Matrix<double, M, M> HC;
  HC.noalias() = H.lazyProduct(C);
  Eigen::Matrix<double, N, M> AC = C;
  AC.noalias() -= K.lazyProduct(HC);
  josephUpdate<M>(K, H, R);
  Matrix D;
  D.noalias() = AC.lazyProduct(K.transpose());
  P_ -= D + D.transpose();
}

#define NAV_EKF_INSTANTIATE(N)                                                                                  \
  template class Ekf<N>;                                                                                       \
  template Eigen::Matrix<double, N, N> initialCovariance<N>(const FilterConfig&, const NavState&);             \
  template void Ekf<N>::josephUpdate<6>(const Eigen::Matrix<double, N, 6>&, const Eigen::Matrix<double, 6, N>&, \
                                        const Eigen::Matrix<double, 6, 6>&);                                   \
  template void Ekf<N>::josephUpdate<3>(const Eigen::Matrix<double, N, 3>&, const Eigen::Matrix<double, 3, N>&, \
                                        const Eigen::Matrix<double, 3, 3>&);                                   \
  template void Ekf<N>::josephUpdate<2>(const Eigen::Matrix<double, N, 2>&, const Eigen::Matrix<double, 2, N>&, \
                                        const Eigen::Matrix<double, 2, 2>&);                                   \
  template void Ekf<N>::josephUpdate<1>(const Eigen::Matrix<double, N, 1>&, const Eigen::Matrix<double, 1, N>&, \
                                        const Eigen::Matrix<double, 1, 1>&);                                   \
  template void Ekf<N>::josephUpdate<6>(const Eigen::Matrix<double, N, 6>&, const Eigen::Matrix<double, 6, N>&, \
                                        const Eigen::Matrix<double, 6, 6>&, const Eigen::Matrix<double, N, 6>&); \
  template void Ekf<N>::josephUpdate<3>(const Eigen::Matrix<double, N, 3>&, const Eigen::Matrix<double, 3, N>&, \
                                        const Eigen::Matrix<double, 3, 3>&, const Eigen::Matrix<double, N, 3>&); \
  template void Ekf<N>::josephUpdate<2>(const Eigen::Matrix<double, N, 2>&, const Eigen::Matrix<double, 2, N>&, \
                                        const Eigen::Matrix<double, 2, 2>&, const Eigen::Matrix<double, N, 2>&); \
  template void Ekf<N>::josephUpdate<1>(const Eigen::Matrix<double, N, 1>&, const Eigen::Matrix<double, 1, N>&, \
                                        const Eigen::Matrix<double, 1, 1>&, const Eigen::Matrix<double, N, 1>&);
NAV_EKF_INSTANTIATE(9)
NAV_EKF_INSTANTIATE(15)
NAV_EKF_INSTANTIATE(18)
NAV_EKF_INSTANTIATE(21)
NAV_EKF_INSTANTIATE(24)
NAV_EKF_INSTANTIATE(27)
NAV_EKF_INSTANTIATE(33)
NAV_EKF_INSTANTIATE(48)
NAV_EKF_INSTANTIATE(16)
NAV_EKF_INSTANTIATE(17)
NAV_EKF_INSTANTIATE(19)
#undef NAV_EKF_INSTANTIATE

}  // namespace nav
