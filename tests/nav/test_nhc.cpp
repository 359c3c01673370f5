// The non-holonomic constraint's measurement (nav/nhc.hpp): its H is the derivative of its
// predicted lateral and vertical vehicle-frame velocity with respect to each error state, in the
// conventions of nav/error_state.hpp, checked against central differences of the prediction on a
// turning, climbing, tilted state with a lever arm and a mounting rotation, for the layout that has
// every block (33 states).
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <cmath>
#include <random>
#include <vector>

#include "nav/attitude.hpp"
#include "nav/earth.hpp"
#include "nav/nhc.hpp"
#include "nav/ekf.hpp"

namespace {

struct Point {
  nav::NavState s;
  Eigen::Vector3d omega_ib_b, f_ib_b;
};

Eigen::Vector2d predict(const nav::NhcConfig& c, const Point& p) {
  Eigen::Vector2d z;
  Eigen::Matrix<double, 2, 33> H;
  nav::nhcMeasurement<33>(c, p.s, p.omega_ib_b, p.f_ib_b, z, H);
  return z;
}

// The computed state moved by +d along error state i (the error is computed minus true for the
// navigation states, so moving the computed state by d is dx_i = d; the sensor states are residuals
// true minus estimate, which change the compensated rate as documented in error_state.hpp).
Point moved(const Point& p0, int i, double d) {
  using L = nav::StateLayout<33>;
  Point p = p0;
  if (i < 3) {
    (i == 0 ? p.s.lat : i == 1 ? p.s.lon : p.s.h) += d;
  } else if (i < 6) {
    p.s.v_l(i - 3) += d;
  } else if (i < 9) {
    p.s.q_lb = (nav::quatFromRotationVector(d * Eigen::Vector3d::Unit(i - 6)) * p.s.q_lb).normalized();
  } else if (i >= L::kGyroDrift.index && i < L::kGyroDrift.end()) {
    p.omega_ib_b(i - L::kGyroDrift.index) += d;
  } else if (i >= L::kGyroScale.index && i < L::kGyroScale.end()) {
    const int a = i - L::kGyroScale.index;
    p.omega_ib_b(a) += d * p0.omega_ib_b(a);
  } else if (i >= L::kGyroGSens.index && i < L::kGyroGSens.end()) {
    const int k = i - L::kGyroGSens.index;
    p.omega_ib_b(k / 3) += d * p0.f_ib_b(k % 3);
  }
  return p;
}

}  // namespace

TEST(Nhc, GivenATurningTiltedStateWithLeverArmAndMounting_ThenHIsTheNumericalDerivativeOfThePrediction) {
  // Given
  Point p;
  p.s.lat = 0.52;
  p.s.lon = 0.55;
  p.s.h = 120.0;
  p.s.v_l = Eigen::Vector3d(8.0, 10.0, 0.6);
  p.s.q_lb = nav::quatLbFromEuler({0.05, -0.03, 0.7});
  p.omega_ib_b = Eigen::Vector3d(0.02, -0.01, 0.3);
  p.f_ib_b = Eigen::Vector3d(0.5, 1.2, 9.9);
  nav::NhcConfig c;
  c.R_vb = nav::rotationLbFromEuler({0.02, 0.01, 0.04});
  c.lever_arm_b = Eigen::Vector3d(0.3, -1.2, 0.4);
  // When
  Eigen::Vector2d z;
  Eigen::Matrix<double, 2, 33> H;
  nav::nhcMeasurement<33>(c, p.s, p.omega_ib_b, p.f_ib_b, z, H);
  // Then
  const Eigen::Vector3d mpu = nav::earth::metresPerPositionUnit(p.s.lat, p.s.h, nav::earth::radii(p.s.lat));
  for (int i = 0; i < 33; ++i) {
    // Steps of 1e-6 of each state's natural size; position in radians of a metre.
    const double d = i < 2 ? 1e-3 / mpu(i) : 1e-6;
    const Eigen::Vector2d num = (predict(c, moved(p, i, d)) - predict(c, moved(p, i, -d))) / (2.0 * d);
    for (int r = 0; r < 2; ++r) {
      if (i < 3) {
        // Position enters only through the Earth and transport rates: H leaves it out, and the
        // derivative is below 1e-9 m/s per metre.
        EXPECT_EQ(H(r, i), 0.0);
        EXPECT_LT(std::abs(num(r)) / (i < 2 ? mpu(i) : 1.0), 1e-9) << "row " << r << " state " << i;
      } else {
        EXPECT_NEAR(H(r, i), num(r), 1e-7 * (1.0 + std::abs(num(r)))) << "row " << r << " state " << i;
      }
    }
  }
  // The columns that matter are not trivially zero.
  using L = nav::StateLayout<33>;
  const double att_norm = H.block<2, 3>(0, nav::state::kAtt.index).norm();
  const double gsens_norm = H.block<2, 9>(0, L::kGyroGSens.index).norm();
  EXPECT_GT(att_norm, 5.0);
  EXPECT_GT(gsens_norm, 1.0);
}

// The forward row is the wheel odometer's (nav/odometer.hpp): the shared vehicle-velocity
// measurement checked in all three rows, and the NHC's rows are its lateral and vertical ones.
TEST(Nhc, GivenTheSameState_ThenTheVehicleVelocityJacobianIsNumericalInEveryRowAndTheNhcTakesRowsXAndZ) {
  // Given
  Point p;
  p.s.lat = -0.61;
  p.s.lon = 2.1;
  p.s.h = 40.0;
  p.s.v_l = Eigen::Vector3d(-12.0, 4.0, -0.3);
  p.s.q_lb = nav::quatLbFromEuler({-0.04, 0.06, -2.2});
  p.omega_ib_b = Eigen::Vector3d(-0.03, 0.02, -0.25);
  p.f_ib_b = Eigen::Vector3d(-0.8, 2.0, 9.6);
  const Eigen::Matrix3d R_vb = nav::rotationLbFromEuler({0.0, 0.03, -0.05});
  const Eigen::Vector3d l_b(-0.2, -1.5, 0.3);
  const auto velocity = [&](const Point& q) {
    Eigen::Vector3d v_v;
    Eigen::Matrix<double, 3, 33> unused;
    nav::vehicleVelocityMeasurement<33>(R_vb, l_b, q.s, q.omega_ib_b, q.f_ib_b, v_v, unused);
    return v_v;
  };
  // When
  Eigen::Vector3d v_v;
  Eigen::Matrix<double, 3, 33> H;
  nav::vehicleVelocityMeasurement<33>(R_vb, l_b, p.s, p.omega_ib_b, p.f_ib_b, v_v, H);
  nav::NhcConfig c;
  c.R_vb = R_vb;
  c.lever_arm_b = l_b;
  Eigen::Vector2d z;
  Eigen::Matrix<double, 2, 33> H_nhc;
  nav::nhcMeasurement<33>(c, p.s, p.omega_ib_b, p.f_ib_b, z, H_nhc);
  // Then
  const Eigen::Vector3d mpu = nav::earth::metresPerPositionUnit(p.s.lat, p.s.h, nav::earth::radii(p.s.lat));
  for (int i = 3; i < 33; ++i) {
    const double d = 1e-6;
    const Eigen::Vector3d num = (velocity(moved(p, i, d)) - velocity(moved(p, i, -d))) / (2.0 * d);
    for (int r = 0; r < 3; ++r)
      EXPECT_NEAR(H(r, i), num(r), 1e-7 * (1.0 + std::abs(num(r)))) << "row " << r << " state " << i;
  }
  for (int i = 0; i < 3; ++i) EXPECT_EQ(H.col(i).norm(), 0.0) << "position column " << i << " (mpu " << mpu(i) << ")";
  EXPECT_EQ(z, Eigen::Vector2d(v_v.x(), v_v.z()));
  EXPECT_EQ(H_nhc.row(0), H.row(0));
  EXPECT_EQ(H_nhc.row(1), H.row(2));
  // The forward row carries the speed's attitude and rate dependence.
  EXPECT_GT((H.block<1, 3>(1, nav::state::kAtt.index).norm()), 5.0);
}

// A filter's sensor noise for these update tests, with the constraint on at the given sigmas.
nav::FilterConfig nhcTestConfig(double sigma_lateral, double sigma_vertical) {
  nav::FilterConfig cfg;
  cfg.imu.gyro_arw.setConstant(1e-3);
  cfg.imu.accel_vrw.setConstant(1e-2);
  cfg.imu.gyro_drift.sigma.setConstant(1e-4);
  cfg.imu.accel_bias.sigma.setConstant(1e-2);
  cfg.nhc.on = true;
  cfg.nhc.sigma_lateral = sigma_lateral;
  cfg.nhc.sigma_vertical = sigma_vertical;
  return cfg;
}

// The cornering slip K s^2 omega_z is known from the model the NHC's noise comes from, and it keeps
// one sign through a whole turn: every layout takes it off as the known mean. Counted as zero-mean
// noise instead (the white-noise layouts until they were changed), each turn's slip went into the
// corrections with the same sign: a mean height error of -0.12 m on urban_outages_nhc.
struct TurnUpdate {
  nav::NhcUpdateReport report;
  Eigen::Vector3d dv_l;  // the update's velocity correction [m/s]
};

TurnUpdate nhcInALeftTurn(double slip_per_lateral_accel, double lateral_mps) {
  // A 15-state filter heading north at 6 m/s in a left turn at 0.4 rad/s (2.4 m/s^2 to the left,
  // the specific force that keeps its velocity turning with the body), its velocity carrying
  // lateral_mps to the right.
  constexpr double kSpeed = 6.0, kRate = 0.4, kDt = 0.01;
  nav::FilterConfig cfg = nhcTestConfig(0.03, 0.03);
  cfg.nhc.tau_lateral = 1.0;
  cfg.nhc.slip_per_lateral_accel = slip_per_lateral_accel;
  nav::NavState s0;
  s0.lat = 0.5;
  s0.v_l = Eigen::Vector3d(lateral_mps, kSpeed, 0.0);
  nav::Ekf<15> ekf;
  EXPECT_EQ(ekf.initialise(cfg, s0, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()), nav::Status::kOk);
  EXPECT_EQ(ekf.predict(nav::incrementFromRates(kDt, kDt, Eigen::Vector3d(0, 0, kRate),
                                                Eigen::Vector3d(-kSpeed * kRate, 0, 9.8))),
            nav::Status::kOk);
  const Eigen::Vector3d v_before = ekf.state().v_l;
  TurnUpdate u;
  u.report = nav::updateNhc(ekf, cfg.nhc);
  u.dv_l = ekf.state().v_l - v_before;
  return u;
}

TEST(Nhc, GivenACarSlidingOutOfATurnByItsCorneringSlip_WhenTheNhcUpdates_ThenItTakesTheSlipOffAsTheKnownMean) {
  // Given: 1.5 deg of slip per g, so 0.038 m/s to the right at 6 m/s and 0.4 rad/s
  const double K = 1.5 * M_PI / 180.0 / 9.80665;
  const double slip = K * 6.0 * 6.0 * 0.4;
  ASSERT_NEAR(slip, 0.0385, 5e-4);
  // When the filter's velocity carries exactly that slip
  const TurnUpdate known = nhcInALeftTurn(K, slip);
  const TurnUpdate exact = nhcInALeftTurn(0.0, 0.0);  // a car with no cornering slip, on the same turn
  // Then the innovation is what it is for a car without slip (the 0.01 s step's own lateral
  // velocity, about 0.1 mm/s), and the update moves the velocity no more than it does there
  ASSERT_EQ(known.report.status, nav::Status::kOk);
  ASSERT_EQ(exact.report.status, nav::Status::kOk);
  EXPECT_NEAR(known.report.innovation(0), exact.report.innovation(0), 2e-4);
  EXPECT_LT(std::abs(exact.report.innovation(0)), 1e-3);
  EXPECT_LT((known.dv_l - exact.dv_l).norm(), 2e-4);
  // and its innovation variance carries the random slip, not the cornering slip's square (1.5e-3
  // m^2/s^2, twice the random part): only the rate sample's noise through the cornering term, K s^2
  // ARW, and the speed's share through H are added.
  EXPECT_NEAR(known.report.S(0, 0), exact.report.S(0, 0), 0.02 * exact.report.S(0, 0));
  // And a car that does not slide (lateral velocity zero) gives the slip as its innovation, with
  // the sign of the truth's model: the rear axle slides out of a left turn to the right.
  const TurnUpdate none = nhcInALeftTurn(K, 0.0);
  EXPECT_NEAR(none.report.innovation(0), -slip, 1e-3);
}

// The 17- and 19-state layouts carry the car's random slip as states (nav/error_state.hpp, estimate
// minus truth; first order, and second order with the slip's rate): the update compares the
// constrained point's velocity with the slip estimate plus the cornering mean, H = -I on the slip
// velocity columns, and the feedback moves the slip estimate.
template <int N>
void slipStatesSplitTheInnovation() {
  // Given: a filter driving north at 10 m/s whose computed velocity has 0.05 m/s sideways
  nav::FilterConfig cfg = nhcTestConfig(0.05, 0.03);
  cfg.nhc.state_tau_lateral = 1.0;
  cfg.nhc.state_tau_vertical = 0.2;
  cfg.nhc.pair_tau_lateral = {0.87, 0.2};
  cfg.nhc.pair_tau_vertical = {0.17, 0.04};
  nav::NavState s0;
  s0.lat = 0.5;
  s0.v_l = Eigen::Vector3d(0.05, 10.0, 0.0);
  nav::Ekf<N> ekf;
  ASSERT_EQ(ekf.initialise(cfg, s0, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()), nav::Status::kOk);
  for (int k = 1; k <= 5; ++k)
    ASSERT_EQ(ekf.predict(nav::incrementFromRates(0.01 * k, 0.01, Eigen::Vector3d::Zero(), Eigen::Vector3d(0, 0, 9.8))),
              nav::Status::kOk);
  // When
  const nav::NhcUpdateReport r = nav::updateNhc(ekf, cfg.nhc);
  // Then: the innovation is the sideways velocity; the velocity, the heading and the slip estimate
  // each take a share of it (prior sigmas 0.1 m/s, 0.02 rad at 10 m/s, 0.05 m/s), and after the
  // update the constraint holds: the point's lateral velocity equals the slip estimate up to
  // residual_sigma (1 mm/s).
  ASSERT_EQ(r.status, nav::Status::kOk);
  EXPECT_NEAR(r.innovation(0), 0.05, 1e-3);
  const double slip = ekf.slipVelocity()(0);
  EXPECT_GT(0.05 - ekf.state().v_l.x(), 0.005);
  EXPECT_GT(slip, 0.001);
  Eigen::Vector3d v_v;
  Eigen::Matrix<double, 3, N> H;
  nav::vehicleVelocityMeasurement<N>(cfg.nhc.R_vb, cfg.nhc.lever_arm_b, ekf.state(), ekf.lastOmegaIbB(),
                                      Eigen::Vector3d(0, 0, 9.8), v_v, H);
  EXPECT_LT(std::abs(v_v.x() - slip), 3.0 * cfg.nhc.residual_sigma);
  EXPECT_LT(std::abs(v_v.x() - slip), 0.05 / 10.0);
  using L = nav::StateLayout<N>;
  EXPECT_EQ(L::kSlip.index, 15);
  EXPECT_LT(ekf.covariance()(L::kSlip.index, L::kSlip.index), 0.05 * 0.05);
  if constexpr (L::kSlipOrder == 2) {
    // The update leaves the rate (uncorrelated with the slip in the stationary prior); the next
    // sample's dynamics pull the slip back towards zero through it.
    EXPECT_EQ(L::kSlip.dof, 4);
    EXPECT_NEAR(ekf.slipAcceleration()(0), 0.0, 1e-12);
    ASSERT_EQ(ekf.predict(nav::incrementFromRates(0.06, 0.01, Eigen::Vector3d::Zero(), Eigen::Vector3d(0, 0, 9.8))),
              nav::Status::kOk);
    EXPECT_LT(ekf.slipAcceleration()(0), 0.0);
    EXPECT_LT(ekf.slipVelocity()(0), slip);
  }
}

TEST(Nhc, GivenSlipStates_WhenTheCarSlidesSideways_ThenTheUpdateSplitsItBetweenVelocityAndSlip) {
  slipStatesSplitTheInnovation<17>();
  slipStatesSplitTheInnovation<19>();
}

// Given a car at 12 m/s with attitude errors of 3 mrad (heading 5 mrad) and velocity errors of
// 0.5 m/s forward, correlated, as a GPS outage leaves them, when 20000 error draws are pushed
// through the exact vehicle-frame velocity (R_lb_computed = exp([eps x]) R_lb, v + dv), then the
// part that the linear H leaves (the measurement minus truth minus H dx) has the variance
// nav::vehicleVelocitySecondOrderVariance gives, for the lateral and the vertical row, within five
// standard errors of the sample variance (from its fourth moment); the third-order remainder is
// 1e-4 of it. The term is a millimetre per second here: ten times the slip layouts' floor of R.
TEST(Nhc, GivenOutageSizedErrors_ThenTheSecondOrderVarianceIsThatOfTheExactNonlinearity) {
  constexpr double kDeg = 3.14159265358979323846 / 180.0;
  const Eigen::Quaterniond q_lb = nav::quatLbFromEuler(nav::EulerAngles{1.5 * kDeg, -0.5 * kDeg, 200.0 * kDeg});
  const Eigen::Matrix3d R_lb = q_lb.toRotationMatrix();
  const Eigen::Vector3d v_l = R_lb * Eigen::Vector3d(0.01, 12.0, 0.02);
  const Eigen::Matrix3d R_vb = Eigen::AngleAxisd(2.0 * kDeg, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const Eigen::Matrix3d R_vl = R_vb * R_lb.transpose();
  // S of [eps; dv]: the forward velocity error correlated with pitch and heading.
  Eigen::Matrix<double, 6, 1> sd;
  sd << 3e-3, 3e-3, 5e-3, 0.05, 0.05, 0.05;
  Eigen::Matrix<double, 6, 6> C = Eigen::Matrix<double, 6, 6>::Identity();
  const Eigen::Vector3d fwd_l = R_lb.col(1);
  Eigen::Matrix<double, 6, 6> S = (sd.asDiagonal() * C * sd.asDiagonal()).eval();
  S.bottomRightCorner<3, 3>() += 0.25 * fwd_l * fwd_l.transpose();  // 0.5 m/s along the track
  S(2, 3) = S(3, 2) = 0.3 * 5e-3 * 0.05;
  const Eigen::LLT<Eigen::Matrix<double, 6, 6>> llt(S);
  ASSERT_EQ(llt.info(), Eigen::Success);
  std::mt19937 gen(7);
  std::normal_distribution<double> n01;
  const int n = 20000;
  for (const int row : {0, 2}) {
    SCOPED_TRACE(testing::Message() << "row " << row);
    const Eigen::Vector3d a = R_vl.row(row).transpose();
    std::vector<double> q(n);
    double mean = 0.0;
    for (int k = 0; k < n; ++k) {
      Eigen::Matrix<double, 6, 1> u;
      for (int i = 0; i < 6; ++i) u(i) = n01(gen);
      const Eigen::Matrix<double, 6, 1> z = llt.matrixL() * u;
      const Eigen::Vector3d eps = z.head<3>(), dv = z.tail<3>();
      const Eigen::Matrix3d R_lb_c = Eigen::AngleAxisd(eps.norm(), eps.normalized()).toRotationMatrix() * R_lb;
      const double exact = (R_vb * R_lb_c.transpose() * (v_l + dv))(row);
      const double truth = (R_vl * v_l)(row);
      const double linear = a.dot(dv - eps.cross(v_l));
      q[k] = exact - truth - linear;
      mean += q[k] / n;
    }
    double m2 = 0.0, m4 = 0.0;
    for (double x : q) {
      m2 += (x - mean) * (x - mean) / n;
      m4 += std::pow(x - mean, 4) / n;
    }
    const double se = std::sqrt((m4 - m2 * m2) / n);
    const double predicted = nav::vehicleVelocitySecondOrderVariance(a, v_l, S);
    EXPECT_NEAR(m2, predicted, 5.0 * se) << "sample " << m2 << " predicted " << predicted << " s.e. " << se;
    EXPECT_GT(std::sqrt(predicted), 5e-4);  // [m/s] a millimetre-sized term
  }
}
