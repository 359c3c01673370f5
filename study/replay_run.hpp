// A replay of recorded logs as one function the command line and the tests share (`insmc replay`):
// the replay engine (replay/replay.hpp) into a locked result directory (study/result_dir.hpp),
// OUT/solution.csv (every output epoch, units in the column names) and OUT/summary.json
// (provenance, the time base, log problems, speed, warnings and, with a reference, the error
// statistics and the outage table in the Monte Carlo's form), both atomic, summary.json last.
//
// Nothing silent: every log problem (by kind, with the first lines), every non-finite solution
// row and reference epoch becomes a RunWarning (printed, in summary.json, exit 4 from the command).
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "replay/replay.hpp"
#include "study/run_files.hpp"

namespace study {

struct ReplayOutput {
  std::filesystem::path out_dir;
  nlohmann::json summary;
  std::string report;  // the text for stdout
  std::vector<RunWarning> warnings;
};

// Loads the config (sim::ScenarioError for a bad file), locks and cleans the result directory
// (default results/replay/<config name>/), replays and writes both files.
ReplayOutput runReplayStudy(const std::filesystem::path& config_file, const replay::ReplayOptions& options,
                            const std::optional<std::filesystem::path>& out_dir);

}  // namespace study
