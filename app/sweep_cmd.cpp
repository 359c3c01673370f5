// insmc sweep: the Monte Carlo of every point of a sweep file, one row per point (study/sweep.hpp).
#include <cstdio>
#include <iostream>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>

#include "app/commands.hpp"
#include "study/files.hpp"
#include "study/result_dir.hpp"
#include "study/sweep.hpp"
#include "mc/cluster.hpp"

namespace app {

using namespace study;

CommandAction addSweepCommand(CLI::App& root) {
  struct Options {
    std::string file;
    int threads = 1;
    std::optional<std::string> out;
    std::optional<int> point;
    bool report = false;
  };
  auto o = std::make_shared<Options>();
  CLI::App* sw = root.add_subcommand("sweep", "Run a filter-tuning sweep (scenarios/sweeps/*.yaml): every point on the same "
                                              "seeds; writes sweep.csv, sweep.json and the recommended tuning");
  sw->add_option("sweep", o->file, "Sweep YAML file")->required()->check(CLI::ExistingFile);
  sw->add_option("--threads", o->threads, "OpenMP threads for the trials of each point [count]; results do not depend on it")
      ->default_val(1)
      ->check(CLI::PositiveNumber);
  sw->add_option("--out", o->out, "Output directory (default: results/<sweep name>/)");
  sw->add_option("--point", o->point, "Evaluate only point I [0-based] and print its row as JSON (no files)")
      ->check(CLI::NonNegativeNumber);
  sw->add_flag("--report", o->report, "Also write report.html (analysis/report/sweep_report.py: heatmaps or line plots)");
  return [sw, o]() -> int {
    if (!*sw) return -1;
    const SweepSpec spec = loadSweep(o->file);
    if (o->point) {
      if (!mc::Cluster::world().isRoot()) return 0;  // one point is one process's work
      if (*o->point >= static_cast<int>(spec.points.size()))
        throw std::runtime_error("--point " + std::to_string(*o->point) + ": the sweep has " +
                                 std::to_string(spec.points.size()) + " points");
      std::cout << rowJson(spec, evaluatePoint(spec, *o->point, o->threads)).dump(2) << "\n";
      return 0;
    }
    const std::filesystem::path dir = o->out ? std::filesystem::path(*o->out) : std::filesystem::path("results") / spec.name;
    // Rank 0 writes, so it alone locks the directory and clears the previous sweep, before the
    // points run; the lock lasts through the report.
    std::optional<ResultDir> rd;
    if (mc::Cluster::world().isRoot()) {
      rd.emplace(dir, "sweep.json", std::vector<std::string>{"report.html"});
      rd->clean();
    }
    const std::vector<SweepRow> rows = runSweepPoints(spec, o->threads, [&](const SweepRow& row, std::size_t done) {
      std::fprintf(stderr, "sweep %s: point %zu/%zu done (%.1f s)\n", spec.name.c_str(), done, spec.points.size(),
                   row.wall_s);
    });
    if (!mc::Cluster::world().isRoot()) return 0;  // MPI worker: its rows went to rank 0
    const SweepOutput out = writeSweep(spec, rows, *rd);
    std::cout << out.report;
    if (o->report) {
      const std::string error = runReportScript(reportPython(), "sweep_report.py", {dir.string()});
      if (!error.empty()) throw std::runtime_error("--report: " + error + "; sweep.csv and sweep.json are complete");
      std::cout << "report: " << (dir / "report.html").string() << "\n";
    }
    return 0;
  };
}

}  // namespace app
