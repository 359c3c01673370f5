// The invariant EKF's error (nav/invariant_error.hpp) against exact computations on the group in
// ECEF: the map to the standard error against finite differences of the nonlinear error, the
// feedback against the SE_2(3) operation, the linear error dynamics against two nonlinear
// mechanizations run side by side, and the GPS measurement matrix against the nonlinear innovation.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>

#include "nav/attitude.hpp"
#include "nav/earth.hpp"
#include "nav/ekf.hpp"
#include "nav/error_model.hpp"
#include "nav/gps_update.hpp"
#include "nav/invariant_error.hpp"
#include "nav/mechanization.hpp"
#include "tests/nav/moving_vehicle.hpp"

namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

// The extended pose in e.
struct Pose {
  Eigen::Matrix3d R_eb;
  Eigen::Vector3d v_e, p_e;
};

Pose toEcef(const nav::NavState& s) {
  const Eigen::Matrix3d R_el = nav::earth::rotationLe(s.lat, s.lon).transpose();
  return {R_el * s.q_lb.toRotationMatrix(), R_el * s.v_l, nav::earth::geodeticToEcef(s.lat, s.lon, s.h)};
}

Eigen::Matrix3d expSo3(const Eigen::Vector3d& phi) { return nav::quatFromRotationVector(phi).toRotationMatrix(); }

Eigen::Matrix3d leftJacobian(const Eigen::Vector3d& phi) {
  const double a = phi.norm();
  const Eigen::Matrix3d S = nav::skew(phi);
  if (a < 1e-6) return Eigen::Matrix3d::Identity() + 0.5 * S;
  return Eigen::Matrix3d::Identity() + (1.0 - std::cos(a)) / (a * a) * S + (a - std::sin(a)) / (a * a * a) * S * S;
}

// log(X^-1 X_hat) in the state order (pos, vel, att), exact.
nav::Vector9d invariantLog(const Pose& X, const Pose& Xh) {
  const Eigen::Vector3d phi = nav::rotationVectorFromQuat(Eigen::Quaterniond(X.R_eb.transpose() * Xh.R_eb));
  const Eigen::Matrix3d Jinv = leftJacobian(phi).inverse();
  nav::Vector9d xi;
  xi.segment<3>(0) = Jinv * X.R_eb.transpose() * (Xh.p_e - X.p_e);
  xi.segment<3>(3) = Jinv * X.R_eb.transpose() * (Xh.v_e - X.v_e);
  xi.segment<3>(6) = phi;
  return xi;
}

// The standard error of error_state.hpp: estimate minus truth, l-frame misalignment.
nav::Vector9d standardError(const nav::NavState& est, const nav::NavState& tru) {
  nav::Vector9d e;
  e << est.lat - tru.lat, est.lon - tru.lon, est.h - tru.h, est.v_l - tru.v_l, nav::attitudeErrorL(est.q_lb, tru.q_lb);
  return e;
}

nav::Vector9d sampleXi(double scale) {
  nav::Vector9d xi;
  xi << 3.0, -2.0, 1.5, 0.4, -0.3, 0.2, 0.01, -0.02, 0.05;
  return scale * xi;
}

}  // namespace

TEST(InvariantError, MapsToTheStandardErrorToFirstOrder) {
  // Given a moving, tilted vehicle and a small invariant error xi
  const nav::NavState est = testdata::movingVehicle().s;
  const nav::Matrix9d J = nav::standardFromInvariant(est);
  // When the truth is the estimate moved by -xi on the group (the feedback)
  // Then the standard error is J xi up to a residual that falls with the square of the error.
  double residual[2];
  for (int k = 0; k < 2; ++k) {
    const nav::Vector9d xi = sampleXi(k == 0 ? 1e-2 : 1e-3);
    const nav::Vector9d e = standardError(est, nav::invariantRetract(est, xi));
    const nav::Vector9d lin = J * xi;
    // Compare in metres for the position rows.
    const Eigen::Vector3d mpu = nav::earth::metresPerPositionUnit(est.lat, est.h, nav::earth::radii(est.lat));
    nav::Vector9d d = e - lin;
    for (int i = 0; i < 3; ++i) d(i) *= mpu(i);
    residual[k] = d.norm();
  }
  EXPECT_LT(residual[0], 2e-3);  // |xi|^2 terms at 1e-2 scale: 3 cm x 0.05 rad
  // Second order: a tenth of the error leaves a hundredth of the residual (within a factor 2).
  EXPECT_LT(residual[1], residual[0] / 50.0);
  // And the inverse is the inverse.
  const nav::Matrix9d I = nav::invariantFromStandard(est) * J;
  EXPECT_LT((I - nav::Matrix9d::Identity()).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(InvariantError, FeedbackIsTheGroupOperationInEcef) {
  // Given an estimate and a large correction: 30 deg of heading, 50 m, 2 m/s
  const nav::NavState est = testdata::movingVehicle().s;
  nav::Vector9d xi;
  xi << 30.0, -40.0, 5.0, 2.0, -1.0, 0.5, 0.02, -0.01, 30.0 * kDeg;
  // When the filter feeds it back
  const Pose got = toEcef(nav::invariantRetract(est, xi));
  // Then the result is X_hat Exp(xi)^-1 computed exactly in e.
  const Pose Xh = toEcef(est);
  const Eigen::Vector3d phi = xi.segment<3>(6);
  const Eigen::Matrix3d RJ = Xh.R_eb * leftJacobian(-phi);
  const Pose want{Xh.R_eb * expSo3(-phi), Xh.v_e - RJ * xi.segment<3>(3), Xh.p_e - RJ * xi.segment<3>(0)};
  // The position step is converted to lat, lon, h to first order: |step|^2 / R = 0.4 mm.
  EXPECT_LT((got.p_e - want.p_e).norm(), 1e-3);
  EXPECT_LT((got.v_e - want.v_e).norm(), 1e-5);
  EXPECT_LT(nav::rotationVectorFromQuat(Eigen::Quaterniond(got.R_eb.transpose() * want.R_eb)).norm(), 1e-6);
  // And the log of the error it leaves is xi.
  const nav::Vector9d back = invariantLog(toEcef(nav::invariantRetract(est, xi)), Xh);
  EXPECT_LT((back - xi).cwiseAbs().maxCoeff(), 1e-3);
}

namespace {

// Runs a truth and an estimate mechanization on the same increments for T seconds from the
// estimate X_hat(0) = X(0) Exp(xi0), and the linear model of `model` at the estimate beside them.
struct Propagation {
  double rel_error;  // |linear - nonlinear| / |nonlinear| of the final error
};

Propagation propagateError(nav::ErrorModel model, const nav::Vector9d& xi0, double T) {
  testdata::MovingVehicle mv = testdata::movingVehicle();
  nav::NavState truth = mv.s;
  truth.v_l = {10.0, 5.0, 0.0};
  truth.q_lb = nav::quatLbFromEuler({2.0 * kDeg, -3.0 * kDeg, 40.0 * kDeg});
  const nav::NavState est0 = nav::invariantRetract(truth, -xi0);
  const nav::Matrix9d J0 = nav::standardFromInvariant(est0);
  nav::Strapdown tru, est;
  tru.reset(truth);
  est.reset(est0);
  // A turning, accelerating car: 0.1 rad/s of yaw, 1.5 m/s^2 forward, 1 m/s^2 lateral.
  const Eigen::Vector3d omega_b{0.01, -0.02, 0.1};
  const Eigen::Vector3d f_b{1.0, 1.5, 9.8};
  const double dt = 0.01;
  nav::FilterConfig cfg;
  cfg.model = model;
  nav::Matrix9d Phi = nav::Matrix9d::Identity();
  const int steps = static_cast<int>(std::lround(T / dt));
  for (int k = 0; k < steps; ++k) {
    const nav::ImuIncrement inc{est.state().t + dt, dt, omega_b * dt, f_b * dt};
    Eigen::Matrix<double, 15, 15> F, Q;
    const nav::NavState s = est.state();
    nav::layoutModel<15>(model, s, s.q_lb * f_b, omega_b, f_b, cfg, F, Q);
    const nav::Matrix9d A = F.topLeftCorner<9, 9>() * dt;
    Phi = (nav::Matrix9d::Identity() + A + 0.5 * A * A) * Phi;
    tru.update(inc);
    est.update(inc);
  }
  nav::Vector9d lin, nonlin;
  if (model == nav::ErrorModel::kInvariant) {
    lin = Phi * xi0;
    nonlin = invariantLog(toEcef(tru.state()), toEcef(est.state()));
  } else {
    lin = Phi * standardError(est0, truth);
    nonlin = standardError(est.state(), tru.state());
    (void)J0;
  }
  // Position rows in metres, so that every block counts.
  const Eigen::Vector3d mpu =
      nav::earth::metresPerPositionUnit(est.state().lat, est.state().h, nav::earth::radii(est.state().lat));
  if (model != nav::ErrorModel::kInvariant)
    for (int i = 0; i < 3; ++i) {
      lin(i) *= mpu(i);
      nonlin(i) *= mpu(i);
    }
  return {(lin - nonlin).norm() / nonlin.norm()};
}

}  // namespace

TEST(InvariantError, LinearDynamicsHoldForALargeHeadingError) {
  // Given a 30 deg heading error, 2 m and 0.3 m/s, on a turning, accelerating car
  nav::Vector9d xi0;
  xi0 << 2.0, -1.0, 0.5, 0.3, -0.2, 0.1, 0.01, -0.01, 30.0 * kDeg;
  // When the invariant error's linear model predicts the error 20 s later
  const Propagation inv = propagateError(nav::ErrorModel::kInvariant, xi0, 20.0);
  const Propagation std_full = propagateError(nav::ErrorModel::kFull, xi0, 20.0);
  std::printf("relative error of the linear prediction after 20 s: invariant %.2e, standard (full) %.2e\n",
              inv.rel_error, std_full.rel_error);
  // Then it matches the nonlinear error: what it neglects is the estimate's Earth rate in body
  // axes against the truth's (7.3e-5 rad/s x 0.52 rad x 20 s = 7.6e-4) and the step's O(dt^2);
  // the bound is ten times that.
  EXPECT_LT(inv.rel_error, 1e-2);
}

TEST(InvariantError, LinearDynamicsMatchForSmallErrors) {
  // Given a small error in every block (3 cm, 4 mm/s, 0.5 mrad), when both linear models predict
  // 300 s ahead (long enough for the Earth-rate terms, 2 omega_ie T = 0.044 rad, to count), then
  // each is right to second order in the error (the standard model is the exact Jacobian too):
  // the relative residual is of the order of the error itself, 1e-3 at most.
  const nav::Vector9d xi0 = sampleXi(1e-2);
  const double inv = propagateError(nav::ErrorModel::kInvariant, xi0, 300.0).rel_error;
  const double full = propagateError(nav::ErrorModel::kFull, xi0, 300.0).rel_error;
  std::printf("relative error of the linear prediction after 300 s: invariant %.2e, standard (full) %.2e\n", inv, full);
  EXPECT_LT(inv, 1e-3);
  EXPECT_LT(full, 1e-3);
}

TEST(InvariantError, GpsMeasurementMatrixMatchesTheNonlinearInnovation) {
  // Given an invariant filter with a lever arm and a truth xi away from its estimate
  testdata::MovingVehicle mv = testdata::movingVehicle();
  nav::FilterConfig cfg;
  cfg.model = nav::ErrorModel::kInvariant;
  cfg.lever_arm_b = {0.3, 1.2, 0.9};
  const nav::NavState est = mv.s;
  const nav::Vector9d xi = sampleXi(1e-3);
  const nav::NavState tru = nav::invariantRetract(est, xi);
  // When a noise-free fix of the true antenna is formed (the true rate is the same, no gyro error)
  const nav::GpsMeasurementModel at_truth = nav::gpsMeasurementModel(cfg, tru, mv.omega_ib_b, nav::GpsFix{});
  nav::GpsFix fix;
  fix.lat = at_truth.innovation(0);
  fix.lon = at_truth.innovation(1);
  fix.h = at_truth.innovation(2);
  fix.v_l = at_truth.innovation.segment<3>(3);
  nav::GpsMeasurementModel m = nav::gpsMeasurementModel(cfg, est, mv.omega_ib_b, fix);
  Eigen::Matrix<double, 6, 9> H;
  nav::layoutMeasurement<9>(cfg, est, mv.omega_ib_b, mv.f_ib_b, Eigen::Vector3d::Zero(), fix, m, H);
  const Eigen::Matrix<double, 6, 1> predicted = H * nav::standardFromInvariant(est) * xi;
  // Then H xi predicts the innovation to second order (position rows in metres).
  Eigen::Matrix<double, 6, 1> d = m.innovation - predicted, scale = m.innovation;
  for (int i = 0; i < 3; ++i) {
    d(i) *= m.metres_per_unit(i);
    scale(i) *= m.metres_per_unit(i);
  }
  EXPECT_LT(d.norm(), 1e-3 * scale.norm());
}

TEST(InvariantError, FilterReportsItsCovarianceInStandardCoordinates) {
  // Given an invariant filter started with a standard P0
  testdata::MovingVehicle mv = testdata::movingVehicle();
  nav::FilterConfig cfg;
  cfg.model = nav::ErrorModel::kInvariant;
  cfg.imu = mv.imu;
  cfg.imu.gyro_drift.sigma.setConstant(1e-4);
  cfg.imu.accel_bias.sigma.setConstant(1e-2);
  nav::Ekf15 ekf;
  const nav::Matrix15d P0 = nav::initialCovariance<15>(cfg, mv.s);
  ASSERT_EQ(ekf.initialise(cfg, mv.s, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), P0), nav::Status::kOk);
  // When nothing has happened yet
  // Then its own P is the invariant one and the reported one is P0 again.
  EXPECT_GT((ekf.covariance() - P0).cwiseAbs().maxCoeff(), 1e-6);
  const nav::Matrix15d back = ekf.currentCovariance();
  const Eigen::Matrix<double, 15, 1> sd = P0.diagonal().cwiseSqrt();
  EXPECT_LT((back - P0).cwiseQuotient(sd * sd.transpose()).cwiseAbs().maxCoeff(), 1e-9);
}

TEST(InvariantError, ResetJacobianCarriesTheResidualError) {
  // Given an estimate, a correction xi_hat (5 deg of heading, metres) and a residual e around it
  const nav::NavState est = testdata::movingVehicle().s;
  nav::Vector9d xi_hat;
  xi_hat << 4.0, -3.0, 1.0, 0.5, -0.4, 0.2, 0.02, -0.01, 5.0 * kDeg;
  const nav::Matrix9d G = nav::invariantResetJacobian(xi_hat);
  for (int i = 0; i < 9; ++i) {
    nav::Vector9d e = nav::Vector9d::Zero();
    e(i) = i < 6 ? 1e-3 : 1e-5;
    // When the truth is est Exp(xi_hat + e)^-1 and the filter feeds xi_hat back
    const Pose truth = toEcef(nav::invariantRetract(est, xi_hat + e));
    const Pose truth0 = toEcef(nav::invariantRetract(est, xi_hat));
    const Pose corrected = truth0;
    // Then the new error log(X^-1 X_hat+) is G e (differenced against e = 0, which removes the
    // retraction's own first-order position conversion): the first-order change G - I = ad / 2 is
    // right to within the next Baker-Campbell-Hausdorff term, |ad(xi_hat)| / 6 of it (3 % here:
    // 0.087 rad / 6 for the position and velocity columns, 2 x 0.087 x 5 m / 12 / (5 m / 2) for the
    // attitude ones); the bound is 10 %. Without the reset (G = I) the miss would be 100 % of it.
    const nav::Vector9d d = invariantLog(truth, corrected) - invariantLog(truth0, corrected);
    const double first_order = ((G - nav::Matrix9d::Identity()) * e).norm();
    EXPECT_LT((d - G * e).norm(), 0.1 * first_order) << "column " << i;
  }
}
