// The error dynamics F: `full` against central differences of the mechanization's continuous
// dynamics, `paper` against the paper's equations 1-9 entry by entry; the discretisation.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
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

namespace {

// Van Loan (1978): exp([-F Qc; 0 F^T] h) holds Phi^T in its bottom-right block and Phi^-1 Qd in
// its top-right one. Its top-left block is exp(-F h), e^(h / tau) for the bias states, so for
// h >> tau the product Phi (Phi^-1 Qd) loses everything to cancellation. The exact Phi and Qd over dt
// are therefore composed from n = 2^k exact sub-steps h = dt / n with h / tau <= 1/4 (the semigroup
// property: Phi(2h) = Phi(h)^2, Qd(2h) = Phi(h) Qd(h) Phi(h)^T + Qd(h)): no truncation anywhere.
void vanLoan(const nav::Matrix15d& F, const nav::Matrix15d& Qc, double dt, nav::Matrix15d& Phi, nav::Matrix15d& Qd) {
  int k = 0;
  while (F.diagonal().cwiseAbs().maxCoeff() * dt / std::ldexp(1.0, k) > 0.25) ++k;
  const double h = std::ldexp(dt, -k);
  Eigen::Matrix<double, 30, 30> A = Eigen::Matrix<double, 30, 30>::Zero();
  A.topLeftCorner<15, 15>() = -F * h;
  A.topRightCorner<15, 15>() = Qc * h;
  A.bottomRightCorner<15, 15>() = F.transpose() * h;
  const Eigen::Matrix<double, 30, 30> B = A.exp();
  Phi = B.bottomRightCorner<15, 15>().transpose();
  Qd = Phi * B.topRightCorner<15, 15>();
  for (int i = 0; i < k; ++i) {
    Qd = (Phi * Qd * Phi.transpose() + Qd).eval();
    Phi = (Phi * Phi).eval();
  }
}

// F (in metres, as above) and Qc (normalised) at the moving point with every Gauss-Markov
// correlation time tau times 1, 2, 3 per axis.
void scaledModel(double tau, nav::Matrix15d& F, nav::Matrix15d& Qc) {
  const Point p = movingPoint();
  nav::FilterConfig cfg;
  cfg.imu.gyro_arw.setConstant(0.3 * kDeg / 60.0);
  cfg.imu.accel_vrw.setConstant(400e-6 * 9.80665);
  cfg.imu.gyro_drift.sigma.setConstant(10.0 * kDeg / 3600.0);
  cfg.imu.accel_bias.sigma.setConstant(5e-3 * 9.80665);
  cfg.imu.gyro_drift.tau = Eigen::Vector3d(1.0, 2.0, 3.0) * tau;
  cfg.imu.accel_bias.tau = Eigen::Vector3d(1.0, 2.0, 3.0) * tau;
  const nav::earth::Radii r = nav::earth::radii(p.s.lat);
  Vec15 unit = Vec15::Ones();
  unit(0) = r.M + p.s.h;
  unit(1) = (r.N + p.s.h) * std::cos(p.s.lat);
  const nav::Matrix15d S = unit.asDiagonal(), Sinv = unit.cwiseInverse().asDiagonal();
  F = S * nav::continuousF(nav::ErrorModel::kFull, p.s, p.s.q_lb * p.f_ib_b, cfg.imu) * Sinv;
  Qc = S * nav::continuousQ(cfg, p.s.q_lb.toRotationMatrix()) * S;
  // Normalised per block so that the navigation noise is not lost beside the 1/tau-sized bias noise.
  Qc.topLeftCorner<9, 9>() /= Qc.topLeftCorner<9, 9>().lpNorm<Eigen::Infinity>();
  Qc.bottomRightCorner<6, 6>() /= Qc.bottomRightCorner<6, 6>().lpNorm<Eigen::Infinity>();
}

// The blocks of a 15 x 15 matrix: nn, ns (and its transpose), ss.
struct Blocks {
  double nn, ns, ss;
};
Blocks blockNorms(const nav::Matrix15d& M) {
  return {M.topLeftCorner<9, 9>().norm(), M.topRightCorner<9, 6>().norm() + M.bottomLeftCorner<6, 9>().norm(),
          M.bottomRightCorner<6, 6>().norm()};
}

}  // namespace

// Given Gauss-Markov correlation times from 0.01 s to 1e6 s, over one IMU interval (50 Hz) and a
// decimated one (10 samples), when the filter path discretises F and Qc, then:
//   - with the navigation dynamics Fnn switched off (what is left is exactly the bias states and
//     their coupling Fns), Phi and Qd equal Van Loan's exact exponential to round-off: the
//     Gauss-Markov part is exact, not a series;
//   - with the full F, every block is within 1.5 times the series' fourth-order remainder in the
//     navigation block, evaluated with the Gauss-Markov diagonal set to zero (tau = infinity), which
//     bounds the remainder for every tau (error_model.hpp): a tolerance that does not depend on
//     dt / tau, which reaches 20 here;
//   - Phi_ss is exp(-dt/tau) and Qd_ss is sigma^2 (1 - exp(-2 dt/tau)) exactly.
TEST(ErrorModel, GaussMarkovBlocksMatchVanLoanForAnyCorrelationTime) {
  for (const double tau : {0.01, 0.05, 0.3, 3.0, 100.0, 3600.0, 1e6}) {
    for (const double dt : {0.02, 0.2}) {
      SCOPED_TRACE(testing::Message() << "tau " << tau << " dt " << dt);
      nav::Matrix15d F, Qc;
      scaledModel(tau, F, Qc);
      nav::Matrix15d Phi, Qd, Phi_x, Qd_x;

      // Fnn = 0: nothing is truncated.
      nav::Matrix15d Fs = F;
      Fs.topLeftCorner<9, 9>().setZero();
      nav::discretiseStructured<15>(Fs, Qc, dt, Phi, Qd);
      vanLoan(Fs, Qc, dt, Phi_x, Qd_x);
      // Round-off of the 30 x 30 exponential: ~1e-13 of its unit-sized entries (the existing test's floor).
      EXPECT_LE((Phi - Phi_x).norm(), 1e-13 * Phi_x.norm()) << "Fnn = 0";
      EXPECT_LE((Qd - Qd_x).norm(), 1e-13 * Qd_x.norm()) << "Fnn = 0";

      // The full F.
      nav::discretiseStructured<15>(F, Qc, dt, Phi, Qd);
      vanLoan(F, Qc, dt, Phi_x, Qd_x);
      nav::Matrix15d F0 = F;
      for (int i = 9; i < 15; ++i) F0(i, i) = 0.0;
      const nav::Matrix15d Fd = F0 * dt, Ft = Fd.transpose();
      const nav::Matrix15d T4_phi = Fd * Fd * Fd * Fd / 24.0;
      const nav::Matrix15d T4_q =
          (Fd * Fd * Fd * Qc + 3.0 * Fd * Fd * Qc * Ft + 3.0 * Fd * Qc * Ft * Ft + Qc * Ft * Ft * Ft) * dt / 24.0;
      const Blocks e_phi = blockNorms(Phi - Phi_x), e_q = blockNorms(Qd - Qd_x);
      const Blocks t_phi = blockNorms(T4_phi), t_q = blockNorms(T4_q);
      const double floor = 1e-13;
      EXPECT_LE(e_phi.nn, 1.5 * t_phi.nn + floor * Phi_x.norm());
      EXPECT_LE(e_phi.ns, 1.5 * t_phi.ns + floor * Phi_x.norm());
      EXPECT_LE(e_q.nn, 1.5 * t_q.nn + floor * Qd_x.norm());
      EXPECT_LE(e_q.ns, 1.5 * t_q.ns + floor * Qd_x.norm());
      EXPECT_LE(e_q.ss, floor * Qd_x.norm());
      EXPECT_TRUE(Phi.allFinite() && Qd.allFinite());
      for (int j = 0; j < 6; ++j) {
        const double z = F(9 + j, 9 + j) * dt;
        EXPECT_NEAR(Phi(9 + j, 9 + j), std::exp(z), 1e-15);
        // Qc(j, j) = 2 sigma^2 / tau, so sigma^2 = Qc tau / 2 = -Qc dt / (2 z).
        const double sigma2 = -Qc(9 + j, 9 + j) * dt / (2.0 * z);
        EXPECT_NEAR(Qd(9 + j, 9 + j), sigma2 * (1.0 - std::exp(2.0 * z)), 1e-14 * sigma2);
      }
    }
  }
}

// Given z = -dt/tau from -1e-8 to -1e3 (both sides of the series/closed-form switch at 0.25), when
// the Gauss-Markov coefficients are computed, then each equals a long-double evaluation of its
// defining series or closed form to 1e-13 relative, and they fall monotonically from their z = 0
// values towards zero as the correlation time shortens (weighted integrals of e^(z t)).
TEST(ErrorModel, GaussMarkovCoefficientsAreAccurateForAnyStep) {
  const auto reference = [](long double z) {
    std::array<long double, 8> r{};
    if (std::fabs(z) < 0.5L) {
      long double zm = 1.0L, fact1 = 1.0L, fact2 = 2.0L, fact3 = 6.0L, two_m = 1.0L;
      for (int m = 0; m < 40; ++m) {
        r[1] += zm / fact1;
        r[2] += zm / fact2;
        r[3] += zm / fact3;
        r[4] += two_m * zm / fact1;
        r[5] += (2.0L * two_m - 1.0L) * zm / fact2;
        r[6] += (4.0L * two_m - m - 3.0L) * zm / fact3;
        r[7] += (4.0L * two_m - 2.0L) * zm / fact3;
        zm *= z;
        two_m *= 2.0L;
        fact1 *= (m + 2);
        fact2 *= (m + 3);
        fact3 *= (m + 4);
      }
      r[0] = std::exp(z);
      return r;
    }
    const long double e = std::expm1(z);
    r[0] = std::exp(z);
    r[1] = e / z;
    r[2] = (e - z) / (z * z);
    r[3] = (e - z - z * z / 2.0L) / (z * z * z);
    r[4] = std::expm1(2.0L * z) / (2.0L * z);
    r[5] = (r[4] - r[1]) / z;
    r[6] = (r[4] - r[1]) / (z * z) - (z * (1.0L + e) - e) / (z * z * z);
    r[7] = (r[4] - 2.0L * r[1] + 1.0L) / (z * z);
    return r;
  };
  std::array<double, 8> previous{1.0, 1.0, 0.5, 1.0 / 6.0, 1.0, 0.5, 1.0 / 6.0, 1.0 / 3.0};
  for (double lz = -8.0; lz <= 3.0; lz += 0.05) {
    const double z = -std::pow(10.0, lz);
    const nav::GaussMarkovCoefficients c = nav::gaussMarkovCoefficients(z);
    const std::array<double, 8> got{c.exp_z, c.phi1, c.phi2, c.phi3, c.phi1_2z, c.chi0, c.chi1, c.psi};
    const auto ref = reference(z);
    for (int i = 0; i < 8; ++i) {
      EXPECT_NEAR(got[i], static_cast<double>(ref[i]), 1e-13 * std::fabs(static_cast<double>(ref[i])) + 1e-300)
          << "coefficient " << i << " at z = " << z;
      EXPECT_LE(got[i], previous[i] * (1.0 + 1e-15)) << "coefficient " << i << " at z = " << z;
      EXPECT_GE(got[i], 0.0);
    }
    previous = got;
  }
}

namespace {

// The slip pair's exact Phi and Qd over dt by Van Loan's exponential of the 4 x 4 block, composed
// from sub-steps of at most a quarter of the fast lag (as vanLoan above: no cancellation).
void slipPairVanLoan(double p, double s, double q, double dt, Eigen::Matrix2d& Phi, Eigen::Matrix2d& Qd) {
  Eigen::Matrix2d F;
  F << 0.0, 1.0, -p, -s;
  Eigen::Matrix2d Qc = Eigen::Matrix2d::Zero();
  Qc(1, 1) = q;
  int k = 0;
  while (s * dt / std::ldexp(1.0, k) > 0.25) ++k;
  const double h = std::ldexp(dt, -k);
  Eigen::Matrix4d A = Eigen::Matrix4d::Zero();
  A.topLeftCorner<2, 2>() = -F * h;
  A.topRightCorner<2, 2>() = Qc * h;
  A.bottomRightCorner<2, 2>() = F.transpose() * h;
  const Eigen::Matrix4d B = A.exp();
  Phi = B.bottomRightCorner<2, 2>().transpose();
  Qd = Phi * B.topRightCorner<2, 2>();
  for (int i = 0; i < k; ++i) {
    Qd = (Phi * Qd * Phi.transpose() + Qd).eval();
    Phi = (Phi * Phi).eval();
  }
}

}  // namespace

// Given second-order slip pairs from a road's roughness (0.04 s fast lag) to a slow lateral slip
// (10 s), over an IMU sample, an NHC interval and a GPS interval, when nav::slipPairDiscrete gives
// Phi and Qd, then both equal Van Loan's exponential to 1e-12 relative (round-off of the 4 x 4
// exponential and its composition), and the discrete recursion keeps the stationary covariance
// diag(sigma^2, sigma^2 p) (error_model.hpp) to 1e-12: the pair neither gains nor loses variance.
TEST(ErrorModel, SlipPairMatchesVanLoanAndKeepsItsStationaryCovariance) {
  const double sigma = 0.03;
  for (const Eigen::Vector2d& lags : {Eigen::Vector2d(0.174, 0.0397), Eigen::Vector2d(0.869, 0.198), Eigen::Vector2d(10.0, 0.5)}) {
    const double p = 1.0 / (lags(0) * lags(1)), s = (lags(0) + lags(1)) * p;
    const double q = nav::slipPairDensity(sigma, p, s);
    Eigen::Matrix2d P_stat = Eigen::Matrix2d::Zero();
    P_stat(0, 0) = sigma * sigma;
    P_stat(1, 1) = sigma * sigma * p;
    for (const double dt : {0.02, 0.1, 1.0}) {
      SCOPED_TRACE(testing::Message() << "lags " << lags.transpose() << " dt " << dt);
      Eigen::Matrix2d Phi, Qd, Phi_x, Qd_x;
      nav::slipPairDiscrete(p, s, q, dt, Phi, Qd);
      slipPairVanLoan(p, s, q, dt, Phi_x, Qd_x);
      for (int i = 0; i < 2; ++i)
        for (int j = 0; j < 2; ++j) {
          EXPECT_NEAR(Phi(i, j), Phi_x(i, j), 1e-12 * Phi_x.cwiseAbs().maxCoeff()) << i << j;
          // Per entry against its own row and column scale (x and a differ by sqrt(p)).
          EXPECT_NEAR(Qd(i, j), Qd_x(i, j), 1e-12 * std::sqrt(P_stat(i, i) * P_stat(j, j))) << i << j;
        }
      const Eigen::Matrix2d next = Phi * P_stat * Phi.transpose() + Qd;
      for (int i = 0; i < 2; ++i)
        for (int j = 0; j < 2; ++j) EXPECT_NEAR(next(i, j), P_stat(i, j), 1e-12 * std::sqrt(P_stat(i, i) * P_stat(j, j)));
    }
  }
}

// Given the 19-state layout at the moving vehicle with a correlated P, when it is propagated, then
// its first fifteen states move exactly as the 15-state filter's (the pairs drive nothing), the
// pairs' block is Phi_pair P Phi_pair^T + Qd_pair, and their cross covariance with the core is
// Phi_15 P_cross Phi_pair^T: the structured path is the exact composition of its two parts.
TEST(ErrorModel, NineteenStatePropagationIsTheCoreAndThePairsExactly) {
  const Point p = movingPoint();
  nav::FilterConfig cfg;
  cfg.imu.gyro_arw.setConstant(0.3 * kDeg / 60.0);
  cfg.imu.accel_vrw.setConstant(400e-6 * 9.80665);
  cfg.nhc.sigma_lateral = 0.03;
  cfg.nhc.sigma_vertical = 0.03;
  cfg.nhc.pair_tau_lateral = {0.869, 0.198};
  cfg.nhc.pair_tau_vertical = {0.174, 0.0397};
  const Eigen::Vector3d omega_b(0.1, -0.05, 0.3);
  Eigen::Matrix<double, 19, 19> F, Qc;
  nav::layoutModel<19>(nav::ErrorModel::kFull, p.s, p.s.q_lb * p.f_ib_b, omega_b, p.f_ib_b, cfg, F, Qc);
  ASSERT_TRUE(nav::hasFilterStructure<19>(F, Qc));
  // A random positive-definite P with every block correlated.
  Eigen::Matrix<double, 19, 19> Lr = Eigen::Matrix<double, 19, 19>::Random() * 1e-3;
  Eigen::Matrix<double, 19, 19> P = Lr * Lr.transpose() + 1e-8 * Eigen::Matrix<double, 19, 19>::Identity();
  for (const double dt : {0.02, 0.1}) {
    SCOPED_TRACE(testing::Message() << "dt " << dt);
    Eigen::Matrix<double, 19, 19> P19 = P;
    nav::propagateCovariance<19>(F, Qc, dt, P19);
    nav::Matrix15d P15 = P.topLeftCorner<15, 15>();
    const nav::Matrix15d F15 = F.topLeftCorner<15, 15>(), Q15 = Qc.topLeftCorner<15, 15>();
    nav::Matrix15d Phi15, Qd15;
    nav::discretiseStructured<15>(F15, Q15, dt, Phi15, Qd15);
    nav::propagateCovariance<15>(F15, Q15, dt, P15);
    const double scale = P.cwiseAbs().maxCoeff();
    EXPECT_LE((P19.topLeftCorner<15, 15>() - P15).cwiseAbs().maxCoeff(), 1e-14 * scale);
    // The pairs in state order [x_lat, x_up, a_lat, a_up]: a permutation to (x, a) per axis.
    Eigen::Matrix4d Phi_s = Eigen::Matrix4d::Zero(), Qd_s = Eigen::Matrix4d::Zero();
    for (int i = 0; i < 2; ++i) {
      Eigen::Matrix2d Ph, Qd;
      nav::slipPairDiscrete(-F(17 + i, 15 + i), -F(17 + i, 17 + i), Qc(17 + i, 17 + i), dt, Ph, Qd);
      for (int r = 0; r < 2; ++r)
        for (int c = 0; c < 2; ++c) {
          Phi_s(i + 2 * r, i + 2 * c) = Ph(r, c);
          Qd_s(i + 2 * r, i + 2 * c) = Qd(r, c);
        }
    }
    const Eigen::Matrix4d Pss = Phi_s * P.bottomRightCorner<4, 4>() * Phi_s.transpose() + Qd_s;
    const Eigen::Matrix<double, 15, 4> Pns = Phi15 * P.topRightCorner<15, 4>() * Phi_s.transpose();
    EXPECT_LE((P19.bottomRightCorner<4, 4>() - Pss).cwiseAbs().maxCoeff(), 1e-14 * scale);
    EXPECT_LE((P19.topRightCorner<15, 4>() - Pns).cwiseAbs().maxCoeff(), 1e-14 * scale);
    EXPECT_EQ(P19, P19.transpose());
  }
}
