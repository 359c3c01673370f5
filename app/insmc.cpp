// insmc: the command line of the Monte Carlo harness. Every subcommand lives in its own file and
// registers itself here (app/commands.hpp); `insmc --help` lists them.
// Exit codes: 0 success, 1 error, 2 scenario or config file error (FILE:LINE: ...), 3 a check failed,
// 4 complete results that carry warnings (app/commands.hpp).
#include <malloc.h>

#include <exception>
#include <iostream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "app/commands.hpp"
#include "mc/cluster.hpp"
#include "sim/scenario_io.hpp"

namespace {

// In an MPI run an error on any rank ends every rank (MPI_Abort), so no rank waits forever for a
// message that will not come; the result files are only renamed into place once complete, so
// none is left looking finished. Only rank 0 prints, unless the error is a worker's own.
int fail(const mc::Cluster& cluster, int code, const std::string& message) {
  if (cluster.distributed()) {
    std::cerr << "insmc (rank " << cluster.rank() << " of " << cluster.size() << "): " << message << std::endl;
    cluster.abort(code);
  }
  std::cerr << message << "\n";
  return code;
}

}  // namespace

int main(int argc, char** argv) {
  // Each trial allocates and frees its per-estimator record buffers (about 0.5 MB each). glibc's
  // default thresholds hand some of them back to the kernel and page-fault them in again on the
  // next trial (half the Monte Carlo's system time); a batch program keeps its heap instead.
  mallopt(M_MMAP_THRESHOLD, 64 << 20);
  mallopt(M_TRIM_THRESHOLD, 256 << 20);
  const mc::ClusterSession session(argc, argv);
  const mc::Cluster& cluster = mc::Cluster::world();
  CLI::App cli{"insmc: Monte Carlo simulation of a loosely coupled MEMS INS/GPS EKF.\n"
               "Exit codes: 0 ok, 1 error, 2 scenario or config file error, 3 a check failed, 4 complete results with warnings (see summary.json)."};
  cli.require_subcommand(1);

  // An action returns -1 when its subcommand was not the one chosen.
  std::vector<app::CommandAction> commands;
  commands.push_back(app::addRunCommand(cli));
  commands.push_back(app::addTrialCommand(cli));
  commands.push_back(app::addAllanCommand(cli));
  commands.push_back(app::addSweepCommand(cli));
  commands.push_back(app::addGateCommand(cli));
  commands.push_back(app::addReplayCommand(cli));
  commands.push_back(app::addExportCommand(cli));

  try {
    cli.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return cli.exit(e);
  }

  // Commands that split their work over MPI ranks; the others write files and must run once.
  if (cluster.distributed()) {
    const std::string chosen = cli.get_subcommands().empty() ? "" : cli.get_subcommands().front()->get_name();
    if (chosen != "run" && chosen != "sweep")
      return fail(cluster, 1, "insmc " + chosen + " runs in one process; start it without mpirun (only run and sweep use MPI ranks)");
  }

  try {
    for (const auto& action : commands) {
      const int rc = action();
      if (rc >= 0) return rc;
    }
  } catch (const sim::ScenarioError& e) {
    return fail(cluster, 2, e.what());
  } catch (const std::exception& e) {
    return fail(cluster, 1, std::string("insmc: ") + e.what());
  }
  return 0;
}
