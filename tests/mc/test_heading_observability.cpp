// False heading observability on a straight (issue 15), and the observability-constrained heading
// that removes it (nav/filter_config.hpp heading_coupling_min_accel).
//
// Given a car at 30 m/s on a 600 s straight, exact IMU increments and 1 Hz fixes. At constant
// speed heading is not observable, so a filter linearised at the truth (noise-free fixes: its
// estimate never leaves the truth) lets the heading sigma grow with the z-gyro bias sigma: that is
// the model's own answer, the reference. With white GPS noise the estimate leaves the truth by
// its own errors: the tilt error tilts R_lb f_b, the filter's horizontal specific force becomes
// ~1e-2 m/s^2 against the true 2.3e-3 (Coriolis), and through the heading column of -[f_l x] in F
// the filter takes heading information the data do not hold. With the constraint it does not.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>

#include "nav/nav.hpp"
#include "sim/filter_setup.hpp"
#include "sim/random.hpp"
#include "sim/scenario_io.hpp"
#include "sim/truth.hpp"

namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

const char* kStraight = R"(name: straight
start: {lat_deg: 30.09, lon_deg: 31.37, h_m: 100, azimuth_deg: 60}
alignment_s: 60
segments:
  - accelerate: {speed_mps: 30, accel_mps2: 1.2}
  - cruise: {duration_s: 600}
imu:
  profile: mpu6050
  rate_hz: 50
  gyro_turn_on_dps: 0
  accel_turn_on_mg: 0
  gyro_gm_sigma_dps: 0.05
  gyro_gm_tau_s: 3600
  accel_gm_sigma_mg: [1.12, 1.12, 1.32]
  accel_gm_tau_s: 3600
gps:
  rate_hz: 1
  pos_sigma_h_m: 2.12
  pos_sigma_v_m: 4.24
  vel_sigma_mps: 0.1
  gm_sigma_h_m: 0
  gm_sigma_v_m: 0
trials: 1
seed: 7
)";

struct StraightRun {
  double sigma_yaw_deg;  // at the end of the straight
  double error_yaw_deg;
};

// The filter started on the truth when the car leaves the ramp, fed exact increments and fixes
// with the given noise factor (0: exact).
StraightRun runStraight(const sim::Scenario& sc, const sim::Trajectory& tr, double heading_min_accel, double noise,
                std::uint32_t trial) {
  nav::FilterConfig cfg = sim::filterConfigOf(sc, nav::ErrorModel::kFull, sim::driveMotion(tr));
  cfg.heading_coupling_min_accel = heading_min_accel;
  cfg.p0.att_enu = {0.01, 0.01, 0.05};
  const std::size_t k0 = static_cast<std::size_t>(std::lround(90.0 / tr.dt()));  // after the ramp
  nav::Ekf15 ekf;
  EXPECT_EQ(ekf.initialise(cfg, tr[k0].state, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()), nav::Status::kOk);
  sim::RandomStream pos(sc.seed, trial, sim::NoiseSource::GpsWhitePosition);
  sim::RandomStream vel(sc.seed, trial, sim::NoiseSource::GpsWhiteVelocity);
  for (std::size_t k = k0 + 1; k < tr.size(); ++k) {
    ekf.predict(tr[k].imu);
    const nav::NavState& s = tr[k].state;
    if (std::abs(s.t - std::round(s.t)) > 1e-6) continue;
    const nav::earth::Radii r = nav::earth::radii(s.lat);
    const Eigen::Vector3d dp = noise * Eigen::Vector3d(2.12, 2.12, 4.24).cwiseProduct(pos.normal3());
    nav::GpsFix fix;
    fix.t = s.t;
    fix.lat = s.lat + dp.y() / (r.M + s.h);
    fix.lon = s.lon + dp.x() / ((r.N + s.h) * std::cos(s.lat));
    fix.h = s.h + dp.z();
    fix.v_l = s.v_l + noise * 0.1 * vel.normal3();
    fix.pos_std_enu = {2.12, 2.12, 4.24};
    fix.vel_std_enu = {0.1, 0.1, 0.1};
    ekf.updateGps(fix);
  }
  const auto P = ekf.currentCovariance();
  return {std::sqrt(P(8, 8)) / kDeg, nav::attitudeErrorL(ekf.state().q_lb, tr[tr.size() - 1].state.q_lb).z() / kDeg};
}

}  // namespace

TEST(HeadingObservability, GivenAStraightWhenGpsNoiseMovesTheEstimateThenOnlyTheConstrainedFilterKeepsItsHeadingSigma) {
  const sim::Scenario sc = sim::loadScenarioFromString(kStraight, "straight.yaml");
  const sim::Trajectory tr = sim::generateTruth(sc);
  nav::FilterConfig probe = sim::filterConfigOf(sc, nav::ErrorModel::kFull, sim::driveMotion(tr));
  sim::applyEstimatorOptions("ekf15_oc", probe);
  const double min_accel = probe.heading_coupling_min_accel;
  // The reference: linearised at the truth, heading is unobservable and its sigma grows with the
  // z-gyro bias sigma (0.05 deg/s, never observed here: 65 deg after 600 s).
  const StraightRun reference = runStraight(sc, tr, 0.0, 0.0, 0);
  EXPECT_GT(reference.sigma_yaw_deg, 5.0);
  // The constraint changes nothing at the truth: there the horizontal specific force is Coriolis.
  EXPECT_NEAR(runStraight(sc, tr, min_accel, 0.0, 0).sigma_yaw_deg, reference.sigma_yaw_deg, 0.01 * reference.sigma_yaw_deg);
  // When the fixes carry their white noise (10 trials), then the standard EKF's sigma ends below
  // the reference in every trial (it took heading information the data do not hold), while the
  // constrained one ends within 5 % of it (the sigma is a function of the linearisation points only).
  // Measured: 13.9-17.1 deg against 65.5 for ekf15_full, whose heading the noise turns by up to
  // 126 deg; 64.9-65.3 deg for the constrained filter, heading errors within 7 deg.
  for (std::uint32_t trial = 1; trial <= 10; ++trial) {
    const StraightRun full = runStraight(sc, tr, 0.0, 1.0, trial);
    const StraightRun oc = runStraight(sc, tr, min_accel, 1.0, trial);
    EXPECT_LT(full.sigma_yaw_deg, 0.9 * reference.sigma_yaw_deg) << "trial " << trial;
    EXPECT_NEAR(oc.sigma_yaw_deg, reference.sigma_yaw_deg, 0.05 * reference.sigma_yaw_deg) << "trial " << trial;
    std::printf("trial %u: sigma yaw reference %.2f, ekf15_full %.2f, ekf15_oc %.2f deg; error %.2f, %.2f deg\n", trial,
                reference.sigma_yaw_deg, full.sigma_yaw_deg, oc.sigma_yaw_deg, full.error_yaw_deg, oc.error_yaw_deg);
  }
}
