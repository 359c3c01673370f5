// The error dynamics F: `full` against central differences of the mechanization's continuous
// dynamics, `paper` against the paper's equations 1-9 entry by entry; the discretisation.
#include <gtest/gtest.h>

#include <numbers>
#include <unsupported/Eigen/MatrixFunctions>

#include "nav/attitude.hpp"
#include "nav/earth.hpp"
#include "nav/error_model.hpp"
#include "nav/mechanization.hpp"
#include "tests/nav/moving_vehicle.hpp"

namespace {
constexpr double kDeg = std::numbers::pi / 180.0;
using Vec15 = Eigen::Matrix<double, 15, 1>;

using Point = testdata::MovingVehicle;
Point movingPoint() { return testdata::movingVehicle(); }

// Time derivative of the error state when the truth is p and the computed solution and the
// compensated sensors differ from it by dx (conventions of nav/error_state.hpp).
Vec15 errorDerivative(const Point& p, const Vec15& dx) {
  nav::NavState est = p.s;
  est.lat += dx(0);
  est.lon += dx(1);
  est.h += dx(2);
  est.v_l += dx.segment<3>(3);
  est.q_lb = nav::quatFromRotationVector(dx.segment<3>(6)) * p.s.q_lb;
  const Eigen::Vector3d w_c = p.omega_ib_b + dx.segment<3>(9);
  const Eigen::Vector3d f_c = p.f_ib_b + dx.segment<3>(12);
  const nav::NavDerivative dt = nav::navDerivative(p.s, p.omega_ib_b, p.f_ib_b);
  const nav::NavDerivative de = nav::navDerivative(est, w_c, f_c);
  Vec15 out;
  out.segment<3>(0) = de.r_dot - dt.r_dot;
  out.segment<3>(3) = de.v_dot_l - dt.v_dot_l;
  // E = R_est R_true^T; E' = R_est [w_est x] R_true^T - R_est [w_true x] R_true^T; eps' = vee(E').
  const Eigen::Matrix3d Re = est.q_lb.toRotationMatrix(), Rt = p.s.q_lb.toRotationMatrix();
  const Eigen::Matrix3d Ed = Re * nav::skew(de.omega_lb_b) * Rt.transpose() - Re * nav::skew(dt.omega_lb_b) * Rt.transpose();
  const Eigen::Matrix3d A = 0.5 * (Ed - Ed.transpose());
  out.segment<3>(6) = Eigen::Vector3d(A(2, 1), A(0, 2), A(1, 0));
  // Sensor errors: first-order Gauss-Markov (eqs. 4-5).
  for (int i = 0; i < 3; ++i) {
    out(9 + i) = -dx(9 + i) / p.imu.gyro_drift.tau(i);
    out(12 + i) = -dx(12 + i) / p.imu.accel_bias.tau(i);
  }
  return out;
}

}  // namespace

// Given a moving, tilted vehicle, when F(full) is compared with central differences of the
// continuous error dynamics, then every entry agrees.
TEST(ErrorModel, FullFMatchesNumericalJacobianEntryByEntry) {
  const Point p = movingPoint();
  const Eigen::Vector3d f_l = p.s.q_lb * p.f_ib_b;
  const nav::Matrix15d F = nav::continuousF(nav::ErrorModel::kFull, p.s, f_l, p.imu);
  const nav::earth::Radii r = nav::earth::radii(p.s.lat);
  // Metres per unit of each state, to compare entries on a common scale.
  Vec15 unit = Vec15::Ones();
  unit(0) = r.M + p.s.h;
  unit(1) = (r.N + p.s.h) * std::cos(p.s.lat);
  Vec15 step = Vec15::Constant(1e-4);
  step.head<3>() = Eigen::Vector3d(1.0 / unit(0), 1.0 / unit(1), 1.0);  // 1 m
  step.segment<3>(3).setConstant(1e-3);
  step.segment<3>(6).setConstant(1e-5);
  step.segment<3>(9).setConstant(1e-5);
  step.segment<3>(12).setConstant(1e-3);
  for (int j = 0; j < 15; ++j) {
    Vec15 dx = Vec15::Zero();
    dx(j) = step(j);
    const Vec15 col = (errorDerivative(p, dx) - errorDerivative(p, -dx)) / (2.0 * step(j));
    for (int i = 0; i < 15; ++i) {
      const double analytic = F(i, j) * unit(i) / unit(j);
      const double numeric = col(i) * unit(i) / unit(j);
      // Round-off of the difference quotient: ~4 eps |x'_i| / step_j, with |x'_i| in metres per
      // unit at most ~20 (m/s, m/s^2) here.
      const double roundoff = 4.0 * 2.2e-16 * 20.0 / (step(j) * unit(j));
      EXPECT_NEAR(analytic, numeric, roundoff + 1e-6 * std::abs(numeric)) << "F(" << i << "," << j << ")";
    }
  }
}

// Given the paper's equations 1-9, when F(paper) is built, then each entry is what they write and
// every other entry is zero.
TEST(ErrorModel, PaperFIsEquationsOneToNine) {
  const Point p = movingPoint();
  const Eigen::Vector3d f_l = p.s.q_lb * p.f_ib_b;
  const nav::Matrix15d F = nav::continuousF(nav::ErrorModel::kPaper, p.s, f_l, p.imu);
  const nav::earth::Radii r = nav::earth::radii(p.s.lat);
  const double Mh = r.M + p.s.h, Nh = r.N + p.s.h, phi = p.s.lat;
  const double fe = f_l.x(), fn = f_l.y(), fu = f_l.z();
  const Eigen::Matrix3d Rbl = p.s.q_lb.toRotationMatrix();
  nav::Matrix15d E = nav::Matrix15d::Zero();
  // (1) [0 1/(M+h) 0; 1/((N+h)cos phi) 0 0; 0 0 1] on [dVe dVn dVu]
  E(0, 4) = 1.0 / Mh;
  E(1, 3) = 1.0 / (Nh * std::cos(phi));
  E(2, 5) = 1.0;
  // (2) [0 fu -fn; -fu 0 fe; fn -fe 0] on [dp dr dA], and R_b^l on df
  E(3, 7) = fu;  E(3, 8) = -fn;
  E(4, 6) = -fu; E(4, 8) = fe;
  E(5, 6) = fn;  E(5, 7) = -fe;
  E.block<3, 3>(3, 12) = Rbl;
  // (3) [0 1/(M+h) 0; -1/(N+h) 0 0; -tan(phi)/(N+h) 0 0] on dV, and R_b^l on dw
  E(6, 4) = 1.0 / Mh;
  E(7, 3) = -1.0 / Nh;
  E(8, 3) = -std::tan(phi) / Nh;
  E.block<3, 3>(6, 9) = Rbl;
  // (4), (5) -beta on the diagonal
  for (int i = 0; i < 3; ++i) {
    E(9 + i, 9 + i) = -1.0 / p.imu.gyro_drift.tau(i);
    E(12 + i, 12 + i) = -1.0 / p.imu.accel_bias.tau(i);
  }
  for (int i = 0; i < 15; ++i)
    for (int j = 0; j < 15; ++j) EXPECT_NEAR(F(i, j), E(i, j), 1e-15 * (1.0 + std::abs(E(i, j)))) << i << "," << j;
}

// Given F and Qc over one IMU interval and a decimated interval, when discretised with the
// third-order series, then every significant entry of Phi and Qd agrees with Van Loan's exact
// matrix exponential within the series' fourth-order remainder (|F| dt)^4 / 24.
TEST(ErrorModel, DiscretisationMatchesVanLoan) {
  const Point p = movingPoint();
  nav::FilterConfig cfg;
  cfg.imu = p.imu;
  cfg.imu.gyro_arw.setConstant(0.3 * kDeg / 60.0);
  cfg.imu.accel_vrw.setConstant(400e-6 * 9.80665);
  cfg.imu.gyro_drift.sigma.setConstant(10.0 * kDeg / 3600.0);
  cfg.imu.accel_bias.sigma.setConstant(5e-3 * 9.80665);
  // Compared in metres (position rows scaled by the radii) and with Qc normalised, so that the
  // reference's own round-off (~1e-13 of the largest entry) is a meaningful absolute floor.
  const nav::earth::Radii r = nav::earth::radii(p.s.lat);
  Vec15 unit = Vec15::Ones();
  unit(0) = r.M + p.s.h;
  unit(1) = (r.N + p.s.h) * std::cos(p.s.lat);
  const nav::Matrix15d S = unit.asDiagonal(), Sinv = unit.cwiseInverse().asDiagonal();
  const nav::Matrix15d F = S * nav::continuousF(nav::ErrorModel::kFull, p.s, p.s.q_lb * p.f_ib_b, cfg.imu) * Sinv;
  nav::Matrix15d Qc = S * nav::continuousQ(cfg, p.s.q_lb.toRotationMatrix()) * S;
  Qc /= Qc.lpNorm<Eigen::Infinity>();
  for (const double dt : {0.02, 0.2}) {
    nav::Matrix15d Phi, Qd;
    nav::discretise<15>(F, Qc, dt, Phi, Qd);
    Eigen::Matrix<double, 30, 30> A = Eigen::Matrix<double, 30, 30>::Zero();
    A.topLeftCorner<15, 15>() = -F * dt;
    A.topRightCorner<15, 15>() = Qc * dt;
    A.bottomRightCorner<15, 15>() = F.transpose() * dt;
    const Eigen::Matrix<double, 30, 30> B = A.exp();
    const nav::Matrix15d Phi_x = B.bottomRightCorner<15, 15>().transpose();
    const nav::Matrix15d Qd_x = Phi_x * B.topRightCorner<15, 15>();
    // The remainder of a correct third-order series is its fourth-order term plus O(dt^5).
    const nav::Matrix15d Fd = F * dt;
    const nav::Matrix15d T4_phi = Fd * Fd * Fd * Fd / 24.0;
    const nav::Matrix15d Ft = Fd.transpose();
    const nav::Matrix15d T4_q =
        (Fd * Fd * Fd * Qc + 3.0 * Fd * Fd * Qc * Ft + 3.0 * Fd * Qc * Ft * Ft + Qc * Ft * Ft * Ft) * dt / 24.0;
    const double floor = 1e-13;  // round-off of the 30 x 30 exponential, relative to its unit-size entries
    EXPECT_LE((Phi - Phi_x).norm(), 1.5 * T4_phi.norm() + floor) << "dt " << dt;
    EXPECT_LE((Qd - Qd_x).norm(), 1.5 * T4_q.norm() + floor * Qd_x.norm()) << "dt " << dt;
    // ... and it is small against what it approximates.
    EXPECT_LT((Qd - Qd_x).norm(), 1e-3 * Qd_x.norm()) << "dt " << dt;
    // The trapezoid rule many filters use misses the dt^3 / 3 noise of position through velocity.
    const nav::Matrix15d Qd_trap = 0.5 * (Phi * Qc * Phi.transpose() + Qc) * dt;
    EXPECT_GT(std::abs(Qd_trap(0, 0) - Qd_x(0, 0)), 0.3 * Qd_x(0, 0));
  }
}
