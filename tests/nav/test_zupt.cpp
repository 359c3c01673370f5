// Stops (nav/zupt.hpp). Given a filter at rest fed the ideal increments of a standing IMU plus the
// MPU-6050's white noise, the SHOE detector calls at least 1 - false_alarm of its windows stationary
// (minus three binomial standard errors; its rate sigma also carries the drift sigma, so it is
// conservative); given the same with a 0.3 m/s^2, 4 Hz vertical vibration (a moving car on a rough
// road), it calls none stationary. And given a filter at rest with a 0.3 m/s velocity error and a
// 10 deg/h z-gyro drift error, the ZUPT and ZARU bring the velocity error under 2 cm/s within one
// second (issue 16), and after a minute the drift error within three sigma of what the window means
// can resolve, 3 ARW / sqrt(60 s) = 7 deg/h (one second resolves only 18 deg/h).
#include <gtest/gtest.h>

#include <boost/math/distributions/chi_squared.hpp>

#include <cmath>
#include <random>

#include "nav/earth.hpp"
#include "nav/land_aids.hpp"
#include "nav/zupt.hpp"
#include "tests/nav/mpu_filter.hpp"

namespace {

constexpr double kDt = 0.02;  // 50 Hz

nav::FilterConfig zuptConfig() {
  nav::FilterConfig cfg = testnav::mpuConfig();
  cfg.zupt.on = true;
  cfg.zupt.window_samples = 25;
  const double W = cfg.zupt.window_samples;
  cfg.zupt.threshold = boost::math::quantile(boost::math::chi_squared(6.0 * W), 1.0 - cfg.zupt.false_alarm) / W;
  cfg.zupt.sigma_velocity = cfg.imu.accel_vrw.maxCoeff() * std::sqrt(W * kDt);
  return cfg;
}

// A standing IMU's increment at time t: Earth rate and the reaction to gravity, white noise at the
// configured densities, an optional vertical (body z) vibration.
nav::ImuIncrement standing(const nav::NavState& s, const nav::FilterConfig& cfg, double t, std::mt19937_64& rng,
                           double vibration, const Eigen::Vector3d& gyro_bias = Eigen::Vector3d::Zero()) {
  std::normal_distribution<double> n(0.0, 1.0);
  const Eigen::Matrix3d R_bl = s.q_lb.toRotationMatrix().transpose();
  const Eigen::Vector3d w = R_bl * nav::earth::omegaIeL(s.lat) + gyro_bias;
  Eigen::Vector3d f = R_bl * Eigen::Vector3d(0.0, 0.0, nav::earth::normalGravity(s.lat, s.h).g);
  f.z() += vibration * std::sin(2.0 * std::numbers::pi * 4.0 * t);
  nav::ImuIncrement inc;
  inc.t = t;
  inc.dt = kDt;
  for (int i = 0; i < 3; ++i) {
    inc.dtheta_b(i) = (w(i) + cfg.imu.gyro_arw(i) / std::sqrt(kDt) * n(rng)) * kDt;
    inc.dvel_b(i) = (f(i) + cfg.imu.accel_vrw(i) / std::sqrt(kDt) * n(rng)) * kDt;
  }
  return inc;
}

double stationaryFraction(double vibration) {
  const nav::FilterConfig cfg = zuptConfig();
  nav::Ekf15 ekf;
  const nav::NavState s0 = testnav::restState();
  EXPECT_EQ(ekf.initialise(cfg, s0, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()), nav::Status::kOk);
  std::mt19937_64 rng(42);
  nav::StopDetector det;
  int windows = 0, still = 0;
  for (int k = 1; k <= 25 * 2000; ++k) {
    ekf.predict(standing(s0, cfg, k * kDt, rng, vibration));
    if (det.add(ekf)) {
      ++windows;
      still += det.stationary() ? 1 : 0;
    }
  }
  EXPECT_EQ(windows, 2000);
  return static_cast<double>(still) / windows;
}

}  // namespace

TEST(StopDetector, GivenAStandingImu_ThenItsWindowsAreCalledStationary) {
  const double p = zuptConfig().zupt.false_alarm;
  EXPECT_GE(stationaryFraction(0.0), 1.0 - p - 3.0 * std::sqrt(p * (1.0 - p) / 2000.0));
}

TEST(StopDetector, GivenAVibratingImu_ThenNoWindowIsCalledStationary) {
  EXPECT_EQ(stationaryFraction(0.3), 0.0);
}

TEST(Zupt, GivenAFilterAtRestWithVelocityAndDriftErrors_ThenTheVelocityIsRightWithinASecondAndTheDriftWithinAMinute) {
  // Given: the filter believes 0.3 m/s east and no drift; the gyro has 10 deg/h on z.
  const nav::FilterConfig cfg = zuptConfig();
  nav::NavState s0 = testnav::restState();
  nav::NavState start = s0;
  start.v_l = Eigen::Vector3d(0.3, 0.0, 0.0);
  nav::Ekf15 ekf;
  nav::Ekf15::Matrix P0 = nav::initialCovariance<15>(cfg, start);
  P0.block<3, 3>(3, 3) = 0.09 * Eigen::Matrix3d::Identity();
  ASSERT_EQ(ekf.initialise(cfg, start, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), P0), nav::Status::kOk);
  const Eigen::Vector3d bias(0.0, 0.0, 10.0 * testnav::kDeg / 3600.0);
  std::mt19937_64 rng(7);
  nav::StopDetector det;
  int updates = 0;
  // When: a minute of samples, each stationary window updating.
  for (int k = 1; k <= 3000; ++k) {
    ekf.predict(standing(s0, cfg, k * kDt, rng, 0.0, bias));
    if (det.add(ekf) && det.stationary()) updates += nav::updateZupt(ekf, det).accepted ? 1 : 0;
    // Then, one second in, the velocity error is under 2 cm/s.
    if (k == 50) {
      EXPECT_EQ(updates, 2);
      EXPECT_LT(ekf.state().v_l.norm(), 0.02);
    }
  }
  // And after the minute the drift is known to its noise.
  EXPECT_GE(updates, 114);  // 120 windows, at most a few called moving at a 1 % false alarm
  EXPECT_LT(std::abs(ekf.gyroDrift().z() - bias.z()), 3.0 * cfg.imu.gyro_arw.z() / std::sqrt(60.0));
}

TEST(LandAids, GivenNhcAndZuptAtRest_WhenAWindowsZuptHolds_ThenTheNhcLeavesTheVelocityToItUntilAWindowIsCalledMoving) {
  // Given a filter at rest with both aids, the NHC due every 5 samples (ten times a window).
  nav::FilterConfig cfg = zuptConfig();
  cfg.nhc.on = true;
  cfg.nhc.every_samples = 5;
  cfg.idle.sigma = 0.002;
  cfg.idle.fade_speed = 2.0;
  const nav::NavState s0 = testnav::restState();
  nav::Ekf15 ekf;
  ASSERT_EQ(ekf.initialise(cfg, s0, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()), nav::Status::kOk);
  nav::LandVehicleAids<15> aids;
  std::mt19937_64 rng(11);
  // When 20 s of standing samples go through the schedule.
  constexpr int kSamples = 1000;
  for (int k = 1; k <= kSamples; ++k) {
    ASSERT_EQ(ekf.predict(standing(s0, cfg, k * kDt, rng, 0.0)), nav::Status::kOk);
    aids.afterImuSample(ekf);
  }
  // Then every due NHC update either came or was left to a holding ZUPT: the 4 before the first
  // window closed ran (the one due with it comes after its ZUPT), and after it at most the 5 that
  // follow each window the detector called moving.
  const nav::LandAidCounts& n = aids.counts();
  EXPECT_EQ(n.windows, 40u);
  EXPECT_EQ(n.zupt_refusals, 0u);
  // (Those that ran were themselves spaced at rest, nhcRestEvery: one in 20 due applied.)
  EXPECT_EQ(n.nhc_updates + n.nhc_rejections + n.nhc_rest_spaced + n.nhc_at_stops, static_cast<std::uint64_t>(kSamples / 5));
  EXPECT_GE(n.nhc_updates, 1u);
  EXPECT_LE(n.nhc_updates + n.nhc_rejections + n.nhc_rest_spaced, 4u + 5u * (n.windows - n.stationary_windows));
  EXPECT_GE(n.stationary_windows, 37u);
}

TEST(Zupt, GivenTheRockingAsTheScheduleWeightsIt_ThenItsSpacingIsTwoCorrelationTimesInWindows) {
  nav::IdleMotionConfig idle;
  idle.fade_speed = 2.0;
  EXPECT_EQ(nav::zuptVelocityEvery(idle, 0.5), 1);  // no rocking: every window
  idle.sigma = 0.002;
  idle.tau = 1.0;
  EXPECT_EQ(nav::zuptVelocityEvery(idle, 0.5), 4);
  idle.tau = 0.3;
  EXPECT_EQ(nav::zuptVelocityEvery(idle, 0.5), 2);
  idle.tau = 0.25;
  EXPECT_EQ(nav::zuptVelocityEvery(idle, 0.5), 1);
}

namespace {

struct RestingNees {
  static constexpr int kChecks = 4;
  int samples[kChecks] = {500, 925, 1240, 1500};  // between rows, at one (window 37), inside a window
  double velocity[kChecks] = {}, attitude[kChecks] = {};  // mean over the runs, 3 dof each
};

// Given a filter at rest on a car that rocks at 2 mm/s per axis, correlated over 1 s (a
// first-order Gauss-Markov velocity, exactly as the filter models it, nav::IdleMotionConfig),
// with increments that carry the rocking's accelerations, the white noise and the Gauss-Markov
// biases the filter assumes (drawn from its initial sigmas: a truth without the bias wander the
// filter's Q has makes it pessimistic between the velocity rows, 2.1 for 3 dof 1.5 s after one).
// With coast_s > 0 the attitude and gyro-drift errors start correlated as coast_s seconds of
// free inertial navigation leave them, the attitude error grown by the drift error times coast_s
// (what a GPS outage or a drive hands to the stop), from 0.1 deg per axis and the drift's sigma.
// `model` picks the standard or the invariant error (whose P the NEES takes in the standard
// coordinates, Ekf::standardCovariance).
RestingNees restingNees(double coast_s, nav::ErrorModel model = nav::ErrorModel::kFull) {
  nav::FilterConfig cfg = zuptConfig();
  cfg.model = model;
  cfg.idle.sigma = 0.002;
  cfg.idle.tau = 1.0;
  cfg.idle.fade_speed = 2.0;
  cfg.zupt.sigma_velocity = 0.1 * cfg.zupt.sigma_velocity;  // the floor of sim::filterConfigOf's rule
  // A Gauss-Markov velocity's acceleration is white, as large per sample as the accelerometer's
  // noise, and no stance detector would call it standing (the truth's rocking is smooth:
  // sim/vehicle_motion.hpp). This tests the updates, so every window is called stationary.
  cfg.zupt.threshold = 1e9;
  const nav::NavState s0 = testnav::restState();
  const Eigen::Matrix3d R_lb = s0.q_lb.toRotationMatrix(), R_bl = R_lb.transpose();
  const double g = nav::earth::normalGravity(s0.lat, s0.h).g;
  const double a = std::exp(-kDt / cfg.idle.tau), b = cfg.idle.sigma * std::sqrt(1.0 - a * a);
  constexpr int kRuns = 200, kSamples = 1500;  // 30 s, 60 windows, the velocity rows in every 4th
  constexpr int A = nav::state::kAtt.index, G = nav::state::kGyroDrift.index, V = nav::state::kVel.index;
  RestingNees out;
  std::mt19937_64 rng(2027);
  std::normal_distribution<double> n(0.0, 1.0);
  // The filter's velocity sigma 5 cm/s (what GPS leaves a car that has just stopped).
  nav::Ekf15::Matrix P0 = nav::initialCovariance<15>(cfg, s0);
  P0.block<3, 3>(V, V) = 0.05 * 0.05 * Eigen::Matrix3d::Identity();
  if (coast_s > 0.0) {
    // eps = eps_0 + R_lb dw coast_s (error_model.hpp: F_eps,dw = R_lb).
    const Eigen::Matrix3d P_w = P0.block<3, 3>(G, G);
    const Eigen::Matrix3d M = R_lb * coast_s;
    P0.block<3, 3>(A, A) = std::pow(0.1 * testnav::kDeg, 2) * Eigen::Matrix3d::Identity() + M * P_w * M.transpose();
    P0.block<3, 3>(A, G) = M * P_w;
    P0.block<3, 3>(G, A) = P0.block<3, 3>(A, G).transpose();
  }
  Eigen::Matrix<double, 6, 6> P_aw;
  P_aw << P0.block<3, 3>(A, A), P0.block<3, 3>(A, G), P0.block<3, 3>(G, A), P0.block<3, 3>(G, G);
  const Eigen::Matrix<double, 6, 6> L_aw = P_aw.llt().matrixL();
  const Eigen::Matrix3d L_v = P0.block<3, 3>(V, V).llt().matrixL();
  for (int run = 0; run < kRuns; ++run) {
    // The filter starts with velocity, attitude and drift errors drawn from its initial covariance.
    Eigen::Vector3d v_l(cfg.idle.sigma * n(rng), cfg.idle.sigma * n(rng), cfg.idle.sigma * n(rng));
    nav::NavState start = s0;
    start.v_l = v_l + L_v * Eigen::Vector3d(n(rng), n(rng), n(rng));
    Eigen::Matrix<double, 6, 1> z;
    for (int i = 0; i < 6; ++i) z(i) = n(rng);
    const Eigen::Matrix<double, 6, 1> e_aw = L_aw * z;
    const Eigen::Vector3d eps = e_aw.head<3>();
    start.q_lb = (Eigen::Quaterniond(Eigen::AngleAxisd(eps.norm(), eps.normalized())) * s0.q_lb).normalized();
    nav::Ekf15 ekf;
    EXPECT_EQ(ekf.initialise(cfg, start, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), P0), nav::Status::kOk);
    nav::LandVehicleAids<15> aids;
    // The estimate is zero, so the drift error (true minus estimate) is the true drift.
    Eigen::Vector3d b_g = e_aw.tail<3>(), b_a;
    for (int i = 0; i < 3; ++i) b_a(i) = cfg.imu.accel_bias.sigma(i) * n(rng);
    int c = 0;
    // When the samples go through the aids' schedule.
    for (int k = 1; k <= kSamples; ++k) {
      const Eigen::Vector3d v_next = a * v_l + b * Eigen::Vector3d(n(rng), n(rng), n(rng));
      nav::ImuIncrement inc;
      inc.t = k * kDt;
      inc.dt = kDt;
      const Eigen::Vector3d w = R_bl * nav::earth::omegaIeL(s0.lat);
      const Eigen::Vector3d dv_b = R_bl * (v_next - v_l + Eigen::Vector3d(0.0, 0.0, g) * kDt);
      for (int i = 0; i < 3; ++i) {
        inc.dtheta_b(i) = (w(i) + b_g(i)) * kDt + cfg.imu.gyro_arw(i) * std::sqrt(kDt) * n(rng);
        inc.dvel_b(i) = dv_b(i) + b_a(i) * kDt + cfg.imu.accel_vrw(i) * std::sqrt(kDt) * n(rng);
        const double ag = std::exp(-kDt / cfg.imu.gyro_drift.tau(i)), aa = std::exp(-kDt / cfg.imu.accel_bias.tau(i));
        b_g(i) = ag * b_g(i) + cfg.imu.gyro_drift.sigma(i) * std::sqrt(1.0 - ag * ag) * n(rng);
        b_a(i) = aa * b_a(i) + cfg.imu.accel_bias.sigma(i) * std::sqrt(1.0 - aa * aa) * n(rng);
      }
      v_l = v_next;
      EXPECT_EQ(ekf.predict(inc), nav::Status::kOk);
      aids.afterImuSample(ekf);
      if (c < RestingNees::kChecks && k == out.samples[c]) {
        ekf.flushCovariance();
        const nav::Ekf15::Matrix P = ekf.standardCovariance();
        const Eigen::Vector3d e_v = ekf.state().v_l - v_l;
        const Eigen::Matrix3d P_v = P.block<3, 3>(V, V);
        // eps from R_lb_computed = exp([eps x]) R_lb_true (error_state.hpp).
        const Eigen::AngleAxisd d(ekf.state().q_lb.toRotationMatrix() * R_bl);
        const Eigen::Vector3d e_a = d.angle() * d.axis();
        const Eigen::Matrix3d P_a = P.block<3, 3>(A, A);
        out.velocity[c] += e_v.dot(P_v.ldlt().solve(e_v)) / kRuns;
        out.attitude[c] += e_a.dot(P_a.ldlt().solve(e_a)) / kRuns;
        ++c;
      }
    }
    EXPECT_GT(aids.counts().zupt_rate_only, 0u);
  }
  return out;
}

// Then at each instant, between velocity rows and right after them, the mean NEES over the runs is
// inside the two-sided 99.9 % bounds of chi-square(3 runs) / runs.
void expectInside(const double (&nees)[RestingNees::kChecks], const RestingNees& r, const char* what) {
  constexpr int kRuns = 200;
  const boost::math::chi_squared chi(3.0 * kRuns);
  const double lo = boost::math::quantile(chi, 0.0005) / kRuns, hi = boost::math::quantile(chi, 0.9995) / kRuns;
  for (int c = 0; c < RestingNees::kChecks; ++c) {
    EXPECT_GT(nees[c], lo) << what << " at sample " << r.samples[c];
    EXPECT_LT(nees[c], hi) << what << " at sample " << r.samples[c];
  }
}

}  // namespace

// (The NHC alone at rest has no such test here: without GPS its forward axis drifts with the
// accelerometer bias, 1.5 m/s in 30 s, and the constraint's second-order term grows with it;
// urban_outages_nhc measures it with GPS: README.)
TEST(Zupt, GivenACarRockingAtRest_WhenTheScheduleUpdatesIt_ThenTheVelocityNeesOfManyRunsIsInsideItsChiSquareBounds) {
  const RestingNees r = restingNees(0.0);
  expectInside(r.velocity, r, "velocity");
  expectInside(r.attitude, r, "attitude");
}

// The ZARU's window mean carries the rate noise the mechanization integrated into the attitude
// over the same window (zupt.cpp). Where the attitude error is correlated with the drift error, as
// after a coast, an update that ignores that cross-covariance corrects the attitude more than it
// accounts for: the attitude NEES of 200 such runs fell below its band (urban_outages_nhc's stops).
TEST(Zupt, GivenAttitudeAndDriftErrorsCorrelatedByACoast_WhenTheZaruRunsAtRest_ThenTheAttitudeNeesIsInsideItsBounds) {
  const RestingNees r = restingNees(60.0);
  expectInside(r.velocity, r, "velocity");
  expectInside(r.attitude, r, "attitude");
}

// The same with the invariant filter, which carries the cross-covariance into its own error
// (zupt.cpp). Without C it fails as the standard one does; at rest the map itself is close to the
// identity on the rows C fills (the velocity is zero), so this checks the path, not the map.
TEST(Zupt, GivenTheInvariantFilterAfterACoast_WhenTheZaruRunsAtRest_ThenItsAttitudeNeesIsInsideItsBoundsToo) {
  const RestingNees r = restingNees(60.0, nav::ErrorModel::kInvariant);
  expectInside(r.velocity, r, "velocity");
  expectInside(r.attitude, r, "attitude");
}

TEST(Nhc, GivenACarAtRestOrMoving_ThenTheConstraintIsSpacedOnlyWhereTheRockingHasMostOfItsVariance) {
  nav::FilterConfig cfg = zuptConfig();
  cfg.nhc.every_samples = 5;
  cfg.idle.fade_speed = 2.0;
  nav::NavState s = testnav::restState();
  nav::Ekf15 ekf;
  const auto run = [&](const nav::NavState& s0) {
    EXPECT_EQ(ekf.initialise(cfg, s0, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()), nav::Status::kOk);
    std::mt19937_64 rng(3);
    for (int k = 1; k <= 3; ++k) ekf.predict(standing(s0, cfg, k * kDt, rng, 0.0));
    return nav::nhcRestEvery(ekf, cfg.nhc);
  };
  EXPECT_EQ(run(s), 1);  // no rocking in the model
  cfg.idle.sigma = 0.002;
  cfg.idle.tau = 1.0;
  EXPECT_EQ(run(s), 20);  // 2 tau over 0.1 s
  s.v_l = Eigen::Vector3d(0.0, 0.8, 0.0);  // (1 - fade)^4 = 0.57: still more than half
  EXPECT_EQ(run(s), 20);
  s.v_l = Eigen::Vector3d(0.0, 1.0, 0.0);  // 0.41
  EXPECT_EQ(run(s), 1);
}
