// The optional state blocks of nav/error_state.hpp (StateLayout): GPS Gauss-Markov position error
// (18 and 24 states) and gyro/accelerometer scale factors (21 and 24).
//   - With zero sigma for every optional block, each layout is the 15-state filter.
//   - The new measurement columns equal central differences of the measurement model.
//   - Against a truth with Gauss-Markov GPS error, the 18-state filter's position covariance
//     covers its error across trials (chi-square bound), where the 15-state one, told the same
//     total sigma as white noise, is optimistic.
//   - A scale factor the filter carries as a state is compensated: the rate it integrates is the
//     true one once the estimate is right.
#include <gtest/gtest.h>

#include <boost/math/distributions/chi_squared.hpp>
#include <cmath>
#include <random>

#include "nav/nav.hpp"
#include "tests/nav/constant_velocity_drive.hpp"

namespace {

using testdrive::kDeg;
using testdrive::kImuDt;

// The drive's truth with a fix per second (position: white noise of sigma white_sigma plus
// `coloured`, E, N, U [m], reported as their total sigma; velocity: white noise of the sigma it
// reports); runs the filter from truth, with the initial errors drawn from P0 when `draw`.
template <int N>
nav::Ekf<N> runFilter(const testdrive::Drive& d, const nav::FilterConfig& cfg, const std::vector<Eigen::Vector3d>& coloured,
                      double white_sigma, std::mt19937& gen, bool draw, Eigen::Vector3d* err_enu_out = nullptr) {
  std::normal_distribution<double> nd;
  nav::NavState s0 = d.truth.front();
  Eigen::Vector3d e0 = Eigen::Vector3d::Zero();
  if (draw) {
    const nav::earth::Radii r = nav::earth::radii(s0.lat);
    for (int i = 0; i < 3; ++i) e0(i) = cfg.p0.pos_enu(i) * nd(gen);
    s0.lat += e0.y() / (r.M + s0.h);
    s0.lon += e0.x() / ((r.N + s0.h) * std::cos(s0.lat));
    s0.h += e0.z();
    for (int i = 0; i < 3; ++i) s0.v_l(i) += cfg.p0.vel_enu(i) * nd(gen);
    Eigen::Vector3d eps;
    for (int i = 0; i < 3; ++i) eps(i) = cfg.p0.att_enu(i) * nd(gen);
    s0.q_lb = (nav::quatFromRotationVector(eps) * s0.q_lb).normalized();  // R_computed = exp([eps x]) R_true
  }
  nav::Ekf<N> ekf;
  EXPECT_EQ(ekf.initialise(cfg, s0, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()), nav::Status::kOk);
  const int per_fix = static_cast<int>(std::lround(1.0 / kImuDt));
  for (std::size_t k = 1; k < d.imu.size(); ++k) {
    ekf.predict(d.imu[k]);
    if (k % static_cast<std::size_t>(per_fix) == 0) {
      const Eigen::Vector3d white(white_sigma * nd(gen), white_sigma * nd(gen), white_sigma * nd(gen));
      const double total = std::sqrt(white_sigma * white_sigma + cfg.gps_pos_error.sigma.squaredNorm() / 3.0);
      nav::GpsFix fix = testdrive::fixOf(d.truth[k], coloured[k / static_cast<std::size_t>(per_fix)] + white,
                                         Eigen::Vector3d::Constant(total), true);
      for (int i = 0; i < 3; ++i) fix.v_l(i) += fix.vel_std_enu(i) * nd(gen);  // the velocity noise it reports
      ekf.updateGps(fix);
    }
  }
  if (err_enu_out) *err_enu_out = nav::earth::enuOffset(d.truth.back().lat, d.truth.back().lon, d.truth.back().h,
                                                        ekf.state().lat, ekf.state().lon, ekf.state().h);
  return ekf;
}

}  // namespace

// Given zero sigmas for the optional blocks, when each layout runs the same drive and fixes as the
// 15-state filter, then its navigation solution is the 15-state one (to round-off).
TEST(Layouts, GivenZeroSigmaOptionalBlocks_WhenRun_ThenEveryLayoutIsTheFifteenStateFilter) {
  nav::FilterConfig cfg = testdrive::mpuConfig();
  cfg.gps_pos_error.sigma.setZero();
  cfg.imu.gyro_scale.sigma.setZero();
  cfg.imu.accel_scale.sigma.setZero();
  const testdrive::Drive d = testdrive::constantVelocityDrive(120.0, {10.0, 5.0, 0.0}, cfg, 3);
  const std::vector<Eigen::Vector3d> none(200, Eigen::Vector3d::Zero());
  std::mt19937 g15(5), g18(5), g21(5), g24(5), g27(5), g33(5);
  const auto e15 = runFilter<15>(d, cfg, none, 1.5, g15, false);
  const auto e18 = runFilter<18>(d, cfg, none, 1.5, g18, false);
  const auto e21 = runFilter<21>(d, cfg, none, 1.5, g21, false);
  const auto e24 = runFilter<24>(d, cfg, none, 1.5, g24, false);
  const auto e27 = runFilter<27>(d, cfg, none, 1.5, g27, false);
  const auto e33 = runFilter<33>(d, cfg, none, 1.5, g33, false);
  const nav::NavState& s = e15.state();
  for (const nav::NavState* o : {&e18.state(), &e21.state(), &e24.state(), &e27.state(), &e33.state()}) {
    const Eigen::Vector3d de = nav::earth::enuOffset(s.lat, s.lon, s.h, o->lat, o->lon, o->h);
    EXPECT_LT(de.norm(), 1e-6);
    EXPECT_LT((o->v_l - s.v_l).norm(), 1e-8);
  }
  EXPECT_LT((e24.covariance().topLeftCorner<15, 15>() - e15.covariance()).norm(), 1e-9 * e15.covariance().norm());
  EXPECT_LT((e33.covariance().topLeftCorner<15, 15>() - e15.covariance()).norm(), 1e-9 * e15.covariance().norm());
}

// Given a moving filter state, when the GPS-error, scale-factor and g-sensitivity columns of H are
// compared with central differences of the innovation, then they agree.
TEST(Layouts, GivenTheOptionalBlocks_WhenHIsDifferentiatedNumerically_ThenTheColumnsAgree) {
  nav::FilterConfig cfg = testdrive::mpuConfig();
  cfg.lever_arm_b = {0.3, 1.2, 1.4};
  cfg.gps_pos_error.sigma.setConstant(2.0);
  const testdrive::Drive d = testdrive::constantVelocityDrive(2.0, {10.0, 5.0, 0.0}, cfg, 3);
  nav::NavState s = d.truth.back();
  s.q_lb = nav::quatLbFromEuler({2.0 * kDeg, -3.0 * kDeg, 40.0 * kDeg});
  const Eigen::Vector3d omega(0.1, -0.2, 0.3), e_gps(1.0, -2.0, 0.5), f_b(1.5, -0.8, 9.9);
  const nav::GpsFix fix = testdrive::fixOf(d.truth.back(), {1.0, 2.0, 3.0}, Eigen::Vector3d::Constant(3.0), true);
  const auto model = [&](const Eigen::Vector3d& w, const Eigen::Vector3d& e, Eigen::Matrix<double, 6, 33>& H) {
    nav::GpsMeasurementModel m = nav::gpsMeasurementModel(cfg, s, w, fix);
    nav::layoutMeasurement<33>(cfg, s, w, f_b, e, fix, m, H);
    return m.innovation;
  };
  Eigen::Matrix<double, 6, 33> H, Hx;
  model(omega, e_gps, H);
  using L = nav::StateLayout<33>;
  for (int i = 0; i < 3; ++i) {
    // GPS error: the state is estimate minus truth, so +h in the estimate is +h in the state.
    const double h = 1e-3;
    Eigen::Vector3d ep = e_gps, em = e_gps;
    ep(i) += h;
    em(i) -= h;
    const Eigen::Matrix<double, 6, 1> dnu = (model(omega, ep, Hx) - model(omega, em, Hx)) / (2.0 * h);
    for (int r = 0; r < 6; ++r) EXPECT_NEAR(dnu(r), H(r, L::kGpsError.index + i), 1e-9 * std::abs(H(r, L::kGpsError.index + i)) + 1e-14);
    // Gyro scale residual ds_i: the compensated rate carries ds_i * omega_i more.
    const double hs = 1e-4;
    Eigen::Vector3d wp = omega, wm = omega;
    wp(i) += hs * omega(i);
    wm(i) -= hs * omega(i);
    const Eigen::Matrix<double, 6, 1> dnu_s = (model(wp, e_gps, Hx) - model(wm, e_gps, Hx)) / (2.0 * hs);
    for (int r = 3; r < 6; ++r) EXPECT_NEAR(dnu_s(r), H(r, L::kGyroScale.index + i), 1e-8);
    // G-sensitivity residual dG_ij: the compensated rate on axis i carries dG_ij * f_j more.
    for (int j = 0; j < 3; ++j) {
      const double hg = 1e-5;
      Eigen::Vector3d gp = omega, gm = omega;
      gp(i) += hg * f_b(j);
      gm(i) -= hg * f_b(j);
      const Eigen::Matrix<double, 6, 1> dnu_g = (model(gp, e_gps, Hx) - model(gm, e_gps, Hx)) / (2.0 * hg);
      for (int r = 0; r < 6; ++r) EXPECT_NEAR(dnu_g(r), H(r, L::kGyroGSens.index + 3 * i + j), 1e-7) << i << j << r;
    }
  }
}

// Given fixes with a Gauss-Markov error (2 m per axis, 60 s) plus 0.5 m white noise, on 100 trials
// of a 300 s drive, when the 18-state filter carries the coloured error as states and the 15-state
// one is told the same total sigma as white, then at the end the 18-state filter's position NEES
// summed over trials lies inside the chi-square(3 x 100) 99 % interval and the 15-state one's
// lies above it.
TEST(Layouts, GivenGaussMarkovGpsError_WhenTheEighteenStateFilterCarriesIt_ThenItsPositionCovarianceCoversItsError) {
  nav::FilterConfig cfg = testdrive::mpuConfig();
  // The drive's IMU has white noise only: the filter is told so (no bias to wander), and its
  // initial errors are drawn from P0, so that the truth is the filter's own model but for the
  // coloured GPS error.
  cfg.imu.gyro_drift.sigma.setConstant(1e-12);
  cfg.imu.accel_bias.sigma.setConstant(1e-12);
  cfg.gps_pos_error.sigma.setConstant(2.0);
  cfg.gps_pos_error.tau.setConstant(60.0);
  cfg.gps_min_pos_sigma = 0.1;
  cfg.gate_chi2_pos_vel = 1e9;  // no gating: every fix in both filters
  constexpr int kTrials = 100;
  constexpr double kWhite = 0.5, kSeconds = 300.0;
  const double phi = std::exp(-1.0 / 60.0);
  double nees15 = 0.0, nees18 = 0.0;
  for (int trial = 0; trial < kTrials; ++trial) {
    const testdrive::Drive d = testdrive::constantVelocityDrive(kSeconds, {10.0, 5.0, 0.0}, cfg, 100u + trial);
    std::mt19937 gen(1000u + trial);
    std::normal_distribution<double> nd;
    std::vector<Eigen::Vector3d> e(static_cast<std::size_t>(kSeconds) + 2);
    for (int i = 0; i < 3; ++i) e[0](i) = 2.0 * nd(gen);
    for (std::size_t k = 1; k < e.size(); ++k)
      for (int i = 0; i < 3; ++i) e[k](i) = phi * e[k - 1](i) + 2.0 * std::sqrt(1.0 - phi * phi) * nd(gen);
    std::mt19937 g15(7u + trial), g18(7u + trial);
    Eigen::Vector3d err15, err18;
    const auto f15 = runFilter<15>(d, cfg, e, kWhite, g15, true, &err15);
    const auto f18 = runFilter<18>(d, cfg, e, kWhite, g18, true, &err18);
    const auto neesOf = [](const auto& f, const Eigen::Vector3d& err_enu) {
      const nav::NavState& s = f.state();
      const nav::earth::Radii r = nav::earth::radii(s.lat);
      const Eigen::Vector3d e_state(err_enu.y() / (r.M + s.h), err_enu.x() / ((r.N + s.h) * std::cos(s.lat)), err_enu.z());
      const Eigen::Matrix3d P = f.currentCovariance().template topLeftCorner<3, 3>();
      return e_state.dot(P.ldlt().solve(e_state));
    };
    nees15 += neesOf(f15, err15);
    nees18 += neesOf(f18, err18);
  }
  const boost::math::chi_squared chi(3.0 * kTrials);
  const double lo = boost::math::quantile(chi, 0.005), hi = boost::math::quantile(chi, 0.995);
  EXPECT_GT(nees18, lo);
  EXPECT_LT(nees18, hi);
  EXPECT_GT(nees15, hi);
  std::printf("summed position NEES over %d trials (99 %% interval %.0f-%.0f): ekf18 %.0f, ekf15 %.0f\n", kTrials, lo,
              hi, nees18, nees15);
}

// Given IMU data with a 2 % gyro scale factor on z, when the 21-state filter's scale estimate is
// that value, then the rate it integrates is the true one (the compensation inverts the model).
TEST(Layouts, GivenAKnownScaleFactor_WhenCompensated_ThenTheIntegratedRateIsTheTrueOne) {
  nav::FilterConfig cfg = testdrive::mpuConfig();
  cfg.imu.gyro_scale.sigma.setConstant(0.03);
  cfg.imu.accel_scale.sigma.setConstant(0.03);
  const testdrive::Drive d = testdrive::constantVelocityDrive(1.0, {10.0, 5.0, 0.0}, cfg, 3);
  nav::Ekf21 ekf;
  ASSERT_EQ(ekf.initialise(cfg, d.truth.front(), Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()), nav::Status::kOk);
  // Feed back a residual of +0.02 on the gyro z scale: the estimate becomes 0.02.
  Eigen::Matrix<double, 21, 1> dx = Eigen::Matrix<double, 21, 1>::Zero();
  dx(nav::StateLayout<21>::kGyroScale.index + 2) = 0.02;
  ekf.feedback(dx);
  EXPECT_NEAR(ekf.gyroScale().z(), 0.02, 1e-15);
  const Eigen::Vector3d w_true(0.01, -0.02, 0.5);
  nav::ImuIncrement inc = nav::incrementFromRates(kImuDt, kImuDt, Eigen::Vector3d(w_true.x(), w_true.y(), 1.02 * w_true.z()),
                                                  Eigen::Vector3d(0.0, 0.0, 9.8));
  ASSERT_EQ(ekf.predict(inc), nav::Status::kOk);
  EXPECT_NEAR((ekf.lastOmegaIbB() - w_true).norm(), 0.0, 1e-15);
}

namespace {
nav::FilterConfig completeConfig() {
  nav::FilterConfig cfg = testdrive::mpuConfig();
  cfg.gps_pos_error.sigma.setConstant(2.0);
  cfg.imu.gyro_scale.sigma.setConstant(2e-3);
  cfg.imu.accel_scale.sigma.setConstant(1e-3);
  cfg.imu.gyro_g_sensitivity_sigma.setConstant(1.8e-4);
  cfg.imu.gyro_misalign_sigma = 1e-3;
  cfg.imu.accel_misalign_sigma = 1e-3;
  cfg.imu.gyro_wander = {Eigen::Vector3d::Constant(7e-5), Eigen::Vector3d::Constant(100.0)};
  return cfg;
}
}  // namespace

// Given IMU data with gyro and accelerometer cross-axis coupling and an in-run gyro drift, when the
// 48-state filter's estimates are those values, then the rate it integrates is the true one to
// first order in the coupling (the compensation inverts w_meas = (I + M) w + d).
TEST(Layouts, GivenKnownMisalignmentsAndDrift_WhenCompensated_ThenTheIntegratedRateIsTheTrueOne) {
  const nav::FilterConfig cfg = completeConfig();
  const testdrive::Drive d = testdrive::constantVelocityDrive(1.0, {10.0, 5.0, 0.0}, cfg, 3);
  nav::Ekf48 ekf;
  ASSERT_EQ(ekf.initialise(cfg, d.truth.front(), Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()), nav::Status::kOk);
  using L = nav::StateLayout<48>;
  Eigen::Matrix3d M_g = Eigen::Matrix3d::Zero(), M_a = Eigen::Matrix3d::Zero();
  Eigen::Matrix<double, 48, 1> dx = Eigen::Matrix<double, 48, 1>::Zero();
  for (int k = 0; k < 6; ++k) {
    const int i = nav::state::kMisalignRow[k], j = nav::state::kMisalignCol[k];
    M_g(i, j) = 1e-3 * (k + 1);
    M_a(i, j) = -0.7e-3 * (k + 1);
    dx(L::kGyroMisalign.index + k) = M_g(i, j);
    dx(L::kAccelMisalign.index + k) = M_a(i, j);
  }
  const Eigen::Vector3d drift(1e-4, -2e-4, 3e-4);
  dx.segment<3>(L::kGyroWander.index) = drift;
  ekf.feedback(dx);
  EXPECT_EQ(ekf.gyroMisalignment(), M_g);
  EXPECT_EQ(ekf.accelMisalignment(), M_a);
  EXPECT_EQ(ekf.gyroWander(), drift);
  const Eigen::Vector3d w_true(0.1, -0.2, 0.5), f_true(1.5, -0.8, 9.8);
  // When it integrates one sample whose sensors carry exactly those errors
  const nav::ImuIncrement inc =
      nav::incrementFromRates(kImuDt, kImuDt, w_true + M_g * w_true + drift, f_true + M_a * f_true);
  ASSERT_EQ(ekf.predict(inc), nav::Status::kOk);
  // Then the compensated rate is the truth's up to the first-order inversion's M^2 w (2e-5 rad/s
  // here) and the drift estimate's decay over the sample towards its zero mean, exactly; without
  // the compensation it would be off by M w + d, 3e-3 rad/s
  const double decay = std::exp(-kImuDt / cfg.imu.gyro_wander.tau.x());
  const Eigen::Vector3d expected =
      w_true - M_g * M_g * w_true + (Eigen::Matrix3d::Identity() - M_g) * ((1.0 - decay) * drift);
  EXPECT_LT((ekf.lastOmegaIbB() - expected).norm(), 1e-15);
  EXPECT_GT((M_g * w_true + drift).norm(), 1e-3);
}

// Given a moving vehicle, when the misalignment and in-run drift columns of the GPS update's H (the
// lever arm's rate term) are compared with central differences of the innovation, then they agree.
TEST(Layouts, GivenTheMisalignmentAndDriftBlocks_WhenHIsDifferentiatedNumerically_ThenTheColumnsAgree) {
  nav::FilterConfig cfg = completeConfig();
  cfg.lever_arm_b = {0.3, 1.2, 1.4};
  const testdrive::Drive d = testdrive::constantVelocityDrive(2.0, {10.0, 5.0, 0.0}, cfg, 3);
  nav::NavState s = d.truth.back();
  s.q_lb = nav::quatLbFromEuler({2.0 * kDeg, -3.0 * kDeg, 40.0 * kDeg});
  const Eigen::Vector3d omega(0.1, -0.2, 0.3), e_gps(1.0, -2.0, 0.5), f_b(1.5, -0.8, 9.9);
  const nav::GpsFix fix = testdrive::fixOf(d.truth.back(), {1.0, 2.0, 3.0}, Eigen::Vector3d::Constant(3.0), true);
  const auto model = [&](const Eigen::Vector3d& w, Eigen::Matrix<double, 6, 48>& H) {
    nav::GpsMeasurementModel m = nav::gpsMeasurementModel(cfg, s, w, fix);
    nav::layoutMeasurement<48>(cfg, s, w, f_b, e_gps, fix, m, H);
    return m.innovation;
  };
  Eigen::Matrix<double, 6, 48> H, Hx;
  model(omega, H);
  using L = nav::StateLayout<48>;
  const double h = 1e-5;
  for (int k = 0; k < 6; ++k) {
    // Residual dM_ij: the compensated rate on axis i carries dM_ij * omega_j more.
    const int i = nav::state::kMisalignRow[k], j = nav::state::kMisalignCol[k];
    Eigen::Vector3d wp = omega, wm = omega;
    wp(i) += h * omega(j);
    wm(i) -= h * omega(j);
    const Eigen::Matrix<double, 6, 1> dnu = (model(wp, Hx) - model(wm, Hx)) / (2.0 * h);
    for (int r = 0; r < 6; ++r) EXPECT_NEAR(dnu(r), H(r, L::kGyroMisalign.index + k), 1e-8) << k << r;
    // The accelerometer's coupling does not enter a position and velocity fix.
    for (int r = 0; r < 6; ++r) EXPECT_EQ(H(r, L::kAccelMisalign.index + k), 0.0);
  }
  for (int i = 0; i < 3; ++i) {
    // Residual in-run drift: the compensated rate carries it like the drift.
    Eigen::Vector3d wp = omega, wm = omega;
    wp(i) += h;
    wm(i) -= h;
    const Eigen::Matrix<double, 6, 1> dnu = (model(wp, Hx) - model(wm, Hx)) / (2.0 * h);
    for (int r = 0; r < 6; ++r) {
      EXPECT_NEAR(dnu(r), H(r, L::kGyroWander.index + i), 1e-8) << i << r;
      EXPECT_EQ(H(r, L::kGyroWander.index + i), H(r, L::kGyroDrift.index + i));
    }
  }
}
