// The EKF: the measurement update against the closed-form posterior of a linear-Gaussian case,
// the innovation gate, feedback and reset, the ekf9 state set, and alignment.
#include <gtest/gtest.h>

#include <boost/math/distributions/chi_squared.hpp>
#include <numbers>
#include <random>

#include "nav/nav.hpp"
#include "tests/nav/mpu_filter.hpp"

namespace {
using testnav::kDeg;
using testnav::mpuConfig;
using testnav::restState;

nav::GpsFix fixAt(const nav::NavState& s, double north_m, double east_m, double up_m, const Eigen::Vector3d& v) {
  const auto r = nav::earth::radii(s.lat);
  nav::GpsFix f;
  f.t = s.t;
  f.lat = s.lat + north_m / (r.M + s.h);
  f.lon = s.lon + east_m / ((r.N + s.h) * std::cos(s.lat));
  f.h = s.h + up_m;
  f.v_l = v;
  f.pos_std_enu = {2.0, 2.5, 4.0};
  f.vel_std_enu = {0.1, 0.15, 0.2};
  return f;
}
}  // namespace

// Given a 15-state prior with correlated covariance and a GPS fix with no lever arm (so the
// measurement is linear: H picks position and velocity), when the filter updates,
// then the posterior mean and covariance equal the closed-form information-form posterior.
TEST(Ekf, UpdateEqualsClosedFormLinearGaussianPosterior) {
  const nav::NavState s0 = restState();
  nav::FilterConfig cfg = mpuConfig();
  cfg.gate_chi2_pos_vel = 1e9;  // no gating in this test
  const auto r = nav::earth::radii(s0.lat);
  // A correlated prior in metres, mapped to filter units.
  Eigen::Matrix<double, 15, 15> L = Eigen::Matrix<double, 15, 15>::Zero();
  std::mt19937 gen(7);
  std::normal_distribution<double> nd;
  for (int i = 0; i < 15; ++i)
    for (int j = 0; j <= i; ++j) L(i, j) = (i == j ? 1.0 : 0.3) * nd(gen);
  Eigen::Matrix<double, 15, 1> scale;
  scale << 1.0 / (r.M + s0.h), 1.0 / ((r.N + s0.h) * std::cos(s0.lat)), 1.0, 0.2, 0.2, 0.2, 0.01, 0.01, 0.03, 1e-4, 1e-4,
      1e-4, 0.03, 0.03, 0.03;
  L = scale.asDiagonal() * L;
  const Eigen::Matrix<double, 15, 15> P0 = L * L.transpose() + Eigen::Matrix<double, 15, 15>(scale.cwiseProduct(scale).asDiagonal()) * 0.1;
  nav::Ekf15 ekf;
  ASSERT_EQ(ekf.initialise(cfg, s0, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), P0), nav::Status::kOk);

  const nav::GpsFix fix = fixAt(s0, 3.0, -2.0, 1.5, Eigen::Vector3d(0.2, -0.1, 0.05));
  const nav::GpsUpdateReport rep = ekf.updateGps(testnav::validNow(fix, ekf));
  ASSERT_TRUE(rep.accepted);

  // Closed form: dz = H dx + v, H = [I6 0], prior dx ~ N(0, P0), v ~ N(0, R).
  Eigen::Matrix<double, 6, 15> H = Eigen::Matrix<double, 6, 15>::Zero();
  H.leftCols<6>().setIdentity();
  Eigen::Matrix<double, 6, 1> dz, sd;
  dz << s0.lat - fix.lat, s0.lon - fix.lon, s0.h - fix.h, -fix.v_l;
  sd << fix.pos_std_enu.y() / (r.M + s0.h), fix.pos_std_enu.x() / ((r.N + s0.h) * std::cos(s0.lat)), fix.pos_std_enu.z(),
      fix.vel_std_enu;
  const Eigen::Matrix<double, 6, 6> Rinv = sd.cwiseProduct(sd).cwiseInverse().asDiagonal();
  const Eigen::Matrix<double, 15, 15> info = P0.inverse() + H.transpose() * Rinv * H;
  const Eigen::Matrix<double, 15, 15> P_post = info.inverse();
  const Eigen::Matrix<double, 15, 1> dx_post = P_post * H.transpose() * Rinv * dz;

  const nav::NavState& s1 = ekf.state();
  Eigen::Matrix<double, 15, 1> applied;
  applied << s0.lat - s1.lat, s0.lon - s1.lon, s0.h - s1.h, s0.v_l - s1.v_l, nav::attitudeErrorL(s0.q_lb, s1.q_lb),
      ekf.gyroDrift(), ekf.accelBias();
  for (int i = 0; i < 15; ++i) {
    EXPECT_NEAR(applied(i), dx_post(i), 1e-9 * scale(i)) << "state " << i;
    for (int j = 0; j < 15; ++j)
      EXPECT_NEAR(ekf.covariance()(i, j), P_post(i, j), 1e-9 * scale(i) * scale(j)) << i << "," << j;
  }
  EXPECT_EQ(ekf.covariance(), ekf.covariance().transpose());
  // NIS from the closed form.
  const Eigen::Matrix<double, 6, 6> S = H * P0 * H.transpose() + Eigen::Matrix<double, 6, 6>(Rinv.inverse());
  EXPECT_NEAR(rep.nis, dz.dot(S.inverse() * dz), 1e-9 * rep.nis);
}

// Given a stationary filter fed ordinary fixes (2-4 m noise), when a fix jumps 100 m north,
// then the gate rejects it, reports its NIS above the threshold and leaves the state unchanged,
// while every ordinary fix is accepted.
TEST(Ekf, GateRejectsA100mJumpAndPassesOrdinaryFixes) {
  nav::NavState s0 = restState();
  const nav::FilterConfig cfg = mpuConfig();
  nav::Ekf15 ekf;
  ASSERT_EQ(ekf.initialise(cfg, s0, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()), nav::Status::kOk);
  const Eigen::Matrix3d R_lb = s0.q_lb.toRotationMatrix();
  const Eigen::Vector3d w_b = R_lb.transpose() * nav::earth::omegaIeL(s0.lat);
  const Eigen::Vector3d f_b = R_lb.transpose() * Eigen::Vector3d(0, 0, nav::earth::normalGravity(s0.lat, s0.h).g);
  std::mt19937 gen(42);
  std::normal_distribution<double> nd;
  const double dt = 0.02;
  int accepted = 0;
  for (int sec = 1; sec <= 60; ++sec) {
    for (int k = 0; k < 50; ++k) ekf.predict(nav::incrementFromRates(sec - 1 + (k + 1) * dt, dt, w_b, f_b));
    nav::GpsFix fix = fixAt(s0, 2.5 * nd(gen), 2.0 * nd(gen), 4.0 * nd(gen),
                            Eigen::Vector3d(0.1 * nd(gen), 0.15 * nd(gen), 0.2 * nd(gen)));
    const auto rep = ekf.updateGps(testnav::validNow(fix, ekf));
    EXPECT_TRUE(rep.accepted) << "second " << sec << " NIS " << rep.nis;
    accepted += rep.accepted;
  }
  EXPECT_EQ(accepted, 60);
  const nav::NavState before = ekf.state();
  const auto P_before = ekf.covariance();
  const auto rep = ekf.updateGps(testnav::validNow(fixAt(s0, 100.0, 0.0, 0.0, Eigen::Vector3d::Zero()), ekf));
  EXPECT_FALSE(rep.accepted);
  EXPECT_EQ(rep.status, nav::Status::kRejectedByGate);
  EXPECT_GT(rep.nis, rep.gate);
  EXPECT_NEAR(rep.innovation_m(0), -100.0, 5.0);  // predicted minus measured, north
  EXPECT_EQ(ekf.state().lat, before.lat);
  EXPECT_EQ(ekf.covariance(), P_before);
}

// Given an ekf9 started 300 m south of where it is, with a 1 m position sigma it believes, so
// that the gate rejects every fix, when fixes keep coming once a second, then it rejects them for
// gps_reset_after (10 s), resets position and velocity to the next one (their covariance to the
// fix's, uncorrelated with the rest), and accepts the fixes after that; with gps_reset_after = 0
// it never resets.
TEST(Ekf, ARunOfRejectedFixesResetsPositionAndVelocityToTheFix) {
  const nav::NavState truth = restState();
  nav::NavState s0 = truth;
  s0.lat -= 300.0 / (nav::earth::radii(truth.lat).M + truth.h);
  const Eigen::Matrix3d R_lb = truth.q_lb.toRotationMatrix();
  const Eigen::Vector3d w_b = R_lb.transpose() * nav::earth::omegaIeL(truth.lat);
  const Eigen::Vector3d f_b = R_lb.transpose() * Eigen::Vector3d(0, 0, nav::earth::normalGravity(truth.lat, truth.h).g);
  for (const double reset_after : {10.0, 0.0}) {
    nav::FilterConfig cfg = mpuConfig();
    cfg.gps_reset_after = reset_after;
    cfg.p0.pos_enu = Eigen::Vector3d::Constant(1.0);
    nav::Ekf9 ekf;
    ASSERT_EQ(ekf.initialise(cfg, s0, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()), nav::Status::kOk);
    const double dt = 0.02;
    int resets = 0, reset_sec = -1;
    for (int sec = 1; sec <= 20; ++sec) {
      for (int k = 0; k < 50; ++k) ekf.predict(nav::incrementFromRates(sec - 1 + (k + 1) * dt, dt, w_b, f_b));
      const nav::GpsFix fix = fixAt(truth, 0.0, 0.0, 0.0, Eigen::Vector3d::Zero());
      const auto rep = ekf.updateGps(testnav::validNow(fix, ekf));
      if (reset_after == 0.0 || sec <= 10) {
        EXPECT_EQ(rep.status, nav::Status::kRejectedByGate) << "second " << sec << " NIS " << rep.nis;
      } else if (sec == 11) {
        // The run began with the fix at 1 s; at 11 s it has lasted 10 s.
        EXPECT_EQ(rep.status, nav::Status::kResetToFix);
        EXPECT_FALSE(rep.accepted);
        const auto r = nav::earth::radii(fix.lat);
        EXPECT_NEAR((ekf.state().lat - fix.lat) * (r.M + fix.h), 0.0, 1e-6);
        EXPECT_NEAR(ekf.state().h - fix.h, 0.0, 1e-6);
        EXPECT_NEAR((ekf.state().v_l - fix.v_l).norm(), 0.0, 1e-9);
        const auto& P = ekf.covariance();
        // North sigma [m]; R was converted to radians with the radius 300 m further south (1e-6 relative).
        EXPECT_NEAR(std::sqrt(P(0, 0)) * (r.M + fix.h), fix.pos_std_enu.y(), 1e-5);
        EXPECT_NEAR(std::sqrt(P(4, 4)), fix.vel_std_enu.y(), 1e-12);
        EXPECT_EQ((P.block<6, 3>(0, 6).norm()), 0.0);  // no correlation with the attitude left
        ++resets;
        reset_sec = sec;
      } else {
        EXPECT_TRUE(rep.accepted) << "second " << sec << " NIS " << rep.nis;
      }
    }
    EXPECT_EQ(resets, reset_after > 0.0 ? 1 : 0);
    if (reset_after > 0.0) {
      EXPECT_EQ(reset_sec, 11);
    }
  }
}

// Given ekf9, when it updates, then it changes position, velocity and attitude only and keeps
// the sensor errors it was given.
TEST(Ekf, Ekf9KeepsTheCalibratedSensorErrors) {
  const nav::NavState s0 = restState();
  nav::Ekf9 ekf;
  const Eigen::Vector3d bg(1e-4, -2e-4, 3e-4), ba(0.01, 0.02, -0.03);
  ASSERT_EQ(ekf.initialise(mpuConfig(), s0, bg, ba), nav::Status::kOk);
  const auto rep = ekf.updateGps(testnav::validNow(fixAt(s0, 1.0, 1.0, 1.0, Eigen::Vector3d::Zero()), ekf));
  EXPECT_TRUE(rep.accepted);
  EXPECT_EQ(ekf.gyroDrift(), bg);
  EXPECT_EQ(ekf.accelBias(), ba);
  EXPECT_NE(ekf.state().lat, s0.lat);
}

// Given a lever arm and a rotating vehicle, when the measurement model is linearised,
// then H matches central differences of the predicted antenna position and velocity.
TEST(GpsUpdate, LeverArmJacobianMatchesNumerical) {
  nav::NavState s = restState();
  s.v_l = {5.0, 12.0, 0.3};
  nav::FilterConfig cfg = mpuConfig();
  cfg.lever_arm_b = {0.4, 1.2, 0.9};
  const Eigen::Vector3d w_b(0.05, -0.02, 0.4);
  nav::GpsFix fix = fixAt(s, 0, 0, 0, Eigen::Vector3d::Zero());
  const auto m0 = nav::gpsMeasurementModel(cfg, s, w_b, fix);
  const double step[15] = {1e-7, 1e-7, 1.0, 1e-2, 1e-2, 1e-2, 1e-4, 1e-4, 1e-4, 1e-4, 1e-4, 1e-4, 1e-3, 1e-3, 1e-3};
  for (int j = 0; j < 15; ++j) {
    Eigen::Matrix<double, 6, 1> d[2];
    for (int sgn = 0; sgn < 2; ++sgn) {
      const double e = (sgn == 0 ? 1.0 : -1.0) * step[j];
      nav::NavState p = s;
      Eigen::Vector3d w = w_b;
      if (j < 3) (j == 0 ? p.lat : j == 1 ? p.lon : p.h) += e;
      else if (j < 6) p.v_l(j - 3) += e;
      else if (j < 9) p.q_lb = nav::quatFromRotationVector(Eigen::Vector3d::Unit(j - 6) * e) * s.q_lb;
      else if (j < 12) w(j - 9) += e;
      d[sgn] = nav::gpsMeasurementModel(cfg, p, w, fix).innovation;
    }
    const Eigen::Matrix<double, 6, 1> num = (d[0] - d[1]) / (2 * step[j]);
    for (int i = 0; i < 6; ++i) {
      const double unit_i = i < 2 ? m0.metres_per_unit(i) : 1.0;
      const double unit_j = j < 2 ? m0.metres_per_unit(j) : 1.0;
      // Round-off of a latitude-sized number (~0.5 rad, 6.4e6 m/rad) differenced over the step
      // dominates the position rows; O(step^2) truncation the rest. The lever arm's dependence
      // on the radii through the position columns is ~|l| / R and left out of H.
      const double step_m = step[j] * unit_j;
      const double tol = (i < 3 ? 4.0 * 1.1e-16 * 0.6 * 6.4e6 / step_m : 1e-12 / step_m) + 1e-7 +
                         (j < 3 && i < 3 ? 2.0 * cfg.lever_arm_b.norm() / 6.3e6 : 0.0);
      EXPECT_NEAR(m0.H(i, j) * unit_i / unit_j, num(i) * unit_i / unit_j, tol) << "H(" << i << "," << j << ")";
    }
  }
}

// Given a stationary IMU with a known attitude, when levelled, then pitch and roll are recovered;
// and the azimuth follows the velocity once above the threshold speed.
TEST(Alignment, LevellingAndAzimuthFromVelocity) {
  const nav::NavState s = restState();
  const Eigen::Matrix3d R_lb = s.q_lb.toRotationMatrix();
  const Eigen::Vector3d f_b = R_lb.transpose() * Eigen::Vector3d(0, 0, 9.79);
  nav::StaticLeveller lev;
  for (int k = 0; k < 500; ++k) lev.add(nav::incrementFromRates(k * 0.02, 0.02, Eigen::Vector3d::Zero(), f_b));
  nav::EulerAngles e{};
  ASSERT_EQ(lev.level(0.5, e), nav::Status::kOk);
  const nav::EulerAngles truth = nav::eulerFromRotationLb(R_lb);
  EXPECT_NEAR(e.pitch, truth.pitch, 1e-12);
  EXPECT_NEAR(e.roll, truth.roll, 1e-12);
  EXPECT_NEAR(e.azimuth, 0.5, 1e-15);
  // 5 mg of bias tilts by ~5e-3 rad: the reported sigma says so.
  EXPECT_NEAR(lev.tiltSigma(5e-3 * 9.80665, 0.0), 5e-3 * 9.80665 / 9.78, 1e-4);
  double az = 0;
  EXPECT_EQ(nav::azimuthFromVelocity({1.0, 1.0, 0.0}, 2.0, az), nav::Status::kBadInput);
  ASSERT_EQ(nav::azimuthFromVelocity({-3.0, -3.0, 0.0}, 2.0, az), nav::Status::kOk);
  EXPECT_NEAR(az, 225.0 * kDeg, 1e-12);
  nav::StaticLeveller moving;
  moving.add(nav::incrementFromRates(0.02, 0.02, Eigen::Vector3d::Zero(), Eigen::Vector3d(0, 3.0, 2.0)));
  EXPECT_EQ(moving.level(0.0, e), nav::Status::kBadInput);
}

TEST(Ekf, BadInputIsAStatusNotACrash) {
  nav::Ekf15 ekf;
  EXPECT_EQ(ekf.predict(nav::ImuIncrement{}), nav::Status::kNotInitialised);
  nav::FilterConfig cfg = mpuConfig();
  cfg.imu.gyro_drift.tau(1) = 0.0;
  EXPECT_EQ(ekf.initialise(cfg, restState(), Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()), nav::Status::kBadInput);
  ASSERT_EQ(ekf.initialise(mpuConfig(), restState(), Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()), nav::Status::kOk);
  nav::ImuIncrement bad;
  bad.dt = 0.0;
  EXPECT_EQ(ekf.predict(bad), nav::Status::kBadInput);
  nav::GpsFix f = fixAt(restState(), 0, 0, 0, Eigen::Vector3d::Zero());
  f.pos_std_enu.x() = 0.0;
  EXPECT_EQ(ekf.updateGps(testnav::validNow(f, ekf)).status, nav::Status::kBadInput);
}

// The sensor states are Gauss-Markov processes about their initial value (here zero; F = -1 / tau
// on their errors, error_model.cpp); that model is only true of the error if the estimate follows
// the process's conditional mean, b_hat' = -(b_hat - b0) / tau, between updates. Given 400 filters
// initialised at zero whose gyro and accelerometer bias estimates the feedback then moved where a
// converged filter would leave them (estimate drawn from the stationary process's sigma^2 - P0,
// the truth within P0 of it), when each coasts one correlation time with no update while its
// truth evolves as the exact discrete Gauss-Markov process, then the bias blocks' NEES (3 dof
// each) averaged over the filters is inside the chi-square 99.9 % bounds. An estimate held constant leaves an error of variance
// P0 e^-2 + (sigma^2 - P0)(1 - e^-1)^2 + sigma^2 (1 - e^-2) against P's P0 e^-2 + sigma^2 (1 - e^-2):
// NEES 1.43 per dof here, far outside.
TEST(Ekf, GivenBiasEstimatesAndNoUpdates_WhenCoastingOneCorrelationTime_ThenTheBiasErrorsMatchTheirCovariance) {
  constexpr int kFilters = 400;
  constexpr double kTau = 20.0, kDt = 0.02;
  constexpr int kSteps = static_cast<int>(kTau / kDt);
  nav::FilterConfig cfg = mpuConfig();
  const Eigen::Vector3d sigma_g = Eigen::Vector3d::Constant(0.05 * kDeg);
  const Eigen::Vector3d sigma_a = Eigen::Vector3d::Constant(1e-3 * 9.80665);
  cfg.imu.gyro_drift = {sigma_g, Eigen::Vector3d::Constant(kTau)};
  cfg.imu.accel_bias = {sigma_a, Eigen::Vector3d::Constant(kTau)};
  cfg.p0.gyro_drift = sigma_g / 4.0;
  cfg.p0.accel_bias = sigma_a / 4.0;
  std::mt19937_64 rng(20261224);
  std::normal_distribution<double> n01;
  const auto draw = [&](const Eigen::Vector3d& s) { return Eigen::Vector3d(s(0) * n01(rng), s(1) * n01(rng), s(2) * n01(rng)); };
  const double phi = std::exp(-kDt / kTau);
  double nees_g = 0.0, nees_a = 0.0;
  for (int k = 0; k < kFilters; ++k) {
    // Given
    const Eigen::Vector3d bg_hat = draw((sigma_g.array().square() - (sigma_g / 4.0).array().square()).sqrt().matrix());
    const Eigen::Vector3d ba_hat = draw((sigma_a.array().square() - (sigma_a / 4.0).array().square()).sqrt().matrix());
    Eigen::Vector3d bg = bg_hat + draw(sigma_g / 4.0), ba = ba_hat + draw(sigma_a / 4.0);
    nav::NavState s0 = restState();
    nav::Ekf<15> ekf;
    ASSERT_EQ(ekf.initialise(cfg, s0, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()), nav::Status::kOk);
    nav::Ekf<15>::Vector dx = nav::Ekf<15>::Vector::Zero();
    dx.segment<3>(nav::StateLayout<15>::kGyroDrift.index) = bg_hat;
    dx.segment<3>(nav::StateLayout<15>::kAccelBias.index) = ba_hat;
    ekf.feedback(dx);
    ASSERT_TRUE(ekf.gyroDrift().isApprox(bg_hat, 1e-12));
    // When: a resting IMU's measurements carry the true biases
    const Eigen::Matrix3d R_bl = s0.q_lb.toRotationMatrix().transpose();
    const Eigen::Vector3d w_b = R_bl * nav::earth::omegaIeL(s0.lat);
    const Eigen::Vector3d f_b = R_bl * Eigen::Vector3d(0, 0, 9.79);
    for (int i = 1; i <= kSteps; ++i) {
      ASSERT_EQ(ekf.predict(nav::incrementFromRates(i * kDt, kDt, w_b + bg, f_b + ba)), nav::Status::kOk);
      bg = phi * bg + draw(sigma_g * std::sqrt(1.0 - phi * phi));
      ba = phi * ba + draw(sigma_a * std::sqrt(1.0 - phi * phi));
    }
    ekf.flushCovariance();
    // Then: error = truth - estimate for the sensor states (error_state.hpp)
    using L = nav::StateLayout<15>;
    const Eigen::Matrix3d Pg = ekf.covariance().block<3, 3>(L::kGyroDrift.index, L::kGyroDrift.index);
    const Eigen::Matrix3d Pa = ekf.covariance().block<3, 3>(L::kAccelBias.index, L::kAccelBias.index);
    const Eigen::Vector3d eg = bg - ekf.gyroDrift(), ea = ba - ekf.accelBias();
    nees_g += eg.dot(Pg.ldlt().solve(eg));
    nees_a += ea.dot(Pa.ldlt().solve(ea));
  }
  const boost::math::chi_squared chi(3.0 * kFilters);
  const double lo = boost::math::quantile(chi, 0.0005) / kFilters, hi = boost::math::quantile(chi, 0.9995) / kFilters;
  EXPECT_GT(nees_g / kFilters, lo);
  EXPECT_LT(nees_g / kFilters, hi);
  EXPECT_GT(nees_a / kFilters, lo);
  EXPECT_LT(nees_a / kFilters, hi);
}
