#include "nav/nhc.hpp"

#include <algorithm>
#include <cmath>

#include "nav/attitude.hpp"
#include "nav/earth.hpp"
#include "nav/innovation.hpp"

namespace nav {

template <int N>
void vehicleVelocityMeasurement(const Eigen::Matrix3d& R_vb, const Eigen::Vector3d& l_b, const NavState& s,
                                const Eigen::Vector3d& omega_ib_b, const Eigen::Vector3d& f_ib_b, Eigen::Vector3d& v_v,
                                Eigen::Matrix<double, 3, N>& H) {
  using L = StateLayout<N>;
  const earth::Radii r = earth::radii(s.lat);
  const Eigen::Matrix3d R_bl = s.q_lb.toRotationMatrix().transpose();
  const Eigen::Vector3d w_il = earth::omegaIeL(s.lat) + earth::omegaElL(s.lat, s.h, r, s.v_l);
  const Eigen::Vector3d omega_lb_b = omega_ib_b - R_bl * w_il;
  v_v = R_vb * (R_bl * s.v_l + omega_lb_b.cross(l_b));
  H.setZero();
  // The transport rate depends on the velocity (W_v, as in gps_update.cpp): omega_lb_b x l_b
  // changes by [l_b x] R_bl W_v dv, 1e-7 of the direct term for a metre of lever.
  const Eigen::Matrix3d W_v = earth::omegaElVelocityJacobian(r.M + s.h, r.N + s.h, std::tan(s.lat));
  H.template block<3, 3>(0, state::kVel.index) = R_vb * (R_bl + skew(l_b) * R_bl * W_v);
  H.template block<3, 3>(0, state::kAtt.index) = R_vb * (R_bl * skew(s.v_l) + skew(l_b) * R_bl * skew(w_il));
  // d(v_v) / d(rate error): a rate error dw adds dw x l_b = -[l_b x] dw.
  const Eigen::Matrix3d J_v_w = -R_vb * skew(l_b);
  if constexpr (L::kHasBias) H.template block<3, 3>(0, L::kGyroDrift.index) = J_v_w;
  if constexpr (L::kHasScale) H.template block<3, 3>(0, L::kGyroScale.index) = J_v_w * omega_ib_b.asDiagonal();
  if constexpr (L::kHasGSens)
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) H.template block<3, 1>(0, L::kGyroGSens.index + 3 * i + j) = J_v_w.col(i) * f_ib_b(j);
  for (int k = 0; k < L::kGyroMisalign.dof; ++k)
    H.template block<3, 1>(0, L::kGyroMisalign.index + k) = J_v_w.col(state::kMisalignRow[k]) * omega_ib_b(state::kMisalignCol[k]);
  if constexpr (L::kHasGyroWander) H.template block<3, 3>(0, L::kGyroWander.index) = J_v_w;
}

template <int N>
void nhcMeasurement(const NhcConfig& c, const NavState& s, const Eigen::Vector3d& omega_ib_b,
                    const Eigen::Vector3d& f_ib_b, Eigen::Vector2d& predicted, Eigen::Matrix<double, 2, N>& H) {
  Eigen::Vector3d v_v;
  Eigen::Matrix<double, 3, N> H_v;
  vehicleVelocityMeasurement<N>(c.R_vb, c.lever_arm_b, s, omega_ib_b, f_ib_b, v_v, H_v);
  // The lateral (x) and vertical (z) rows.
  predicted = {v_v.x(), v_v.z()};
  H.row(0) = H_v.row(0);
  H.row(1) = H_v.row(2);
}

double vehicleVelocitySecondOrderVariance(const Eigen::Vector3d& a, const Eigen::Vector3d& v_l,
                                          const Eigen::Matrix<double, 6, 6>& S) {
  using Matrix6d = Eigen::Matrix<double, 6, 6>;
  const Eigen::Matrix3d avT = a * v_l.transpose();
  Matrix6d A = Matrix6d::Zero();
  A.topLeftCorner<3, 3>() = 0.25 * (avT + avT.transpose()) - 0.5 * a.dot(v_l) * Eigen::Matrix3d::Identity();
  A.topRightCorner<3, 3>() = 0.5 * skew(a);
  A.bottomLeftCorner<3, 3>() = 0.5 * skew(a).transpose();
  const Matrix6d AS = A * S;
  return 2.0 * (AS * AS).trace();
}

namespace {

using Matrix6d = Eigen::Matrix<double, 6, 6>;

// The covariance of [eps; dv] (attitude, then velocity) in the standard coordinates.
template <int N>
Matrix6d navVelocityAttitudeCovariance(const Ekf<N>& ekf) {
  constexpr int A = state::kAtt.index, V = state::kVel.index;
  Matrix6d S;
  const auto fill = [&](const Eigen::Matrix<double, N, N>& P) {
    S.topLeftCorner<3, 3>() = P.template block<3, 3>(A, A);
    S.topRightCorner<3, 3>() = P.template block<3, 3>(A, V);
    S.bottomLeftCorner<3, 3>() = P.template block<3, 3>(V, A);
    S.bottomRightCorner<3, 3>() = P.template block<3, 3>(V, V);
  };
  if (ekf.invariant()) fill(ekf.standardCovariance());
  else fill(ekf.covariance());
  return S;
}

}  // namespace

template <int N>
int nhcRestEvery(const Ekf<N>& ekf, const NhcConfig& c) {
  const IdleMotionConfig& idle = ekf.config().idle;
  const auto& h = ekf.history();
  if (!ekf.initialised() || h.size() < 2 || c.every_samples < 1 || !idle.atRest(ekf.state().v_l.norm())) return 1;
  return idle.restSpacing(c.every_samples * (h.fromNewest(0).state.t - h.fromNewest(1).state.t));
}

template <int N>
NhcUpdateReport updateNhc(Ekf<N>& ekf, const NhcConfig& c, int spacing) {
  NhcUpdateReport rep;
  if (!ekf.initialised()) return rep;
  if (!(c.sigma_lateral > 0.0) || !(c.sigma_vertical > 0.0) || !std::isfinite(c.sigma_lateral) ||
      !std::isfinite(c.sigma_vertical) || !std::isfinite(c.slip_per_lateral_accel) ||
      !(c.tau_lateral >= 0.0) || !(c.tau_vertical >= 0.0) || !std::isfinite(c.tau_lateral + c.tau_vertical) || !c.R_vb.allFinite() ||
      !c.lever_arm_b.allFinite()) {
    rep.status = Status::kBadInput;
    return rep;
  }
  const auto& h = ekf.history();
  if (h.size() < 2 || c.every_samples < 1) {
    rep.status = Status::kBadInput;
    return rep;
  }
  ekf.flushCovariance();
  const NavState& s = ekf.state();
  const Eigen::Vector3d& f_ib_b = h.fromNewest(0).f_ib_b;
  const double dt_s = h.fromNewest(0).state.t - h.fromNewest(1).state.t;  // the IMU sample's
  const double dt_u = c.every_samples * dt_s;                              // the due updates' spacing
  const double interval = (std::max(spacing, 1) * c.every_samples) * dt_s;  // since the last applied one
  using L = StateLayout<N>;
  const Eigen::Vector3d& omega_ib_b = ekf.lastOmegaIbB();
  Eigen::Vector3d v_v;
  Eigen::Matrix<double, 3, N> H_v;
  vehicleVelocityMeasurement<N>(c.R_vb, c.lever_arm_b, s, omega_ib_b, f_ib_b, v_v, H_v);
  Eigen::Vector2d nu(v_v.x(), v_v.z());
  Eigen::Matrix<double, 2, N> H;
  H.row(0) = H_v.row(0);
  H.row(1) = H_v.row(2);
  // The cornering slip K s^2 omega_z (the truth's: sim/truth_profile.cpp; the rear axle slides out
  // of a left turn, omega_z > 0, to the right) at the filter's forward speed s and last compensated
  // rate. It is known from the same model the noise comes from, and it holds with one sign through
  // a whole turn, so every layout takes it off as the known mean: its Jacobian (s through the
  // forward row, omega_z through the gyro states) joins H and the rate sample's white noise joins R.
  // (Counted as noise instead, as the white-noise layouts did until this change, its mean went into
  // the corrections turn after turn: a mean height error of -0.12 m on urban_outages_nhc.) In a turn
  // at 6 m/s the speed term alone is 0.4 mm/s per 0.05 m/s of speed error, more than the floor of R.
  const double K = c.slip_per_lateral_accel, sp = v_v.y(), w_z = omega_ib_b.z();
  const double slip = K * sp * sp * w_z;
  const double J_w = K * sp * sp;  // d slip / d omega_z
  const double arw_z = ekf.config().imu.gyro_arw.z();
  const double var_rate = dt_s > 0.0 ? J_w * J_w * arw_z * arw_z / dt_s : 0.0;
  nu(0) -= slip;
  H.row(0) -= (2.0 * K * sp * w_z) * H_v.row(1);
  if constexpr (L::kHasBias) H(0, L::kGyroDrift.index + 2) -= J_w;
  if constexpr (L::kHasScale) H(0, L::kGyroScale.index + 2) -= J_w * w_z;
  if constexpr (L::kHasGSens)
    for (int j = 0; j < 3; ++j) H(0, L::kGyroGSens.index + 6 + j) -= J_w * f_ib_b(j);
  for (int k = 0; k < L::kGyroMisalign.dof; ++k)  // the z axis' elements (2,0), (2,1)
    if (state::kMisalignRow[k] == 2) H(0, L::kGyroMisalign.index + k) -= J_w * omega_ib_b(state::kMisalignCol[k]);
  if constexpr (L::kHasGyroWander) H(0, L::kGyroWander.index + 2) -= J_w;
  toFilterCoordinates<N, 2>(ekf, s, H);
  Eigen::Matrix2d R = Eigen::Matrix2d::Zero(), R_u;
  if constexpr (L::kHasSlip) {
    // The car's random slip is a state (estimate minus truth) and the cornering slip its known
    // mean; what is left is exact up to residual_sigma (filter_config.hpp).
    if (!(c.residual_sigma > 0.0) || !std::isfinite(c.residual_sigma)) {
      rep.status = Status::kBadInput;
      return rep;
    }
    // The car's velocity carries the slip process u faded by its speed, fade(s) u (the truth's
    // model, sim/vehicle_motion.hpp): H = -fade on the slip columns. At rest the slip is then
    // unobserved, as it is: a standing car does not show it. (fade(s) u also changes with the
    // forward speed, u fade'(s), but that term is bilinear in two uncertain quantities: linearised
    // at the estimate u it would tell the filter its speed through a slip it does not know. It
    // stays out of H: 7e-6 m/s at 12 m/s for 0.05 m/s of speed error and a 0.03 m/s slip, a
    // twentieth of the floor of R.)
    const double fade = nav::slipFade(sp, c.fade_speed);
    const Eigen::Vector2d& u = ekf.slipVelocity();
    nu(0) -= fade * u(0);
    nu(1) -= fade * u(1);
    H(0, L::kSlip.index) = -fade;
    H(1, L::kSlip.index + 1) = -fade;
    R = Eigen::Matrix2d::Identity() * (c.residual_sigma * c.residual_sigma);
    R_u = R;
  } else {
    // The random slip faded by the filter's own speed as the truth's (a car at rest obeys the
    // constraint exactly), down to the conditioning floor.
    const double fade = nav::slipFade(sp, c.fade_speed), floor2 = c.residual_sigma * c.residual_sigma;
    if (!(floor2 > 0.0) || !std::isfinite(floor2)) {
      rep.status = Status::kBadInput;
      return rep;
    }
    R(0, 0) = std::pow(c.sigma_lateral * fade, 2) + floor2;
    R(1, 1) = std::pow(c.sigma_vertical * fade, 2) + floor2;
    R_u = R;
    R_u(0, 0) *= std::max(1.0, 2.0 * c.tau_lateral / dt_u);
    R_u(1, 1) *= std::max(1.0, 2.0 * c.tau_vertical / dt_u);
  }
  // The rate sample's noise through the cornering mean, in either treatment: white per sample, so
  // the update weights it as it is.
  R(0, 0) += var_rate;
  R_u(0, 0) += var_rate;
  // A stopped car rocks on its suspension (IdleMotionConfig), in both rows alike, in either
  // treatment (the slip states fade out at rest: they do not hold it).
  {
    const IdleMotionConfig& idle = ekf.config().idle;
    const double var_i = idle.variance(sp), var_iu = idle.updateVariance(sp, interval);
    for (int i = 0; i < 2; ++i) {
      R(i, i) += var_i;
      R_u(i, i) += var_iu;
    }
  }
  // The second-order terms H cannot hold (a Gaussian second-order filter's): the computed vehicle
  // velocity is a^T (I - [eps x] + [eps x]^2 / 2) (v + dv) per row a of R_vb R_bl, whose quadratic
  // part is eps^T [a x] dv (the product of the attitude and velocity errors) plus
  // eps^T (sym(a v^T) - (a . v) I) eps / 2. In a GPS outage at 12 m/s, 1 m/s of forward error and
  // 1 mrad of heading give 1 mm/s, ten times the slip layouts' floor of R; leaving it out made the
  // filter take the forward speed from the constraint (whole-state ANEES in the thousands on the
  // outage's straights). Its variance from the filter's own P: q = z^T A z, z = [eps; dv],
  // Var q = 2 tr(A S A S), added to R (the lever arm's own products are left out).
  {
    const Eigen::Matrix3d R_vl = c.R_vb * s.q_lb.conjugate().toRotationMatrix();
    const Eigen::Matrix<double, 6, 6> S6 = navVelocityAttitudeCovariance(ekf);
    const int rows[2] = {0, 2};
    for (int i = 0; i < 2; ++i) {
      const double var2 = vehicleVelocitySecondOrderVariance(R_vl.row(rows[i]).transpose(), s.v_l, S6);
      if (std::isfinite(var2) && var2 > 0.0) {
        R(i, i) += var2;
        R_u(i, i) += var2;
      }
    }
  }
  rep.innovation = nu;
  Innovation<N, 2> in;
  rep.status = updateInnovation<N, 2>(ekf, H, nu, R, R_u, c.gate_chi2, in);
  rep.S = in.S;
  rep.nis = in.nis;
  rep.accepted = rep.status == Status::kOk;
  return rep;
}

#define NAV_NHC_INSTANTIATE(N)                                                                                    \
  template void vehicleVelocityMeasurement<N>(const Eigen::Matrix3d&, const Eigen::Vector3d&, const NavState&,       \
                                              const Eigen::Vector3d&, const Eigen::Vector3d&, Eigen::Vector3d&,      \
                                              Eigen::Matrix<double, 3, N>&);                                          \
  template void nhcMeasurement<N>(const NhcConfig&, const NavState&, const Eigen::Vector3d&, const Eigen::Vector3d&, \
                                  Eigen::Vector2d&, Eigen::Matrix<double, 2, N>&);                               \
  template int nhcRestEvery<N>(const Ekf<N>&, const NhcConfig&);                                              \
  template NhcUpdateReport updateNhc<N>(Ekf<N>&, const NhcConfig&, int);
NAV_NHC_INSTANTIATE(9)
NAV_NHC_INSTANTIATE(15)
NAV_NHC_INSTANTIATE(18)
NAV_NHC_INSTANTIATE(21)
NAV_NHC_INSTANTIATE(24)
NAV_NHC_INSTANTIATE(27)
NAV_NHC_INSTANTIATE(33)
NAV_NHC_INSTANTIATE(48)
NAV_NHC_INSTANTIATE(16)
NAV_NHC_INSTANTIATE(17)
NAV_NHC_INSTANTIATE(19)
#undef NAV_NHC_INSTANTIATE

}  // namespace nav
