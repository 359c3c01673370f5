#include "nav/invariant_error.hpp"

#include <cmath>

#include "nav/attitude.hpp"
#include "nav/earth.hpp"

namespace nav {

namespace {

constexpr int P = 0, V = 3, A = 6;

// Theta: (dlat, dlon, dh) -> the rotation [rad, in l] between the l-frames of two points that far
// apart: a latitude step turns l about its east axis by -dlat, a longitude step about the Earth's
// axis, (0, cos lat, sin lat) in l.
Eigen::Matrix3d frameRotationPerPositionUnit(double lat) {
  Eigen::Matrix3d T = Eigen::Matrix3d::Zero();
  T(0, 0) = -1.0;
  T(1, 1) = std::cos(lat);
  T(2, 1) = std::sin(lat);
  return T;
}

// ENU metres -> (lat, lon, h) units, and back.
Eigen::Matrix3d unitsPerMetre(const NavState& s, const earth::Radii& r) {
  Eigen::Matrix3d D = Eigen::Matrix3d::Zero();
  D(0, 1) = 1.0 / (r.M + s.h);
  D(1, 0) = 1.0 / ((r.N + s.h) * std::cos(s.lat));
  D(2, 2) = 1.0;
  return D;
}
Eigen::Matrix3d metresPerUnit(const NavState& s, const earth::Radii& r) {
  Eigen::Matrix3d D = Eigen::Matrix3d::Zero();
  D(0, 1) = (r.N + s.h) * std::cos(s.lat);
  D(1, 0) = r.M + s.h;
  D(2, 2) = 1.0;
  return D;
}

// Left Jacobian of SO(3): the translation part of the SE_2(3) exponential.
Eigen::Matrix3d leftJacobian(const Eigen::Vector3d& phi) {
  const double a2 = phi.squaredNorm();
  const Eigen::Matrix3d S = skew(phi);
  double c1, c2;  // (1 - cos a) / a^2, (a - sin a) / a^3
  if (a2 < 1e-8) {
    c1 = 0.5 - a2 / 24.0;
    c2 = 1.0 / 6.0 - a2 / 120.0;
  } else {
    const double a = std::sqrt(a2);
    c1 = (1.0 - std::cos(a)) / a2;
    c2 = (a - std::sin(a)) / (a2 * a);
  }
  return Eigen::Matrix3d::Identity() + c1 * S + c2 * S * S;
}

}  // namespace

Matrix9d standardFromInvariant(const NavState& s) {
  const earth::Radii r = earth::radii(s.lat);
  const Eigen::Matrix3d R_lb = s.q_lb.toRotationMatrix();
  const Eigen::Matrix3d J_pos = unitsPerMetre(s, r) * R_lb;
  const Eigen::Matrix3d J_theta = frameRotationPerPositionUnit(s.lat) * J_pos;
  Matrix9d J = Matrix9d::Zero();
  J.block<3, 3>(P, P) = J_pos;
  J.block<3, 3>(V, P) = skew(s.v_l) * J_theta;
  J.block<3, 3>(V, V) = R_lb;
  J.block<3, 3>(A, P) = -J_theta;
  J.block<3, 3>(A, A) = R_lb;
  return J;
}

Matrix9d invariantFromStandard(const NavState& s) {
  const earth::Radii r = earth::radii(s.lat);
  const Eigen::Matrix3d R_bl = s.q_lb.toRotationMatrix().transpose();
  const Eigen::Matrix3d Theta = frameRotationPerPositionUnit(s.lat);
  Matrix9d J = Matrix9d::Zero();
  J.block<3, 3>(P, P) = R_bl * metresPerUnit(s, r);
  J.block<3, 3>(V, P) = -R_bl * skew(s.v_l) * Theta;
  J.block<3, 3>(V, V) = R_bl;
  J.block<3, 3>(A, P) = R_bl * Theta;
  J.block<3, 3>(A, A) = R_bl;
  return J;
}

NavState invariantRetract(const NavState& s, const Vector9d& xi) {
  const Eigen::Vector3d phi = xi.segment<3>(A);
  const Eigen::Matrix3d R_lb = s.q_lb.toRotationMatrix();
  const Eigen::Matrix3d RJ = R_lb * leftJacobian(-phi);
  const Eigen::Vector3d dp_l = -RJ * xi.segment<3>(P);  // [m] in the estimate's l
  const Eigen::Vector3d dv_l = -RJ * xi.segment<3>(V);
  const earth::Radii r = earth::radii(s.lat);
  const Eigen::Vector3d dr = unitsPerMetre(s, r) * dp_l;
  const Eigen::Vector3d theta = frameRotationPerPositionUnit(s.lat) * dr;  // old l -> new l
  const Eigen::Quaterniond q_new_old = quatFromRotationVector(-theta);
  NavState out = s;
  out.lat += dr(0);
  out.lon += dr(1);
  out.h += dr(2);
  out.v_l = q_new_old * (s.v_l + dv_l);
  out.q_lb = (q_new_old * s.q_lb * quatFromRotationVector(-phi)).normalized();
  return out;
}

Matrix9d invariantResetJacobian(const Vector9d& xi) {
  const Eigen::Matrix3d S_att = 0.5 * skew(xi.segment<3>(A));
  Matrix9d G = Matrix9d::Identity();
  G.block<3, 3>(P, P) += S_att;
  G.block<3, 3>(P, A) = 0.5 * skew(xi.segment<3>(P));
  G.block<3, 3>(V, V) += S_att;
  G.block<3, 3>(V, A) = 0.5 * skew(xi.segment<3>(V));
  G.block<3, 3>(A, A) += S_att;
  return G;
}

}  // namespace nav
