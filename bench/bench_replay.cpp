// Google Benchmark figures for `insmc replay` (issue 6): the whole replay of
// ../shared/data/walk_0827 (scenarios/replay/walk_0827.yaml) with the solution written at every IMU
// epoch, as items per second = IMU epochs per second on one core, including reading and parsing
// both logs. Two sinks: a file on disk (the real case) and a sink that discards the text (the CSV is
// still formatted, so the difference is the cost of the file system alone).
//   ./build/bench/bench_replay --benchmark_min_time=2
#include <benchmark/benchmark.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

#include "replay/replay.hpp"

namespace {

std::string sourceDir() {
  if (const char* s = std::getenv("INSMC_SOURCE_DIR")) return s;
  return INSMC_SOURCE_DIR;
}

const replay::ReplayConfig* walkConfig(benchmark::State& state) {
  static const std::string file = sourceDir() + "/scenarios/replay/walk_0827.yaml";
  static const bool have = std::filesystem::exists(sourceDir() + "/../shared/data/walk_0827");
  if (!have) {
    state.SkipWithError("../shared/data/walk_0827 is not beside the checkout");
    return nullptr;
  }
  static const replay::ReplayConfig cfg = replay::loadReplayConfig(file);
  return &cfg;
}

void BM_ReplayWalkToFile(benchmark::State& state) {
  const replay::ReplayConfig* cfg = walkConfig(state);
  if (!cfg) return;
  const std::string path = (std::filesystem::temp_directory_path() / "bench_replay_solution.csv").string();
  std::size_t epochs = 0, bytes = 0;
  for (auto _ : state) {
    std::FILE* f = std::fopen(path.c_str(), "wb");
    const replay::ReplayResult r = replay::runReplay(*cfg, {}, [&](std::string_view s) {
      bytes += std::fwrite(s.data(), 1, s.size(), f);
    });
    std::fclose(f);
    epochs += r.imu_epochs;
  }
  std::filesystem::remove(path);
  state.SetItemsProcessed(static_cast<std::int64_t>(epochs));
  state.SetBytesProcessed(static_cast<std::int64_t>(bytes));
}
BENCHMARK(BM_ReplayWalkToFile)->Unit(benchmark::kMillisecond);

void BM_ReplayWalkToNull(benchmark::State& state) {
  const replay::ReplayConfig* cfg = walkConfig(state);
  if (!cfg) return;
  std::size_t epochs = 0, bytes = 0;
  for (auto _ : state) {
    const replay::ReplayResult r = replay::runReplay(*cfg, {}, [&](std::string_view s) {
      bytes += s.size();
      benchmark::DoNotOptimize(s.data());
    });
    epochs += r.imu_epochs;
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(epochs));
  state.SetBytesProcessed(static_cast<std::int64_t>(bytes));
}
BENCHMARK(BM_ReplayWalkToNull)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
