// The CI gate has power (scenarios/gates/ci.yaml, study/gate.hpp): run exactly as scripts/test runs it,
// its urban_ekf15 check fails for each filter fault a tuner can make by 10-40 % (white Q x1.4 and
// x0.8, R x1.1, bias Q x0.8) and for the 0.16 deg/s gyro bias of urban_outages_mpu6050 with today's
// filter, while the matched filter passes its absolute assertions on at least 9 of 10 seeds.
//
// The faults are scenario keys set on the check (as a user's mistuned file would); the check keeps
// the committed baseline (results/baselines/ci_urban_ekf15.json), made from the matched filter at
// the same seed and trials. The seeds test drops the baseline, which pairs only with its own seed.
// Each fault names the assertion family that must catch it, from what each statistic can see.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "study/gate.hpp"
#include "study/run.hpp"
#include "tests/study/test_files.hpp"

namespace {

namespace fs = std::filesystem;

study::GateSpec ciCheck(const std::string& name) {
  study::GateSpec spec = study::loadGates(study::sourceDir() / "scenarios" / "gates" / "ci.yaml");
  std::vector<study::GateCheck> keep;
  for (const study::GateCheck& c : spec.checks)
    if (c.name == name) keep.push_back(c);
  spec.checks = keep;
  return spec;
}

void set(study::GateCheck& c, const std::string& key, double value) {
  study::KeyOverride o;
  o.key = key;
  o.paths = {key};
  o.value = YAML::Node(value);
  o.file = "test_gate_power.cpp";
  o.line = 1;
  c.overrides.push_back(o);
}

std::vector<std::string> failed(const study::GateOutput& out) {
  std::vector<std::string> f;
  for (const auto& r : out.results)
    if (!r.pass) f.push_back(r.assertion);
  return f;
}

bool anyStartsWith(const std::vector<std::string>& v, const std::string& prefix) {
  for (const auto& s : v)
    if (s.rfind(prefix, 0) == 0) return true;
  return false;
}

struct Fault {
  std::string name;
  std::vector<std::pair<std::string, double>> keys;
  std::string caught_by;  // prefix of an assertion that must fail
};

TEST(GatePower, GivenTheCiGate_WhenTheFilterIsMistunedOrTheGyroBiasIsTheProfiles_ThenTheGateFails) {
  const std::vector<Fault> faults = {
      // White Q moves the NEES by only 3-4 % here (GPS bounds the error): the paired baseline sees it.
      {"white Q x1.4", {{"filter.q_scale_attitude", 1.4}, {"filter.q_scale_velocity", 1.4}}, "no change of trial_mean.all.state"},
      {"white Q x0.8", {{"filter.q_scale_attitude", 0.8}, {"filter.q_scale_velocity", 0.8}}, "no change of trial_mean.all.state"},
      // R moves the NIS by its own factor: outside the absolute 2 % tolerance.
      {"R x1.1", {{"filter.r_scale_position", 1.1}, {"filter.r_scale_velocity", 1.1}}, "trial-mean NIS / dof, all"},
      // Too little bias Q is optimistic where the biases matter: in and after the 60 s outage.
      {"bias Q x0.8", {{"filter.q_scale_gyro", 0.8}, {"filter.q_scale_accel", 0.8}}, "trial-mean NEES(state) / dof, outage2"},
      // The profile's 0.16 deg/s with the matched filter: the second-order excess after the outage.
      {"gyro bias 0.16 deg/s", {{"imu.gyro_gm_sigma_dps", 0.16}}, "trial-mean NEES(state) / dof, after2"},
  };
  const fs::path d = testfiles::freshDir("gate_power_faults");
  study::GateOptions opt;
  opt.threads = 2;
  for (const Fault& f : faults) {
    // Given the CI check with the fault
    study::GateSpec spec = ciCheck("urban_ekf15");
    for (const auto& [k, v] : f.keys) set(spec.checks[0], k, v);
    // When it runs
    const study::GateOutput out = study::runGates(spec, opt, d / "out");
    // Then it fails, and the statistic that sees this fault is among the failures
    const std::vector<std::string> fails = failed(out);
    EXPECT_FALSE(out.passed) << f.name << "\n" << out.table;
    EXPECT_TRUE(anyStartsWith(fails, f.caught_by)) << f.name << ": expected a failure of '" << f.caught_by << "'\n" << out.table;
  }
}

TEST(GatePower, GivenTheMatchedFilter_WhenTheCiCheckRunsOnTenSeeds_ThenItPassesOnAtLeastNine) {
  // Given the CI check without its seed-bound baseline
  const fs::path d = testfiles::freshDir("gate_power_seeds");
  study::GateOptions opt;
  opt.threads = 2;
  int passed = 0;
  std::string tables;
  for (std::uint64_t seed = 1; seed <= 10; ++seed) {
    study::GateSpec spec = ciCheck("urban_ekf15");
    spec.checks[0].baseline.reset();
    spec.checks[0].seed = seed;
    // When it runs on that seed
    const study::GateOutput out = study::runGates(spec, opt, d / "out");
    passed += out.passed ? 1 : 0;
    if (!out.passed) tables += "seed " + std::to_string(seed) + ":\n" + out.table;
  }
  // Then the family level (5 % per check) allows about one seed in twenty to fail; 9 of 10 is the bar
  EXPECT_GE(passed, 9) << tables;
}

}  // namespace
