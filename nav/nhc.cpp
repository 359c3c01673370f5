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

template <int N>
NhcUpdateReport updateNhc(Ekf<N>& ekf, const NhcConfig& c) {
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
  Eigen::Vector2d nu;
  Eigen::Matrix<double, 2, N> H;
  nhcMeasurement<N>(c, s, ekf.lastOmegaIbB(), f_ib_b, nu, H);
  toFilterCoordinates<N, 2>(ekf, s, H);
  // The marginal noise (the lateral part grows with the slip of a cornering car) for the gate and
  // the NIS; the update's white-equivalent R (filter_config.hpp).
  const Eigen::Vector3d v_v = c.R_vb * (s.q_lb.conjugate() * s.v_l);
  const double a_lat = v_v.y() * ekf.lastOmegaIbB().z();
  // The cornering slip K s a_lat (the rear axle slides out of a left turn, omega_z > 0, to the right).
  const double slip = c.slip_per_lateral_accel * v_v.y() * a_lat;
  using L = StateLayout<N>;
  Eigen::Matrix2d R = Eigen::Matrix2d::Zero(), R_u;
  if constexpr (L::kHasSlip) {
    // The car's random slip is a state (estimate minus truth: H = -I there) and the cornering
    // slip its known mean; what is left is exact up to residual_sigma (filter_config.hpp).
    if (!(c.residual_sigma > 0.0) || !std::isfinite(c.residual_sigma)) {
      rep.status = Status::kBadInput;
      return rep;
    }
    nu(0) -= slip + ekf.slipVelocity()(0);
    nu(1) -= ekf.slipVelocity()(1);
    H(0, L::kSlip.index) = -1.0;
    H(1, L::kSlip.index + 1) = -1.0;
    R = Eigen::Matrix2d::Identity() * (c.residual_sigma * c.residual_sigma);
    R_u = R;
  } else {
    R(0, 0) = c.sigma_lateral * c.sigma_lateral + slip * slip;
    R(1, 1) = c.sigma_vertical * c.sigma_vertical;
    const double dt_u = c.every_samples * (h.fromNewest(0).state.t - h.fromNewest(1).state.t);
    R_u = R;
    R_u(0, 0) *= std::max(1.0, 2.0 * c.tau_lateral / dt_u);
    R_u(1, 1) *= std::max(1.0, 2.0 * c.tau_vertical / dt_u);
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
  template NhcUpdateReport updateNhc<N>(Ekf<N>&, const NhcConfig&);
NAV_NHC_INSTANTIATE(9)
NAV_NHC_INSTANTIATE(15)
NAV_NHC_INSTANTIATE(18)
NAV_NHC_INSTANTIATE(21)
NAV_NHC_INSTANTIATE(24)
NAV_NHC_INSTANTIATE(27)
NAV_NHC_INSTANTIATE(33)
NAV_NHC_INSTANTIATE(16)
NAV_NHC_INSTANTIATE(17)
#undef NAV_NHC_INSTANTIATE

}  // namespace nav
