// The alignment (nav/alignment.hpp) on exact data at rest: the attitude carried between levelling
// and the start is the attitude against the local frame, whether the static mean rate is taken
// out (gyro_bias_from_static) or the local frame's rotation is applied at the start; and the
// static mean rate minus the Earth's rate is the gyro-bias estimate; and the start covariance of the
// layouts with g-sensitivity and scale-factor states holds what those errors did before the start.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include <boost/math/distributions/chi_squared.hpp>

#include <Eigen/Cholesky>

#include "nav/alignment.hpp"
#include "nav/earth.hpp"

namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
constexpr double kLat = 30.0 * kDeg, kLon = 31.0 * kDeg, kH = 100.0;

// A vehicle at rest with attitude `att`: the gyros see the Earth's rate plus `bias`, the
// accelerometers the reaction to normal gravity, exactly.
nav::ImuIncrement atRest(double t, double dt, const nav::EulerAngles& att, const Eigen::Vector3d& gyro_bias_b) {
  const Eigen::Matrix3d R_bl = nav::rotationLbFromEuler(att).transpose();
  const Eigen::Vector3d w = R_bl * nav::earth::omegaIeL(kLat) + gyro_bias_b;
  const Eigen::Vector3d f = R_bl * Eigen::Vector3d(0.0, 0.0, nav::earth::normalGravity(kLat, kH).g);
  return nav::incrementFromRates(t, dt, w, f);
}

nav::GpsFix fixAtRest(double t) {
  nav::GpsFix f;
  f.t = t;
  f.lat = kLat;
  f.lon = kLon;
  f.h = kH;
  f.v_l.setZero();
  f.pos_std_enu = Eigen::Vector3d::Constant(1.0);
  f.vel_std_enu = Eigen::Vector3d::Constant(0.05);
  return f;
}

double angleBetween(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) { return a.angularDistance(b); }

struct AlignRun {
  nav::AlignWait wait;
  nav::AlignedStart start;
};

// 60 s of levelling, then `wait_s` more at rest, then a fix.
AlignRun align(const nav::EulerAngles& att, const Eigen::Vector3d& bias, bool bias_from_static, double wait_s) {
  nav::AlignmentSettings s;
  s.level_s = 60.0;
  s.azimuth_given = true;
  s.azimuth_sigma = 1.0 * kDeg;
  s.gyro_bias_from_static = bias_from_static;
  nav::FilterConfig cfg;
  cfg.imu.accel_vrw.setConstant(1e-3);
  cfg.imu.gyro_drift.sigma.setConstant(0.2 * kDeg);
  cfg.imu.accel_bias.sigma.setConstant(0.01);
  nav::Aligner a;
  EXPECT_EQ(a.configure(s, cfg), nav::Status::kOk);
  const double dt = 0.01;
  const auto n = static_cast<int>(std::lround((60.0 + wait_s) / dt));
  for (int k = 1; k <= n; ++k) a.addImu(atRest(k * dt, dt, att, bias));
  AlignRun r;
  r.wait = a.tryStart(fixAtRest(n * dt), n * dt, att.azimuth, r.start);
  return r;
}

// A level vehicle at rest for settings.level_s, then a fix: the start the aligner gives.
nav::AlignedStart startAtRest(const nav::AlignmentSettings& settings, const nav::FilterConfig& cfg) {
  nav::Aligner a;
  EXPECT_EQ(a.configure(settings, cfg), nav::Status::kOk);
  const double dt = 0.01;
  const auto n = static_cast<int>(std::lround(settings.level_s / dt));
  for (int k = 1; k <= n; ++k) a.addImu(atRest(k * dt, dt, {0.0, 0.0, 0.0}, Eigen::Vector3d::Zero()));
  nav::AlignedStart st;
  EXPECT_EQ(a.tryStart(fixAtRest(n * dt), n * dt, 0.0, st), nav::AlignWait::kNone);
  return st;
}

TEST(Alignment, GivenAStaticGyroBias_WhenTheBiasIsTakenFromTheStaticMean_ThenTheEstimateIsTheBiasAndTheAttitudeExact) {
  // Given a vehicle at rest heading 30 deg, tilted, with a gyro bias of a few tenths of deg/s
  const nav::EulerAngles att{2.0 * kDeg, -3.0 * kDeg, 30.0 * kDeg};
  const Eigen::Vector3d bias = Eigen::Vector3d(0.1, -0.2, 0.05) * kDeg;
  // When it levels for 60 s, waits 20 s and starts
  const AlignRun r = align(att, bias, true, 20.0);
  ASSERT_EQ(r.wait, nav::AlignWait::kNone);
  // Then the static mean rate minus the Earth's rate is the bias, and the attitude is the truth's
  EXPECT_LT((r.start.gyro_drift0_b - bias).norm(), 1e-12);
  EXPECT_LT(angleBetween(r.start.state.q_lb, nav::quatLbFromEuler(att)), 1e-9);
  EXPECT_NEAR(r.start.wait_s, 20.0, 1e-9);
}

TEST(Alignment, GivenNoBiasFromStatic_WhenTheVehicleWaitsBeforeTheStart_ThenTheLocalFramesRotationIsTakenOut) {
  // Given a bias-free gyro at rest: all it measures is the Earth's rate, which does not turn the body against l
  const nav::EulerAngles att{1.0 * kDeg, 2.0 * kDeg, 200.0 * kDeg};
  for (const double wait_s : {0.01, 1.0, 30.0}) {
    // When it levels, waits and starts without taking the static rate out
    const AlignRun r = align(att, Eigen::Vector3d::Zero(), false, wait_s);
    ASSERT_EQ(r.wait, nav::AlignWait::kNone);
    // Then the attitude is the truth's: the Earth's rotation over the wait (7.3e-5 rad/s: 2.2e-3 rad
    // in 30 s if taken for body rotation) is applied as the local frame's, not the body's
    EXPECT_LT(angleBetween(r.start.state.q_lb, nav::quatLbFromEuler(att)), 1e-9) << "wait " << wait_s;
    EXPECT_EQ(r.start.gyro_drift0_b, Eigen::Vector3d::Zero());
  }
}

TEST(Alignment, GivenAPositionOnlyFix_WhenTheVehicleHasMovedOn_ThenItDoesNotStartWithoutAGivenVelocity) {
  // Given a levelled aligner, a given azimuth and a fix without velocity long after the levelling
  nav::AlignmentSettings s;
  s.level_s = 10.0;
  s.azimuth_given = true;
  nav::FilterConfig cfg;
  nav::Aligner a;
  ASSERT_EQ(a.configure(s, cfg), nav::Status::kOk);
  for (int k = 1; k <= 2000; ++k) a.addImu(atRest(k * 0.01, 0.01, {0.0, 0.0, 0.0}, Eigen::Vector3d::Zero()));
  nav::GpsFix f = fixAtRest(20.0);
  f.has_velocity = false;
  nav::AlignedStart st;
  // When it is offered 10 s after the levelling, then it waits for a velocity
  EXPECT_EQ(a.tryStart(f, 20.0, 0.0, st), nav::AlignWait::kNoVelocity);
  // And with a given start velocity it starts with that velocity
  s.has_start_velocity = true;
  s.start_velocity_l = Eigen::Vector3d(3.0, 4.0, 0.0);
  ASSERT_EQ(a.configure(s, cfg), nav::Status::kOk);
  for (int k = 1; k <= 2000; ++k) a.addImu(atRest(k * 0.01, 0.01, {0.0, 0.0, 0.0}, Eigen::Vector3d::Zero()));
  ASSERT_EQ(a.tryStart(f, 20.0, 0.0, st), nav::AlignWait::kNone);
  EXPECT_EQ(st.state.v_l, s.start_velocity_l);
}

TEST(Alignment, GivenP0Sigmas_WhenTheFilterStarts_ThenTheyReplaceTheDerivedOnesAndTheCovarianceStaysPositiveDefinite) {
  // Given the alignment of the first test, and a user's p0 for position, velocity and attitude
  nav::AlignmentSettings s;
  s.level_s = 10.0;
  s.azimuth_given = true;
  s.azimuth_sigma = 1.0 * kDeg;
  s.p0_pos_enu = Eigen::Vector3d(5.0, 6.0, 7.0);
  s.p0_vel_enu = Eigen::Vector3d(0.3, 0.4, 0.5);
  s.p0_att_enu = Eigen::Vector3d(0.5, 0.6, 4.0) * kDeg;
  nav::FilterConfig cfg;
  cfg.imu.accel_vrw.setConstant(1e-3);
  cfg.imu.gyro_drift.sigma.setConstant(0.2 * kDeg);
  cfg.imu.accel_bias.sigma.setConstant(0.01);
  const nav::AlignedStart st = startAtRest(s, cfg);
  // When the start covariance is read, then its sigmas are the user's
  const nav::earth::Radii r = nav::earth::radii(kLat);
  EXPECT_NEAR(std::sqrt(st.P0(1, 1)) * (r.N + kH) * std::cos(kLat), 5.0, 1e-9);
  EXPECT_NEAR(std::sqrt(st.P0(0, 0)) * (r.M + kH), 6.0, 1e-9);
  EXPECT_NEAR(std::sqrt(st.P0(2, 2)), 7.0, 1e-9);
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(std::sqrt(st.P0(3 + i, 3 + i)), s.p0_vel_enu(i), 1e-12);
    EXPECT_NEAR(std::sqrt(st.P0(6 + i, 6 + i)), s.p0_att_enu(i), 1e-12);
  }
  // And it is still a covariance
  const Eigen::LLT<Eigen::Matrix<double, 15, 15>> llt(st.P0);
  EXPECT_EQ(llt.info(), Eigen::Success);
}

TEST(Alignment, GivenAnUnknownAzimuth_WhenTheFilterStartsAtRest_ThenItsHeadingSigmaIsTheGivenOne) {
  // Given a levelled vehicle and a given azimuth of sigma 104 deg (a uniform +-180 deg: the
  // scenario's `azimuth: unknown`)
  nav::AlignmentSettings s;
  s.level_s = 10.0;
  s.azimuth_given = true;
  s.azimuth_sigma = std::numbers::pi / std::sqrt(3.0);
  nav::FilterConfig cfg;
  cfg.imu.accel_vrw.setConstant(1e-3);
  cfg.imu.gyro_drift.sigma.setConstant(0.05 * kDeg);
  cfg.imu.accel_bias.sigma.setConstant(0.01);
  const nav::AlignedStart st = startAtRest(s, cfg);
  // When the start covariance is read, then the heading sigma is the given one, plus the tilt it
  // rotates and nothing of the GPS course's second-order term (sigma^4 would make it 214 deg,
  // beyond the covariance guard's ceiling of pi), and it is below that ceiling
  const double tilt2 = 0.5 * (st.P0(6, 6) + st.P0(7, 7));
  EXPECT_NEAR(std::sqrt(st.P0(8, 8)), s.azimuth_sigma, 1e-3 * s.azimuth_sigma + 10.0 * std::sqrt(tilt2));
  EXPECT_LT(std::sqrt(st.P0(8, 8)), std::numbers::pi);
}

// A car at rest levels its IMU, which sits turned against the car by `mount` (R_lb = R_lv R_vb),
// then starts from a fix moving along the car's forward axis at `speed` on `course`.
nav::AlignedStart startFromCourse(const nav::FilterConfig& cfg, const Eigen::Matrix3d& R_lb_true, double course,
                                  double speed) {
  nav::AlignmentSettings s;
  s.level_s = 10.0;
  s.azimuth_given = false;
  s.alignment_speed = 1.0;
  nav::Aligner a;
  EXPECT_EQ(a.configure(s, cfg), nav::Status::kOk);
  const double dt = 0.01;
  const nav::EulerAngles att = nav::eulerFromRotationLb(R_lb_true);
  for (int k = 1; k <= 1000; ++k) a.addImu(atRest(k * dt, dt, att, Eigen::Vector3d::Zero()));
  nav::GpsFix f = fixAtRest(10.0);
  f.v_l = speed * Eigen::Vector3d(std::sin(course), std::cos(course), 0.0);
  nav::AlignedStart st;
  EXPECT_EQ(a.tryStart(f, 10.0, 0.0, st), nav::AlignWait::kNone);
  return st;
}

TEST(Alignment, GivenAnImuTurnedAgainstTheCar_WhenTheAzimuthComesFromTheCourse_ThenTheMountingTurnsItOntoTheImu) {
  // Given an IMU rolled 0.5, pitched 1 and yawed 2 deg against a car heading 40 deg, and a filter
  // told that mounting (nhc.R_vb, the vehicle frame of the land-vehicle aids)
  const Eigen::Matrix3d R_vb = nav::rotationLbFromEuler({0.5 * kDeg, 1.0 * kDeg, 2.0 * kDeg});
  const double course = 40.0 * kDeg;
  const Eigen::Matrix3d R_lv = nav::rotationLbFromEuler({0.0, 0.0, course});
  const Eigen::Matrix3d R_lb_true = R_lv * R_vb;
  nav::FilterConfig cfg;
  cfg.imu.accel_vrw.setConstant(1e-3);
  cfg.nhc.R_vb = R_vb;
  // When it starts from the GPS course of the moving car
  const nav::AlignedStart st = startFromCourse(cfg, R_lb_true, course, 5.0);
  // Then its attitude is the IMU's, not the car's
  EXPECT_LT(angleBetween(st.state.q_lb, Eigen::Quaterniond(R_lb_true)), 1e-9);
  // And a filter without the mounting starts about 2 deg off in heading (the error this removes)
  cfg.nhc.R_vb.setIdentity();
  const nav::AlignedStart st_car = startFromCourse(cfg, R_lb_true, course, 5.0);
  EXPECT_GT(angleBetween(st_car.state.q_lb, Eigen::Quaterniond(R_lb_true)), 1.9 * kDeg);
}

TEST(Alignment, GivenACarThatSlips_WhenTheAzimuthComesFromTheCourse_ThenTheSlipAtThatSpeedJoinsTheHeadingSigma) {
  // Given a filter with the vehicle model (nhc on): 0.03 m/s of random lateral velocity that fades
  // below 2 m/s as s^2 / (s^2 + 2^2)
  nav::FilterConfig cfg;
  cfg.imu.accel_vrw.setConstant(1e-3);
  const Eigen::Matrix3d R_lb = nav::rotationLbFromEuler({0.0, 0.0, 10.0 * kDeg});
  const nav::AlignedStart plain = startFromCourse(cfg, R_lb, 10.0 * kDeg, 3.0);
  cfg.nhc.on = true;
  cfg.nhc.sigma_lateral = 0.03;
  cfg.nhc.fade_speed = 2.0;
  // When it starts from the course at 3 m/s
  const nav::AlignedStart car = startFromCourse(cfg, R_lb, 10.0 * kDeg, 3.0);
  // Then the filter's start heading variance grows by the slip's (sigma fade / speed)^2 and
  // nothing else moves; the alignment shared by all estimators is unchanged
  EXPECT_NEAR(car.course_speed, 3.0, 1e-12);
  EXPECT_EQ(car.P0, plain.P0);
  const double slip = 0.03 * (9.0 / 13.0) / 3.0;
  const Eigen::Matrix<double, 15, 15> P_car = nav::startCovariance<15>(cfg, car);
  cfg.nhc.on = false;
  const Eigen::Matrix<double, 15, 15> P_plain = nav::startCovariance<15>(cfg, car);
  EXPECT_NEAR(P_car(8, 8) - P_plain(8, 8), slip * slip, 1e-15);
  Eigen::Matrix<double, 15, 15> d = P_car - P_plain;
  d(8, 8) = 0.0;
  EXPECT_EQ(d.cwiseAbs().maxCoeff(), 0.0);
}

// The start of the 33-state layout (bias, scale factor and g-sensitivity states) or the 48-state one
// (and misalignments and the gyro's in-run drift) over many draws of the sensor errors at rest: the
// start errors of the attitude and the sensor states against startCovariance<N>, their mean NEES
// and its dof. bias_from_static: the static mean rate is the gyro-drift estimate.
template <int N>
std::pair<double, int> meanStartNees(bool bias_from_static, int draws) {
  using L = nav::StateLayout<N>;
  // A short wait and a small drift keep the wait's rotation (0.15 deg) first order against the
  // angle random walk that the start covariance must also hold.
  constexpr double dt = 0.02, level_s = 60.0, wait_s = 1.0, g = 9.79;
  const double arw = 0.005 * kDeg, vrw = 400e-6 * g, sigma_A = 1e-3;
  const double sigma_b = 0.05 * kDeg, sigma_G = 0.1 * kDeg / g, sigma_sg = 2e-3, sigma_a = 0.01, sigma_sa = 1e-3;
  nav::AlignmentSettings s;
  s.level_s = level_s;
  s.azimuth_given = true;
  s.azimuth_sigma = sigma_A;
  s.gyro_bias_from_static = bias_from_static;
  nav::FilterConfig cfg;
  cfg.imu.accel_vrw.setConstant(vrw);
  cfg.imu.gyro_arw.setConstant(arw);
  cfg.imu.gyro_drift.sigma.setConstant(sigma_b);
  cfg.imu.gyro_drift.tau.setConstant(1e9);
  cfg.imu.accel_bias.sigma.setConstant(sigma_a);
  cfg.imu.accel_bias.tau.setConstant(1e9);
  cfg.imu.gyro_scale.sigma.setConstant(sigma_sg);
  cfg.imu.accel_scale.sigma.setConstant(sigma_sa);
  cfg.imu.gyro_g_sensitivity_sigma.setConstant(sigma_G);
  cfg.gps_pos_error.sigma.setConstant(1.0);
  const double sigma_m = 1e-3, sigma_d = 15.0 / 3600.0 * kDeg;
  cfg.imu.gyro_misalign_sigma = sigma_m;
  cfg.imu.accel_misalign_sigma = sigma_m;
  cfg.imu.gyro_wander = {Eigen::Vector3d::Constant(sigma_d), Eigen::Vector3d::Constant(100.0)};
  // The static mean measured the bias to its noise (the g-sensitivity's part it took for bias).
  if (bias_from_static) cfg.p0.gyro_drift.setConstant(arw / std::sqrt(level_s));
  const nav::EulerAngles att{2.0 * kDeg, -3.0 * kDeg, 30.0 * kDeg};
  const Eigen::Quaterniond q_true = nav::quatLbFromEuler(att);
  const Eigen::Matrix3d R_bl = q_true.toRotationMatrix().transpose();
  const Eigen::Vector3d w_b = R_bl * nav::earth::omegaIeL(kLat);
  const Eigen::Vector3d f_b = R_bl * Eigen::Vector3d(0.0, 0.0, nav::earth::normalGravity(kLat, kH).g);
  std::mt19937_64 rng(20261224);
  std::normal_distribution<double> n01;
  const auto draw = [&](double sigma) { return Eigen::Vector3d(sigma * n01(rng), sigma * n01(rng), sigma * n01(rng)); };
  int idx[N], m = 0;
  for (const nav::StateBlock b : {L::kAtt, L::kGyroDrift, L::kAccelBias, L::kGyroScale, L::kAccelScale, L::kGyroGSens,
                                  L::kGyroMisalign, L::kAccelMisalign, L::kGyroWander})
    for (int k = 0; k < b.dof; ++k) idx[m++] = b.index + k;
  double sum = 0.0;
  for (int d = 0; d < draws; ++d) {
    const Eigen::Vector3d b = draw(sigma_b), ba = draw(sigma_a), sg = draw(sigma_sg), sa = draw(sigma_sa);
    Eigen::Matrix3d G, M_g = Eigen::Matrix3d::Zero(), M_a = Eigen::Matrix3d::Zero();
    for (int i = 0; i < 3; ++i) G.row(i) = draw(sigma_G).transpose();
    Eigen::Vector3d d_g = Eigen::Vector3d::Zero();
    if constexpr (L::kHasMisalign) {
      for (int k = 0; k < 6; ++k) {
        M_g(nav::state::kMisalignRow[k], nav::state::kMisalignCol[k]) = sigma_m * n01(rng);
        M_a(nav::state::kMisalignRow[k], nav::state::kMisalignCol[k]) = sigma_m * n01(rng);
      }
      d_g = draw(sigma_d);
    }
    nav::Aligner a;
    EXPECT_EQ(a.configure(s, cfg), nav::Status::kOk);
    const auto n = static_cast<int>(std::lround((level_s + wait_s) / dt));
    const Eigen::Vector3d w_meas = w_b + sg.cwiseProduct(w_b) + M_g * w_b + b + d_g + G * f_b;
    const Eigen::Vector3d f_meas = f_b + sa.cwiseProduct(f_b) + M_a * f_b + ba;
    for (int k = 1; k <= n; ++k) {
      nav::ImuIncrement inc = nav::incrementFromRates(k * dt, dt, w_meas, f_meas);
      inc.dtheta_b += draw(arw * std::sqrt(dt));
      inc.dvel_b += draw(vrw * std::sqrt(dt));
      a.addImu(inc);
    }
    nav::AlignedStart st;
    EXPECT_EQ(a.tryStart(fixAtRest(n * dt), n * dt, att.azimuth + sigma_A * n01(rng), st), nav::AlignWait::kNone);
    const Eigen::Matrix<double, N, N> P0 = nav::startCovariance<N>(cfg, st);
    // Errors as error_state.hpp defines them: the attitude computed against true, the sensor
    // states true minus the filter's initial estimate (the drift's: st.gyro_drift0_b).
    Eigen::Matrix<double, N, 1> e = Eigen::Matrix<double, N, 1>::Zero();
    const Eigen::AngleAxisd eps(st.state.q_lb * q_true.conjugate());
    e.template segment<3>(L::kAtt.index) = eps.angle() * eps.axis();
    e.template segment<3>(L::kGyroDrift.index) = b - st.gyro_drift0_b;
    e.template segment<3>(L::kAccelBias.index) = ba;
    e.template segment<3>(L::kGyroScale.index) = sg;
    e.template segment<3>(L::kAccelScale.index) = sa;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) e(L::kGyroGSens.index + 3 * i + j) = G(i, j);
    if constexpr (L::kHasMisalign) {
      for (int k = 0; k < 6; ++k) {
        e(L::kGyroMisalign.index + k) = M_g(nav::state::kMisalignRow[k], nav::state::kMisalignCol[k]);
        e(L::kAccelMisalign.index + k) = M_a(nav::state::kMisalignRow[k], nav::state::kMisalignCol[k]);
      }
      e.template segment<3>(L::kGyroWander.index) = d_g;
    }
    Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic> Ps(m, m);
    Eigen::Matrix<double, Eigen::Dynamic, 1> es(m);
    for (int i = 0; i < m; ++i) {
      es(i) = e(idx[i]);
      for (int j = 0; j < m; ++j) Ps(i, j) = P0(idx[i], idx[j]);
    }
    sum += es.dot(Ps.ldlt().solve(es));
  }
  return {sum / draws, m};
}

TEST(Alignment, GivenScaleAndGSensitivityStates_WhenTheFilterStartsAfterAWaitAtRest_ThenTheStartCovarianceHoldsWhatTheyDid) {
  // Given an IMU at rest whose gyros also see g-sensitivity G f, scale factors (and, for the
  // 48-state layout, cross-axis coupling and an in-run drift), and whose accelerometers see
  // biases and scale factors (and coupling), drawn from the filter's own sigmas
  constexpr int kDraws = 400;
  for (const bool from_static : {false, true}) {
    // When it levels for 60 s, waits 1 s (the gyros turning the attitude by (b + G f) 1 s) and
    // starts, with the static mean rate as the drift estimate or not
    for (const auto [nees, dof] : {meanStartNees<33>(from_static, kDraws), meanStartNees<48>(from_static, kDraws)}) {
      // Then the start errors of attitude and sensor states are chi-square distributed with
      // their dof (24, 39) under startCovariance (99.9 % bounds of the mean): without the
      // g-sensitivity's part the wait's tilt or the static drift estimate (0.1 deg/s of G g) is far
      // outside them
      const boost::math::chi_squared chi(static_cast<double>(dof) * kDraws);
      const double lo = boost::math::quantile(chi, 0.0005) / kDraws, hi = boost::math::quantile(chi, 0.9995) / kDraws;
      EXPECT_GT(nees, lo) << "bias from static " << from_static << ", " << dof << " dof";
      EXPECT_LT(nees, hi) << "bias from static " << from_static << ", " << dof << " dof";
    }
  }
}

}  // namespace
