// insmc run and insmc trial: the Monte Carlo of a scenario, and one of its trials alone.
#include <unistd.h>

#include <cstdio>
#include <iostream>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>

#include "app/commands.hpp"
#include "app/progress.hpp"
#include "study/run.hpp"
#include "mc/cluster.hpp"

namespace app {

using namespace study;

namespace {

// Builds report.html from the results in out_dir (analysis/report/report.py), while the run still
// holds the directory (RunOutput::result_dir; the previous run's report went with its results).
// Throws std::runtime_error if the script fails; the results it reads are complete either way.
void runReport(const std::filesystem::path& out_dir) {
  const std::string error = runReportScript(reportPython(), "report.py", {out_dir.string()});
  if (!error.empty())
    throw std::runtime_error("--report: " + error + "; the results in " + out_dir.string() +
                             " are complete, only the report is missing");
}

}  // namespace

CommandAction addRunCommand(CLI::App& root) {
  struct Options {
    RunConfig rc;
    std::string scenario;
    std::optional<int> trials;
    std::optional<std::uint64_t> seed;
    std::optional<std::string> out_dir;
    bool report = false;
  };
  auto o = std::make_shared<Options>();
  CLI::App* run = root.add_subcommand("run", "Run the scenario's Monte Carlo trials and write summary.json, epochs.csv "
                                             "and trials.csv (see results/README.md)");
  run->add_option("scenario", o->scenario, "Scenario YAML file (scenarios/*.yaml)")->required()->check(CLI::ExistingFile);
  run->add_option("--trials", o->trials, "Number of Monte Carlo trials [count] (default: the scenario's trials)")
      ->check(CLI::PositiveNumber);
  run->add_option("--threads", o->rc.threads, "OpenMP threads [count]; results do not depend on it")
      ->default_val(1)
      ->check(CLI::PositiveNumber);
  run->add_option("--seed", o->seed, "Random seed [integer] (default: the scenario's seed); trial k uses streams "
                                     "keyed by (seed, k)");
  run->add_option("--out", o->out_dir, "Output directory (default: results/<scenario name>/)");
  run->add_option("--decimation", o->rc.decimation,
                  "Covariance decimation [IMU samples]: propagate P every N samples (default: the scenario's "
                  "filter.covariance_decimation)")
      ->check(CLI::NonNegativeNumber);
  run->add_flag("--report", o->report,
                "Afterwards build <out dir>/report.html and its PNGs from the result files "
                "(/usr/bin/python3 analysis/report/report.py; exit 1 if that fails, the results stay)");
  return [run, o]() -> int {
    if (!*run) return -1;
    RunConfig rc = o->rc;
    rc.scenario = o->scenario;
    rc.trials = o->trials;
    rc.seed = o->seed;
    if (o->out_dir) rc.out_dir = *o->out_dir;
    // The clock includes loading and the truth, so the rate and time left are conservative.
    // Only rank 0 of an MPI run reports; the others would repeat it.
    const bool is_root = mc::Cluster::world().isRoot();
    Progress progress(0, is_root && isatty(fileno(stderr)) != 0);
    const RunOutput out = runScenario(rc, [&](int done, int total) { progress.update(done, total); });
    if (!is_root) return 0;
    progress.finish();
    std::cout << out.report;
    if (o->report) {
      runReport(out.out_dir);
      std::cout << "report: " << (out.out_dir / "report.html").string() << "\n";
    }
    // Results with warnings are complete but not clean: say so on stderr and in the exit code.
    for (const RunWarning& w : out.warnings) std::cerr << "insmc run: warning [" << w.code << "]: " << w.message << "\n";
    return out.warnings.empty() ? 0 : kExitWarnings;
  };
}

CommandAction addTrialCommand(CLI::App& root) {
  struct Options {
    std::string scenario;
    int trial = 0;
    std::optional<std::string> out;
    std::optional<std::uint64_t> seed;
    int decimation = 0;
  };
  auto o = std::make_shared<Options>();
  CLI::App* tr = root.add_subcommand("trial", "Run one trial alone at every IMU epoch and write its CSV (the same data "
                                              "as trial K inside `run` with the same seed)");
  tr->add_option("scenario", o->scenario, "Scenario YAML file")->required()->check(CLI::ExistingFile);
  tr->add_option("--trial", o->trial, "Trial index K [0-based]")->required()->check(CLI::NonNegativeNumber);
  tr->add_option("--out", o->out, "Output CSV file (default: results/<scenario name>/trial_<K>.csv)");
  tr->add_option("--seed", o->seed, "Random seed [integer] (default: the scenario's seed)");
  tr->add_option("--decimation", o->decimation, "Covariance decimation [IMU samples], as for run")
      ->check(CLI::NonNegativeNumber);
  return [tr, o]() -> int {
    if (!*tr) return -1;
    const sim::Scenario sc = loadWithOverrides(o->scenario, std::nullopt, o->seed);
    const std::filesystem::path file =
        o->out ? std::filesystem::path(*o->out)
               : std::filesystem::path("results") / sc.name / ("trial_" + std::to_string(o->trial) + ".csv");
    const std::size_t rows = runSingleTrial(sc, static_cast<std::uint32_t>(o->trial), o->decimation, file);
    std::cout << sc.name << ": trial " << o->trial << " (seed " << sc.seed << "), " << rows << " rows -> "
              << file.string() << "\n";
    return 0;
  };
}

}  // namespace app
