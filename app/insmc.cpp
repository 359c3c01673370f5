// insmc: the command line of the Monte Carlo harness.
//   insmc run SCENARIO.yaml   N seeded trials -> results/<name>/{summary.json, epochs.csv, trials.csv}
//   insmc trial SCENARIO.yaml --trial K   one trial at every IMU epoch -> results/<name>/trial_<K>.csv
// Exit codes: 0 success, 2 scenario file error (message FILE:LINE: ...), 1 any other error.
#include <unistd.h>

#include <cstdio>
#include <exception>
#include <iostream>
#include <optional>
#include <string>

#include <CLI/CLI.hpp>

#include "app/progress.hpp"
#include "app/results_io.hpp"
#include "sim/scenario_io.hpp"

int main(int argc, char** argv) {
  CLI::App cli{"insmc: Monte Carlo simulation of a loosely coupled MEMS INS/GPS EKF.\n"
               "Exit codes: 0 ok, 1 error, 2 scenario file error."};
  cli.require_subcommand(1);

  app::RunConfig rc;
  std::optional<int> trials;
  std::optional<std::uint64_t> seed;
  std::optional<std::string> out_dir;
  CLI::App* run = cli.add_subcommand("run", "Run the scenario's Monte Carlo trials and write summary.json, epochs.csv "
                                            "and trials.csv (see results/README.md)");
  std::string run_scenario;
  run->add_option("scenario", run_scenario, "Scenario YAML file (scenarios/*.yaml)")->required()->check(CLI::ExistingFile);
  run->add_option("--trials", trials, "Number of Monte Carlo trials [count] (default: the scenario's trials)")
      ->check(CLI::PositiveNumber);
  run->add_option("--threads", rc.threads, "OpenMP threads [count]; results do not depend on it")
      ->default_val(1)
      ->check(CLI::PositiveNumber);
  run->add_option("--seed", seed, "Random seed [integer] (default: the scenario's seed); trial k uses streams "
                                  "keyed by (seed, k)");
  run->add_option("--out", out_dir, "Output directory (default: results/<scenario name>/)");
  run->add_option("--decimation", rc.decimation,
                  "Covariance decimation [IMU samples]: propagate P every N samples (default: the scenario's "
                  "filter.covariance_decimation)")
      ->check(CLI::NonNegativeNumber);

  CLI::App* tr = cli.add_subcommand("trial", "Run one trial alone at every IMU epoch and write its CSV (the same data "
                                             "as trial K inside `run` with the same seed)");
  std::string tr_scenario;
  int trial_k = 0;
  std::optional<std::string> tr_out;
  std::optional<std::uint64_t> tr_seed;
  int tr_decimation = 0;
  tr->add_option("scenario", tr_scenario, "Scenario YAML file")->required()->check(CLI::ExistingFile);
  tr->add_option("--trial", trial_k, "Trial index K [0-based]")->required()->check(CLI::NonNegativeNumber);
  tr->add_option("--out", tr_out, "Output CSV file (default: results/<scenario name>/trial_<K>.csv)");
  tr->add_option("--seed", tr_seed, "Random seed [integer] (default: the scenario's seed)");
  tr->add_option("--decimation", tr_decimation, "Covariance decimation [IMU samples], as for run")
      ->check(CLI::NonNegativeNumber);

  try {
    cli.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return cli.exit(e);
  }

  try {
    if (*run) {
      rc.scenario = run_scenario;
      rc.trials = trials;
      rc.seed = seed;
      if (out_dir) rc.out_dir = *out_dir;
      // The clock includes loading and the truth, so the rate and time left are conservative.
      app::Progress progress(0, isatty(fileno(stderr)) != 0);
      const app::RunOutput out = app::runScenario(rc, [&](int done, int total) { progress.update(done, total); });
      progress.finish();
      std::cout << out.report;
    } else if (*tr) {
      const sim::Scenario sc = app::loadWithOverrides(tr_scenario, std::nullopt, tr_seed);
      const std::filesystem::path file =
          tr_out ? std::filesystem::path(*tr_out)
                 : std::filesystem::path("results") / sc.name / ("trial_" + std::to_string(trial_k) + ".csv");
      const std::size_t rows = app::runSingleTrial(sc, static_cast<std::uint32_t>(trial_k), tr_decimation, file);
      std::cout << sc.name << ": trial " << trial_k << " (seed " << sc.seed << "), " << rows << " rows -> "
                << file.string() << "\n";
    }
  } catch (const sim::ScenarioError& e) {
    std::cerr << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "insmc: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
