// A wrong mounting misalignment shows in the non-holonomic constraint's NIS (issue 16). Given the
// car of urban_outages_nhc (its IMU 2 deg yawed against the car, random slip and roughness), when
// ekf15_nhc is told the mounting, then no trial's mean NHC NIS over its moving epochs exceeds the
// one-sided 99.9 % chi-square bound for its degrees of freedom beyond the false alarms a 0.1 % test
// allows (binomial, 99.9 % upper bound on 20 trials: 1); and when it is told a yaw 3 deg off
// (0.6 m/s of apparent lateral velocity at 12 m/s, which a straight at constant speed cannot tell
// from a heading error, but every acceleration and turn can), every trial exceeds it.
#include <gtest/gtest.h>

#include <boost/math/distributions/chi_squared.hpp>

#include <cstdlib>
#include <numbers>
#include <string>

#include "mc/trial.hpp"
#include "sim/scenario_io.hpp"
#include "sim/truth.hpp"

namespace {

// The library's urban_outages_nhc (IMU 1 deg pitched, 2 deg yawed in the car), its first 20 trials,
// with ekf15_nhc told the mounting yaw `told_yaw_deg`.
sim::Scenario scenario(double told_yaw_deg) {
  const char* dir = std::getenv("INSMC_SOURCE_DIR");
  sim::Scenario sc = sim::loadScenario(std::string(dir ? dir : ".") + "/scenarios/urban_outages_nhc.yaml");
  sc.trials = 20;
  sc.filter.estimators = {"ekf15_nhc"};
  const double deg = std::numbers::pi / 180.0;
  sc.filter.nhc.mounting_rpy = Eigen::Vector3d(0.0, 1.0 * deg, told_yaw_deg * deg);
  return sc;
}

// Per trial: is its mean NHC NIS over the epochs above 5 m/s beyond the 99.9 % bound?
std::vector<bool> alarms(const sim::Scenario& sc) {
  const sim::Trajectory truth = sim::generateTruth(sc);
  const auto specs = mc::estimatorsOf(sc);
  std::vector<bool> out;
  for (std::uint32_t k = 0; k < static_cast<std::uint32_t>(sc.trials); ++k) {
    double sum = 0.0;
    int dof = 0;
    mc::runTrial(sc, truth, specs, k, {}, [&](const mc::TrialEpoch& ep) {
      if (ep.nhc_dof > 0 && ep.truth.v_l.norm() > 5.0) {
        sum += ep.nhc_nis;
        dof += ep.nhc_dof;
      }
    });
    EXPECT_GT(dof, 100) << "trial " << k;
    const double bound = boost::math::quantile(boost::math::chi_squared(dof), 0.999);
    out.push_back(sum > bound);
  }
  return out;
}

}  // namespace

TEST(NhcMounting, GivenTheMountingTheFilterIsTold_ThenTheNisStaysWithinItsBound) {
  const std::vector<bool> a = alarms(scenario(2.0));
  EXPECT_LE(std::count(a.begin(), a.end(), true), 1);
}

TEST(NhcMounting, GivenThreeDegreesOfUnmodelledYaw_ThenEveryTrialsNisExceedsItsBound) {
  const std::vector<bool> a = alarms(scenario(-1.0));
  EXPECT_EQ(std::count(a.begin(), a.end(), true), static_cast<long>(a.size()));
}
