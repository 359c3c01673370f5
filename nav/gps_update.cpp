#include "nav/gps_update.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "nav/attitude.hpp"
#include "nav/earth.hpp"
#include "nav/ekf.hpp"
#include "nav/error_state.hpp"
#include "nav/innovation.hpp"
#include "nav/invariant_error.hpp"

namespace nav {

GpsMeasurementModel gpsMeasurementModel(const FilterConfig& cfg, const NavState& s, const Eigen::Vector3d& omega_ib_b,
                                        const GpsFix& fix) {
  const earth::Radii r = earth::radii(s.lat);
  const Eigen::Matrix3d R_lb = s.q_lb.toRotationMatrix();
  const Eigen::Vector3d& l_b = cfg.lever_arm_b;
  const Eigen::Vector3d l_l = R_lb * l_b;
  const Eigen::Vector3d w_il = earth::omegaIeL(s.lat) + earth::omegaElL(s.lat, s.h, r, s.v_l);
  const Eigen::Vector3d omega_lb_b = omega_ib_b - R_lb.transpose() * w_il;
  const Eigen::Vector3d lever_vel_l = R_lb * omega_lb_b.cross(l_b);

  GpsMeasurementModel m;
  m.metres_per_unit = earth::metresPerPositionUnit(s.lat, s.h, r);
  const Eigen::Vector3d d_geo = earth::enuToGeodeticDelta(s.lat, s.h, r, l_l);
  m.innovation(0) = s.lat + d_geo(0) - fix.lat;
  m.innovation(1) = wrapPi(s.lon + d_geo(1) - fix.lon);
  m.innovation(2) = s.h + d_geo(2) - fix.h;
  m.innovation.segment<3>(3) = s.v_l + lever_vel_l - fix.v_l;

  // D^-1 (N, E, U rows reordered to lat, lon, h) times the ENU lever-arm sensitivity.
  Eigen::Matrix3d Dinv = Eigen::Matrix3d::Zero();
  Dinv(0, 1) = 1.0 / m.metres_per_unit(0);
  Dinv(1, 0) = 1.0 / m.metres_per_unit(1);
  Dinv(2, 2) = 1.0;
  m.H.setZero();
  m.H.block<3, 3>(0, state::kPos.index).setIdentity();
  m.H.block<3, 3>(0, state::kAtt.index) = Dinv * (-skew(l_l));
  // v_ant = v_l + R_lb (omega_ib_b x l_b) - omega_il_l x l_l: the second term depends on the
  // attitude through l_l and on the velocity through the transport rate.
  const Eigen::Matrix3d W_v = earth::omegaElVelocityJacobian(r.M + s.h, r.N + s.h, std::tan(s.lat));
  m.H.block<3, 3>(3, state::kVel.index) = Eigen::Matrix3d::Identity() + skew(l_l) * W_v;
  m.H.block<3, 3>(3, state::kAtt.index) = -skew(R_lb * omega_ib_b.cross(l_b)) + skew(w_il) * skew(l_l);
  // A gyro drift residual dw changes the compensated rate by dw: d(v_ant) = R_lb (dw x l_b).
  m.H.block<3, 3>(3, state::kGyroDrift.index) = -R_lb * skew(l_b);

  // The receiver's sigmas, floored at the filter's own resolution (filter_config.hpp).
  const Eigen::Vector3d pos_std = fix.pos_std_enu.cwiseMax(cfg.gps_min_pos_sigma);
  Eigen::Matrix<double, 6, 1> sd;
  sd(0) = pos_std.y() / m.metres_per_unit(0);
  sd(1) = pos_std.x() / m.metres_per_unit(1);
  sd(2) = pos_std.z();
  sd.segment<3>(3) = fix.vel_std_enu.cwiseMax(cfg.gps_min_vel_sigma);
  Eigen::Matrix<double, 6, 1> var = sd.cwiseProduct(sd);
  var.head<3>() *= cfg.r_scale_position;
  var.tail<3>() *= cfg.r_scale_velocity;
  m.R = var.asDiagonal();
  return m;
}

template <int N>
void layoutMeasurement(const FilterConfig& cfg, const NavState& s, const Eigen::Vector3d& omega_ib_b,
                       const Eigen::Vector3d& f_ib_b, const Eigen::Vector3d& gps_error_enu, const GpsFix& fix,
                       GpsMeasurementModel& m, Eigen::Matrix<double, 6, N>& H) {
  using L = StateLayout<N>;
  constexpr int kCore = N < 15 ? N : 15;
  H.setZero();
  H.template leftCols<kCore>() = m.H.template leftCols<kCore>();
  if constexpr (L::kHasGpsError) {
    for (int i = 0; i < 3; ++i) {
      const int axis = state::kPosRowAxis[i];
      const double mpu = m.metres_per_unit(i);
      m.innovation(i) += gps_error_enu(axis) / mpu;
      H(i, L::kGpsError.index + axis) = 1.0 / mpu;
      const double rep_sd = std::max(fix.pos_std_enu(axis), cfg.gps_min_pos_sigma);
      const double gm_sd = cfg.gps_pos_error.sigma(axis);
      const double white_var = std::max(rep_sd * rep_sd - gm_sd * gm_sd, cfg.gps_min_pos_sigma * cfg.gps_min_pos_sigma);
      m.R(i, i) = white_var / (mpu * mpu) * cfg.r_scale_position;
    }
  }
  if constexpr (L::kHasScale) {
    const Eigen::Matrix3d R_lb = s.q_lb.toRotationMatrix();
    H.template block<3, 3>(3, L::kGyroScale.index) = -R_lb * skew(cfg.lever_arm_b) * omega_ib_b.asDiagonal();
  }
  if constexpr (L::kHasGSens) {
    const Eigen::Matrix3d J = -s.q_lb.toRotationMatrix() * skew(cfg.lever_arm_b);  // d(v_ant) / d(rate error)
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) H.template block<3, 1>(3, L::kGyroGSens.index + 3 * i + j) = J.col(i) * f_ib_b(j);
  }
  if constexpr (L::kHasMisalign || L::kHasGyroWander) {
    const Eigen::Matrix3d J = -s.q_lb.toRotationMatrix() * skew(cfg.lever_arm_b);
    for (int k = 0; k < L::kGyroMisalign.dof; ++k)
      H.template block<3, 1>(3, L::kGyroMisalign.index + k) = J.col(state::kMisalignRow[k]) * omega_ib_b(state::kMisalignCol[k]);
    if constexpr (L::kHasGyroWander) H.template block<3, 3>(3, L::kGyroWander.index) = J;
  }
}

#define NAV_LAYOUT_MEASUREMENT(N)                                                                                \
  template void layoutMeasurement<N>(const FilterConfig&, const NavState&, const Eigen::Vector3d&,              \
                                     const Eigen::Vector3d&, const Eigen::Vector3d&, const GpsFix&,            \
                                     GpsMeasurementModel&, Eigen::Matrix<double, 6, N>&);
NAV_LAYOUT_MEASUREMENT(9)
NAV_LAYOUT_MEASUREMENT(15)
NAV_LAYOUT_MEASUREMENT(18)
NAV_LAYOUT_MEASUREMENT(21)
NAV_LAYOUT_MEASUREMENT(24)
NAV_LAYOUT_MEASUREMENT(27)
NAV_LAYOUT_MEASUREMENT(33)
NAV_LAYOUT_MEASUREMENT(48)
NAV_LAYOUT_MEASUREMENT(16)
NAV_LAYOUT_MEASUREMENT(17)
NAV_LAYOUT_MEASUREMENT(19)
#undef NAV_LAYOUT_MEASUREMENT

namespace {

// No relinearisation: the one-step update of the standard filters and of delayed fixes.
// The update. With `relinearise` (the invariant filter's iterated update, Ekf::updateGps) the
// correction is refined by Gauss-Newton steps on the group after the gate has passed: at the
// candidate dx_i, relinearise gives the residual r_i of the fix against the candidate truth and its
// H_i, and dx_{i+1} = K_i (r_i + H_i dx_i), K_i from H_i (the iterated EKF's MAP step); the
// covariance update uses the last H and K. Returns the report; the gate and NIS are those of the
// first linearisation.
template <int N, int M, class Relinearise>
GpsUpdateReport applyGps(Ekf<N>& ekf, const GpsMeasurementModel& m, const Eigen::Matrix<double, 6, N>& H_n,
                         double gate, int iterations, const Relinearise& relinearise) {
  GpsUpdateReport rep;
  rep.dim = M;
  rep.gate = gate;
  Eigen::Matrix<double, M, N> H = H_n.template topRows<M>();
  const Eigen::Matrix<double, M, M> R = m.R.template topLeftCorner<M, M>();
  const Eigen::Matrix<double, M, 1> nu = m.innovation.template head<M>();
  rep.innovation.template head<M>() = nu;
  rep.innovation_m.template head<M>() = nu;
  for (int i = 0; i < 3; ++i) rep.innovation_m(i) *= m.metres_per_unit(i);

  const auto& P = ekf.covariance();
  Innovation<N, M> in;
  rep.status = gateInnovation<N, M>(P, H, nu, R, gate, in);
  rep.S.template topLeftCorner<M, M>() = in.S;
  rep.nis = in.nis;
  if (rep.status != Status::kOk) return rep;
  Eigen::LLT<Eigen::Matrix<double, M, M>>& llt = in.llt;
  const Eigen::Matrix<double, N, M>& PHt = in.PHt;
  // K = P H^T S^-1, computed as (S^-1 H P)^T since S and P are symmetric.
  Eigen::Matrix<double, N, M> K = llt.solve(PHt.transpose()).transpose();
  Eigen::Matrix<double, N, 1> dx = K * nu;
  if (!dx.allFinite() || !K.allFinite()) {
    rep.status = Status::kNumericalError;
    return rep;
  }
  for (int it = 0; it < iterations; ++it) {
    Eigen::Matrix<double, 6, 1> r;
    Eigen::Matrix<double, 6, N> H_i;
    if (!relinearise(dx, r, H_i)) break;
    const Eigen::Matrix<double, M, N> Hm = H_i.template topRows<M>();
    Eigen::Matrix<double, N, M> PHt_i;
    PHt_i.noalias() = P * Hm.transpose();
    Eigen::Matrix<double, M, M> S_i;
    S_i.noalias() = Hm * PHt_i;
    S_i += R;
    llt.compute(S_i);
    if (llt.info() != Eigen::Success) break;
    const Eigen::Matrix<double, N, M> K_i = llt.solve(PHt_i.transpose()).transpose();
    const Eigen::Matrix<double, M, 1> z = r.template head<M>() + Hm * dx;
    const Eigen::Matrix<double, N, 1> dx_i = K_i * z;
    if (!dx_i.allFinite() || !K_i.allFinite()) break;
    const double step = (dx_i - dx).squaredNorm();
    H = Hm;
    K = K_i;
    dx = dx_i;
    if (step <= 1e-18 * (1.0 + dx.squaredNorm())) break;  // converged to round-off
  }
  ekf.josephUpdate(K, H, R);
  ekf.feedback(dx);
  rep.accepted = true;
  rep.status = Status::kOk;
  return rep;
}

bool validFix(const GpsFix& f) {
  return std::isfinite(f.t) && std::isfinite(f.lat) && std::isfinite(f.lon) && std::isfinite(f.h) &&
         (f.pos_std_enu.array() > 0.0).all() && f.pos_std_enu.allFinite() && std::abs(f.lat) <= 0.5 * std::numbers::pi &&
         (!f.has_velocity || (f.v_l.allFinite() && (f.vel_std_enu.array() > 0.0).all() && f.vel_std_enu.allFinite()));
}

}  // namespace

template <int N>
GpsUpdateReport Ekf<N>::updateGps(const GpsFix& fix) {
  const GpsUpdateReport rep = updateGpsFilter(fix);
  // The bank sees every fix the filter could place in time, accepted by its gate or not: a filter
  // in the wrong heading basin may be rejecting them.
  if (yaw_bank_.running() && fix.has_velocity &&
      (rep.status == Status::kOk || rep.status == Status::kRejectedByGate || rep.status == Status::kResetToFix))
    updateYawBank(fix);
  return rep;
}

template <int N>
void Ekf<N>::updateYawBank(const GpsFix& fix) {
  HistorySample at;
  if (history_.at(fix.t, kFixTimeTolerance, at) != HistoryLookup::kOk) return;
  // The fix referred to now with the solution's own velocity change since fix.t; that change is
  // rotated by the solution's heading error, up to twice its size at 180 deg, which R takes.
  const Eigen::Vector2d dv = (mech_.state().v_l - at.state.v_l).template head<2>();
  Eigen::Matrix2d R = Eigen::Matrix2d::Zero();
  for (int i = 0; i < 2; ++i) {
    const double sd = std::max(fix.vel_std_enu(i), cfg_.gps_min_vel_sigma);
    R(i, i) = sd * sd * cfg_.r_scale_velocity + 4.0 * dv.squaredNorm();
  }
  if (!yaw_bank_.update(fix.v_l.template head<2>() + dv, R, mech_.state())) return;
  // Resolved: the filter's heading against the bank's, each with its variance. The filter takes
  // the bank's when the bank knows more (a start heading given as unknown), or when the two
  // disagree beyond 3 sigma of both (a filter that has settled in the wrong basin).
  flushCovariance();
  const Matrix P = standardCovariance();
  const int a = state::kAtt.index + 2;
  const double psi = eulerFromRotationLb(mech_.state().q_lb.toRotationMatrix()).azimuth;
  yaw_bank_disagreement_ = wrapPi(psi - yaw_bank_.heading());
  const double var_bank = yaw_bank_.headingVariance();
  const double d2 = yaw_bank_disagreement_ * yaw_bank_disagreement_;
  if (var_bank < P(a, a) || d2 > 9.0 * (P(a, a) + var_bank)) {
    resetHeading(yaw_bank_.heading(), var_bank);
    yaw_bank_reset_ = true;
    // Position and velocity were propagated with the wrong heading since the last accepted fix, and
    // the gate may be rejecting the fixes for it: they restart from this fix (resetToFix, whose
    // attitude floor is now the bank's heading variance).
    if (history_.at(fix.t, kFixTimeTolerance, at) == HistoryLookup::kOk) {
      const GpsMeasurementModel m = gpsMeasurementModel(cfg_, at.state, at.omega_ib_b, fix);
      resetToFix(m, fix, mech_.state().t);
    }
  }
}

template <int N>
void Ekf<N>::resetHeading(double heading, double heading_var) {
  if (!initialised_ || !std::isfinite(heading) || !(heading_var >= 0.0) || !std::isfinite(heading_var)) return;
  flushCovariance();
  toStandard(P_);
  NavState s = mech_.state();
  const double d = wrapPi(heading - eulerFromRotationLb(s.q_lb.toRotationMatrix()).azimuth);
  // Heading is clockwise from north, a rotation about up counter-clockwise: R_lb <- Rz(-d) R_lb.
  const Eigen::Quaterniond turn(Eigen::AngleAxisd(-d, Eigen::Vector3d::UnitZ()));
  s.q_lb = (turn * s.q_lb).normalized();
  mech_.correct(s);
  for (int i = 0; i < history_.size(); ++i) {
    NavState& h = history_.fromNewest(i).state;
    h.q_lb = (turn * h.q_lb).normalized();
  }
  gyro_drift_b_ = gyro_drift0_b_;
  accel_bias_b_ = accel_bias0_b_;
  gps_error_enu_.setZero();
  gyro_scale_b_.setZero();
  accel_scale_b_.setZero();
  gyro_g_sens_b_.setZero();
  gyro_misalign_b_.setZero();
  accel_misalign_b_.setZero();
  gyro_wander_b_.setZero();
  const auto restart = [&](int i, double var) {
    P_.row(i).setZero();
    P_.col(i).setZero();
    P_(i, i) = var;
  };
  for (int i = 9; i < N; ++i) restart(i, p0_diag_(i));
  restart(state::kAtt.index + 2, heading_var);
  // What the filter now knows of heading at the least, the floor a later resetToFix raises it to.
  p0_diag_(state::kAtt.index + 2) = heading_var;
  for (int i = state::kAtt.index; i < state::kAtt.index + 2; ++i) P_(i, i) = std::max(P_(i, i), p0_diag_(i));
  if (invariant()) mapNavigationBlock(invariantFromStandard(mech_.state()), P_);
  guard_.check(P_, s.t);
}

template <int N>
GpsUpdateReport Ekf<N>::updateGpsFilter(const GpsFix& fix) {
  GpsUpdateReport rep;
  if (!initialised_) return rep;
  if (!validFix(fix)) {
    rep.status = Status::kBadInput;
    return rep;
  }
  // The solution at the fix's time of validity.
  HistorySample at;
  switch (history_.at(fix.t, kFixTimeTolerance, at)) {
    case HistoryLookup::kOk: break;
    case HistoryLookup::kTooOld: rep.status = Status::kFixTooOld; return rep;
    case HistoryLookup::kInFuture: rep.status = Status::kFixInFuture; return rep;
  }
  flushCovariance();
  // P as the update finds it (it may have been set from outside since the last step).
  guard_.check(P_, mech_.state().t);
  // The innovation against the solution at fix.t (the newest sample, the current solution, for a
  // fix valid now); for a delayed fix the GPS error estimate taken back along its Gauss-Markov
  // mean and H referred to now.
  const double lag = mech_.state().t - at.state.t;
  const bool delayed = lag > kFixTimeTolerance;
  Eigen::Vector3d gps_error_at_fix = gps_error_enu_;
  if constexpr (StateLayout<N>::kHasGpsError)
    if (delayed)
      for (int i = 0; i < 3; ++i) gps_error_at_fix(i) *= std::exp(lag / cfg_.gps_pos_error.tau(i));
  GpsMeasurementModel m = gpsMeasurementModel(cfg_, at.state, at.omega_ib_b, fix);
  Eigen::Matrix<double, 6, N> H;
  layoutMeasurement<N>(cfg_, at.state, at.omega_ib_b, at.f_ib_b, gps_error_at_fix, fix, m, H);
  // The invariant filter: the same residual, its H in the invariant error at the fix (the chain
  // rule through standardFromInvariant; the update does not depend on the residual's coordinates).
  toFilterCoordinates<N, 6>(*this, at.state, H);
  if (delayed) referToNow(at.state.t, lag, H);
  // The invariant filter's position residual is nonlinear in the product of its attitude and
  // position errors (the fix is compared in rotated axes: r = -J(-xi_att) xi_pos, so
  // xi_att x xi_pos / 2: 9 m for 300 m and 3.4 deg after a long outage, more than the fix's
  // sigma), so it iterates: at the candidate dx the fix is compared with the candidate truth,
  // retract(state, dx), and H taken there, H(X_i) J(X_i) G(dx) on the navigation columns (G: the
  // reset Jacobian, the first-order map from the error at X_hat to that at X_i). The sensor
  // states enter the residual linearly: their part of dx is taken off through their columns.
  // Delayed fixes (their H is referred to now through Phi, not retracted) and the standard filter
  // take the single step.
  const auto relinearise = [&](const Vector& dx, Eigen::Matrix<double, 6, 1>& r, Eigen::Matrix<double, 6, N>& H_i) {
    const NavState X_i = invariantRetract(at.state, dx.template head<9>());
    GpsMeasurementModel m_i = gpsMeasurementModel(cfg_, X_i, at.omega_ib_b, fix);
    layoutMeasurement<N>(cfg_, X_i, at.omega_ib_b, at.f_ib_b, gps_error_at_fix, fix, m_i, H_i);
    const Eigen::Matrix<double, 6, 9> H_std = H_i.template leftCols<9>();
    H_i.template leftCols<9>().noalias() =
        H_std * standardFromInvariant(X_i) * invariantResetJacobian(dx.template head<9>());
    r = m_i.innovation;
    if constexpr (N > 9) r.noalias() -= H_i.template rightCols<N - 9>() * dx.template tail<N - 9>();
    return r.allFinite() && H_i.allFinite();
  };
  const int iterations = invariant() && !delayed ? kInvariantUpdateIterations : 0;
  rep = fix.has_velocity ? applyGps<N, 6>(*this, m, H, cfg_.gate_chi2_pos_vel, iterations, relinearise)
                         : applyGps<N, 3>(*this, m, H, cfg_.gate_chi2_pos, iterations, relinearise);
  rep.lag = lag;
  const double t = mech_.state().t;
  if (rep.status != Status::kRejectedByGate) {
    if (rep.accepted) {
      rejected_since_ = std::numeric_limits<double>::quiet_NaN();
      prev_rejected_t_ = std::numeric_limits<double>::quiet_NaN();
      guard_.check(P_, t);
    }
    return rep;
  }
  if (std::isnan(rejected_since_)) rejected_since_ = t;
  if (cfg_.gps_reset_after > 0.0 && t - rejected_since_ >= cfg_.gps_reset_after) {
    resetToFix(m, fix, t);
    rep.status = Status::kResetToFix;
  } else {
    rememberRejected(m, t);
  }
  return rep;
}

template <int N>
void Ekf<N>::referToNow(double t_fix, double lag, Eigen::Matrix<double, 6, N>& H) const {
  Eigen::Vector3d f_l, omega_b, f_b;
  history_.meanInputsSince(t_fix, kFixTimeTolerance, f_l, omega_b, f_b);
  Matrix F, Qc;
  layoutModel<N>(cfg_.model, mech_.state(), f_l, omega_b, f_b, cfg_, F, Qc);
  const Matrix A = -lag * F;
  Matrix Phi_back = Matrix::Identity() + A;
  Phi_back.noalias() += 0.5 * A.lazyProduct(A);
  const Eigen::Matrix<double, 6, N> H_fix = H;
  H.noalias() = H_fix.lazyProduct(Phi_back);
}

template <int N>
void Ekf<N>::rememberRejected(const GpsMeasurementModel& m, double t) {
  prev_rejected_t_ = t;
  prev_rejected_innovation_ = m.innovation.template head<3>();
  prev_rejected_var_ = m.R.diagonal().template head<3>();
}

template <int N>
void Ekf<N>::resetToFix(const GpsMeasurementModel& m, const GpsFix& fix, double t) {
  constexpr int V = state::kVel.index;
  // The reset is written in the standard coordinates; an invariant filter's P goes there and back.
  toStandard(P_);
  // Attitude and sensor errors: variances raised to at least their initial values (ekf.hpp).
  for (int i = state::kAtt.index; i < N; ++i) P_(i, i) = std::max(P_(i, i), p0_diag_(i));
  // The innovation is predicted minus measured in the error-state units (rad, rad, m, m/s), so
  // feeding it back as the position (velocity) error puts the predicted antenna on the fix.
  Vector dx = Vector::Zero();
  dx.template head<3>() = m.innovation.template head<3>();
  Eigen::Matrix<double, 6, 6> Ppv = Eigen::Matrix<double, 6, 6>::Zero();  // the new position-velocity block
  for (int i = 0; i < 3; ++i) Ppv(i, i) = m.R(i, i);
  // Position rows in metres: lat -> north (metres_per_unit 0), lon -> east (1), h -> up (2); the
  // velocity state is E, N, U, so position row i pairs with velocity axis state::kPosRowAxis[i].
  const double dt = t - prev_rejected_t_;
  if (fix.has_velocity) {
    dx.template segment<3>(V) = m.innovation.template segment<3>(3);
    for (int i = 0; i < 3; ++i) Ppv(3 + i, 3 + i) = m.R(3 + i, 3 + i);
  } else if (dt > 0.0) {
    // dv = (nu2 - nu1) / dt per axis, variance (R1 + R2) / dt^2 + drift + random walk.
    double att_var = 0.0, ba_var = 0.0;
    for (int i = 0; i < 3; ++i) att_var = std::max(att_var, P_(state::kAtt.index + i, state::kAtt.index + i));
    if constexpr (StateLayout<N>::kHasBias)
      for (int i = 0; i < 3; ++i) ba_var = std::max(ba_var, P_(state::kAccelBias.index + i, state::kAccelBias.index + i));
    const double f2 = (pending_samples_ > 0 ? pending_dvel_l_ / pending_dt_ : mech_.lastSpecificForceL()).squaredNorm();
    const double drift_var = 0.25 * dt * dt * (f2 * att_var + ba_var);
    for (int i = 0; i < 3; ++i) {
      const double mpu = m.metres_per_unit(i);
      const int axis = state::kPosRowAxis[i];
      const double r1 = prev_rejected_var_(i) * mpu * mpu, r2 = m.R(i, i) * mpu * mpu;  // [m^2]
      const double vrw = cfg_.imu.accel_vrw(axis) * std::sqrt(cfg_.q_scale_velocity);
      dx(V + axis) = (m.innovation(i) - prev_rejected_innovation_(i)) * mpu / dt;
      Ppv(3 + axis, 3 + axis) = (r1 + r2) / (dt * dt) + drift_var + vrw * vrw * dt / 3.0;
      Ppv(i, 3 + axis) = Ppv(3 + axis, i) = r2 / (dt * mpu);  // cov(position row i [unit], velocity [m/s])
    }
  } else {
    // No earlier fix to difference with: keep the velocity, inflate its variance (ekf.hpp).
    const double T = std::max(cfg_.gps_reset_after, 1e-3);
    for (int i = 0; i < 3; ++i) {
      const int axis = state::kPosRowAxis[i];
      const double nu_m = m.innovation(i) * m.metres_per_unit(i);
      Ppv(3 + axis, 3 + axis) = std::max({P_(V + axis, V + axis), p0_diag_(V + axis), nu_m * nu_m / (T * T)});
    }
  }
  if (invariant()) dx.template head<9>() = invariantFromStandard(mech_.state()) * dx.template head<9>().eval();
  correct(dx);  // no covariance reset: the position and velocity rows are replaced below
  for (int i = 0; i < 6; ++i) {
    P_.row(i).setZero();
    P_.col(i).setZero();
  }
  P_.template topLeftCorner<6, 6>() = Ppv;
  if (invariant()) mapNavigationBlock(invariantFromStandard(mech_.state()), P_);
  guard_.check(P_, t);
  // The run of rejected fixes is over: the filter now agrees with this one.
  rejected_since_ = std::numeric_limits<double>::quiet_NaN();
  prev_rejected_t_ = std::numeric_limits<double>::quiet_NaN();
}

#define NAV_GPS_INSTANTIATE(N)                                                  \
  template GpsUpdateReport Ekf<N>::updateGps(const GpsFix&);                   \
  template GpsUpdateReport Ekf<N>::updateGpsFilter(const GpsFix&);             \
  template void Ekf<N>::updateYawBank(const GpsFix&);                          \
  template void Ekf<N>::resetHeading(double, double);                          \
  template void Ekf<N>::resetToFix(const GpsMeasurementModel&, const GpsFix&, double); \
  template void Ekf<N>::rememberRejected(const GpsMeasurementModel&, double);            \
  template void Ekf<N>::referToNow(double, double, Eigen::Matrix<double, 6, N>&) const;
NAV_GPS_INSTANTIATE(9)
NAV_GPS_INSTANTIATE(15)
NAV_GPS_INSTANTIATE(18)
NAV_GPS_INSTANTIATE(21)
NAV_GPS_INSTANTIATE(24)
NAV_GPS_INSTANTIATE(27)
NAV_GPS_INSTANTIATE(33)
NAV_GPS_INSTANTIATE(48)
NAV_GPS_INSTANTIATE(16)
NAV_GPS_INSTANTIATE(17)
NAV_GPS_INSTANTIATE(19)
#undef NAV_GPS_INSTANTIATE

}  // namespace nav
