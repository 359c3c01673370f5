#include "nav/zupt.hpp"

#include <algorithm>
#include <cmath>

#include "nav/attitude.hpp"
#include "nav/earth.hpp"
#include "nav/innovation.hpp"

namespace nav {

template <int N>
bool StopDetector::add(const Ekf<N>& ekf) {
  const ZuptConfig& c = ekf.config().zupt;
  const auto& h = ekf.history();
  if (h.size() < 2 || c.window_samples < 2 || c.window_samples > kMaxWindow) return false;
  const HistorySample& s = h.fromNewest(0);
  if (n_ == 0) duration_ = 0.0;
  f_[static_cast<std::size_t>(n_)] = s.f_ib_b;
  w_[static_cast<std::size_t>(n_)] = s.omega_ib_b + ekf.gyroDrift();
  duration_ += s.state.t - h.fromNewest(1).state.t;
  if (++n_ < c.window_samples) return false;

  const double W = n_;
  const double dt = duration_ / W;
  mean_f_.setZero();
  mean_w_.setZero();
  for (int k = 0; k < n_; ++k) {
    mean_f_ += f_[static_cast<std::size_t>(k)];
    mean_w_ += w_[static_cast<std::size_t>(k)];
  }
  mean_f_ /= W;
  mean_w_ = mean_w_ / W - ekf.gyroDrift();
  const NavState& st = ekf.state();
  const double g = earth::normalGravity(st.lat, st.h).g;
  const Eigen::Vector3d gu = mean_f_.norm() > 0.0 ? (g * mean_f_.normalized()).eval() : Eigen::Vector3d::Zero();
  const ImuNoiseModel& m = ekf.config().imu;
  double T = 0.0;
  for (int k = 0; k < n_; ++k) {
    const Eigen::Vector3d df = f_[static_cast<std::size_t>(k)] - gu;
    const Eigen::Vector3d w = w_[static_cast<std::size_t>(k)] - ekf.gyroDrift();
    for (int i = 0; i < 3; ++i) {
      const double var_f = m.accel_vrw(i) * m.accel_vrw(i) / dt;
      const double var_w = m.gyro_arw(i) * m.gyro_arw(i) / dt + m.gyro_drift.sigma(i) * m.gyro_drift.sigma(i);
      T += df(i) * df(i) / var_f + w(i) * w(i) / var_w;
    }
  }
  statistic_ = T / W;
  stationary_ = std::isfinite(statistic_) && statistic_ < c.threshold;
  n_ = 0;
  window_duration_ = duration_;
  return true;
}

int zuptVelocityEvery(const IdleMotionConfig& idle, double window_duration) {
  return idle.restSpacing(window_duration);
}

template <int N>
ZuptUpdateReport updateZupt(Ekf<N>& ekf, const StopDetector& win, bool velocity, double velocity_interval) {
  using L = StateLayout<N>;
  ZuptUpdateReport rep;
  if (!ekf.initialised()) return rep;
  const FilterConfig& cfg = ekf.config();
  const ZuptConfig& c = cfg.zupt;
  const double T = win.duration();
  if (!(T > 0.0) || !(c.sigma_velocity > 0.0) || !std::isfinite(c.sigma_velocity)) {
    rep.status = Status::kBadInput;
    return rep;
  }
  ekf.flushCovariance();
  const NavState& s = ekf.state();
  if (s.v_l.norm() > c.max_speed) {
    rep.status = Status::kRejectedByGate;
    return rep;
  }
  const Eigen::Matrix3d R_bl = s.q_lb.toRotationMatrix().transpose();
  const Eigen::Vector3d w_ie = earth::omegaIeL(s.lat);
  Eigen::Matrix<double, 6, 1> nu;
  nu.head<3>() = s.v_l;
  nu.tail<3>() = win.meanRate() - R_bl * w_ie;
  Eigen::Matrix<double, 6, N> H = Eigen::Matrix<double, 6, N>::Zero();
  H.template block<3, 3>(0, state::kVel.index).setIdentity();
  // R_lb_computed^T w_ie = R_bl (I - [eps x]) w_ie: the predicted Earth rate moves by R_bl [w_ie x] eps,
  // which enters the residual with a minus sign.
  H.template block<3, 3>(3, state::kAtt.index) = -R_bl * skew(w_ie);
  if constexpr (L::kHasBias) H.template block<3, 3>(3, L::kGyroDrift.index).setIdentity();
  if constexpr (L::kHasScale) H.template block<3, 3>(3, L::kGyroScale.index) = win.meanRate().asDiagonal();
  if constexpr (L::kHasGSens)
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) H(3 + i, L::kGyroGSens.index + 3 * i + j) = win.meanForce()(j);
  for (int k = 0; k < L::kGyroMisalign.dof; ++k)
    H(3 + state::kMisalignRow[k], L::kGyroMisalign.index + k) = win.meanRate()(state::kMisalignCol[k]);
  if constexpr (L::kHasGyroWander) H.template block<3, 3>(3, L::kGyroWander.index).setIdentity();
  toFilterCoordinates<N, 6>(ekf, s, H);
  // The velocity's error is the car's rocking at rest (IdleMotionConfig) plus sigma_velocity,
  // weighted for the interval since the last velocity rows (at least a window: they do not overlap).
  const double speed = s.v_l.norm();
  const double var_i = cfg.idle.variance(speed), var_iu = cfg.idle.updateVariance(speed, std::max(T, velocity_interval));
  Eigen::Matrix<double, 6, 6> R = Eigen::Matrix<double, 6, 6>::Zero();
  for (int i = 0; i < 3; ++i) {
    R(i, i) = c.sigma_velocity * c.sigma_velocity + var_i;
    R(3 + i, 3 + i) = cfg.imu.gyro_arw(i) * cfg.imu.gyro_arw(i) / T;
  }
  Eigen::Matrix<double, 6, 6> R_u = R;
  for (int i = 0; i < 3; ++i) R_u(i, i) += var_iu - var_i;
  // The ZARU's noise is the window's mean white rate noise n_bar, and the same samples' noise,
  // integrated by the mechanization, is part of the attitude error at the window's end:
  // eps gains R_lb int n dt (F_eps,dw = R_lb, error_model.hpp), so E[eps n_bar^T] = R_lb ARW^2, and
  // through dv' = -f_l x eps the velocity error E[dv n_bar^T] = -(T / 2) [f_l x] R_lb ARW^2 (the
  // position's, g T^2 / 6 of it, is left out). Left out of the update, the ZARU looked independent
  // of an attitude it partly measures, and at the stops of urban_outages_nhc the attitude NEES of
  // ekf15_zupt fell to 2.5 for 3 dof (inside its band on 87 % of epochs; 98 % with C). The
  // velocity rows' error is the car's rocking, independent of the IMU's noise: no cross term. A
  // fix inside the window (which decorrelates part of it) is neglected.
  Eigen::Matrix<double, N, 6> C = Eigen::Matrix<double, N, 6>::Zero();
  {
    const Eigen::Matrix3d R_lb = s.q_lb.toRotationMatrix();
    const Eigen::Matrix3d C_eps = R_lb * cfg.imu.gyro_arw.cwiseAbs2().asDiagonal();
    Eigen::Matrix<double, 9, 3> C_nav = Eigen::Matrix<double, 9, 3>::Zero();
    C_nav.template middleRows<3>(state::kAtt.index) = C_eps;
    C_nav.template middleRows<3>(state::kVel.index) = -0.5 * T * skew(R_lb * win.meanForce()) * C_eps;
    if (ekf.invariant()) C_nav = (invariantFromStandard(s) * C_nav).eval();
    C.template block<9, 3>(0, 3) = C_nav;
  }
  if (!velocity) {
    const Eigen::Matrix<double, 3, N> H_w = H.template bottomRows<3>();
    const Eigen::Vector3d nu_w = nu.tail<3>();
    const Eigen::Matrix3d R_w = R.template bottomRightCorner<3, 3>();
    const Eigen::Matrix<double, N, 3> C_w = C.template rightCols<3>();
    Innovation<N, 3> in;
    rep.status = updateCorrelatedInnovation<N, 3>(ekf, H_w, nu_w, R_w, R_w, C_w, cfg.gate_chi2_pos, in);
    rep.nis = in.nis;
    rep.dof = 3;
  } else {
    Innovation<N, 6> in;
    rep.status = updateCorrelatedInnovation<N, 6>(ekf, H, nu, R, R_u, C, cfg.gate_chi2_pos_vel, in);
    rep.nis = in.nis;
    rep.dof = 6;
  }
  rep.accepted = rep.status == Status::kOk;
  return rep;
}

#define NAV_ZUPT_INSTANTIATE(N)                                   \
  template bool StopDetector::add<N>(const Ekf<N>&);              \
  template ZuptUpdateReport updateZupt<N>(Ekf<N>&, const StopDetector&, bool, double);
NAV_ZUPT_INSTANTIATE(9)
NAV_ZUPT_INSTANTIATE(15)
NAV_ZUPT_INSTANTIATE(18)
NAV_ZUPT_INSTANTIATE(21)
NAV_ZUPT_INSTANTIATE(24)
NAV_ZUPT_INSTANTIATE(27)
NAV_ZUPT_INSTANTIATE(33)
NAV_ZUPT_INSTANTIATE(48)
NAV_ZUPT_INSTANTIATE(16)
NAV_ZUPT_INSTANTIATE(17)
NAV_ZUPT_INSTANTIATE(19)
#undef NAV_ZUPT_INSTANTIATE

}  // namespace nav
