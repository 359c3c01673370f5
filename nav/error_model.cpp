#include "nav/error_model.hpp"

#include <cmath>

#include "nav/attitude.hpp"
#include "nav/earth.hpp"

namespace nav {

namespace {
constexpr int P = state::kPos.index;
constexpr int V = state::kVel.index;
constexpr int A = state::kAtt.index;
constexpr int G = state::kGyroDrift.index;
constexpr int B = state::kAccelBias.index;
}  // namespace

Matrix15d continuousF(ErrorModel model, const NavState& s, const Eigen::Vector3d& f_l, const ImuNoiseModel& imu) {
  const earth::Radii r = earth::radii(s.lat);
  const double Mh = r.M + s.h;
  const double Nh = r.N + s.h;
  const double c = std::cos(s.lat);
  const double sn = std::sin(s.lat);
  const double tn = std::tan(s.lat);
  const double vE = s.v_l.x(), vN = s.v_l.y();
  const Eigen::Matrix3d R_lb = s.q_lb.toRotationMatrix();

  Matrix15d F = Matrix15d::Zero();
  // Equation 1: position errors from velocity errors.
  F(P + 0, V + 1) = 1.0 / Mh;
  F(P + 1, V + 0) = 1.0 / (Nh * c);
  F(P + 2, V + 2) = 1.0;
  // Equation 2: velocity errors from misalignment (-[f_l x]) and accelerometer bias.
  F.block<3, 3>(V, A) = -skew(f_l);
  F.block<3, 3>(V, B) = R_lb;
  // Equation 3: misalignment from velocity errors (through the transport rate) and gyro drift.
  // W_v = d(omega_el_l)/d(v_l); the paper's block is -W_v.
  Eigen::Matrix3d W_v = Eigen::Matrix3d::Zero();
  W_v(0, 1) = -1.0 / Mh;
  W_v(1, 0) = 1.0 / Nh;
  W_v(2, 0) = tn / Nh;
  F.block<3, 3>(A, V) = -W_v;
  F.block<3, 3>(A, G) = R_lb;
  // Equations 4-5: first-order Gauss-Markov sensor errors.
  for (int i = 0; i < 3; ++i) {
    F(G + i, G + i) = -1.0 / imu.gyro_drift.tau(i);
    F(B + i, B + i) = -1.0 / imu.accel_bias.tau(i);
  }
  if (model == ErrorModel::kPaper) return F;

  // Full model: the remaining terms of the exact linearisation.
  const Eigen::Vector3d w_ie = earth::omegaIeL(s.lat);
  const Eigen::Vector3d w_el = earth::omegaElL(s.lat, s.h, r, s.v_l);
  const earth::Gravity g = earth::normalGravity(s.lat, s.h);
  // Position rates wrt position: radii change with latitude and height.
  const double D = Nh * c;
  const double dD_dlat = r.dN_dlat * c - Nh * sn;
  F(P + 0, P + 0) = -vN * r.dM_dlat / (Mh * Mh);
  F(P + 0, P + 2) = -vN / (Mh * Mh);
  F(P + 1, P + 0) = -vE * dD_dlat / (D * D);
  F(P + 1, P + 2) = -vE * c / (D * D);
  // E_r = d(omega_ie_l)/d(r), W_r = d(omega_el_l)/d(r); columns lat, lon, h.
  Eigen::Matrix3d E_r = Eigen::Matrix3d::Zero();
  E_r(1, 0) = -earth::kOmegaIe * sn;
  E_r(2, 0) = earth::kOmegaIe * c;
  Eigen::Matrix3d W_r = Eigen::Matrix3d::Zero();
  W_r(0, 0) = vN * r.dM_dlat / (Mh * Mh);
  W_r(1, 0) = -vE * r.dN_dlat / (Nh * Nh);
  W_r(2, 0) = vE * (1.0 / (c * c * Nh) - tn * r.dN_dlat / (Nh * Nh));
  W_r(0, 2) = vN / (Mh * Mh);
  W_r(1, 2) = -vE / (Nh * Nh);
  W_r(2, 2) = -vE * tn / (Nh * Nh);
  // Velocity: d[-(2 w_ie + w_el) x v] = [v x](2 dw_ie + dw_el) - [(2 w_ie + w_el) x] dv, and gravity.
  const Eigen::Matrix3d Sv = skew(s.v_l);
  F.block<3, 3>(V, P) = Sv * (2.0 * E_r + W_r);
  F(V + 2, P + 0) += -g.dg_dlat;
  F(V + 2, P + 2) += -g.dg_dh;
  F.block<3, 3>(V, V) = Sv * W_v - skew(2.0 * w_ie + w_el);
  // Attitude: eps' = R_lb dw - omega_il x eps - d(omega_il).
  F.block<3, 3>(A, P) = -(E_r + W_r);
  F.block<3, 3>(A, A) = -skew(w_ie + w_el);
  return F;
}

Matrix15d continuousQ(const FilterConfig& cfg, const Eigen::Matrix3d& R_lb) {
  Matrix15d Q = Matrix15d::Zero();
  const ImuNoiseModel& m = cfg.imu;
  const Eigen::Vector3d q_acc = m.accel_vrw.cwiseProduct(m.accel_vrw) * cfg.q_scale_velocity;
  const Eigen::Vector3d q_gyr = m.gyro_arw.cwiseProduct(m.gyro_arw) * cfg.q_scale_attitude;
  Q.block<3, 3>(V, V) = R_lb * q_acc.asDiagonal() * R_lb.transpose();
  Q.block<3, 3>(A, A) = R_lb * q_gyr.asDiagonal() * R_lb.transpose();
  for (int i = 0; i < 3; ++i) {
    const double sg = m.gyro_drift.sigma(i), sa = m.accel_bias.sigma(i);
    Q(G + i, G + i) = 2.0 * sg * sg / m.gyro_drift.tau(i) * cfg.q_scale_gyro;
    Q(B + i, B + i) = 2.0 * sa * sa / m.accel_bias.tau(i) * cfg.q_scale_accel;
  }
  return Q;
}

}  // namespace nav
