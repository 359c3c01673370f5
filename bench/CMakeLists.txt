# Google Benchmark figures for issue 4 (speed): the pieces of one Monte Carlo IMU epoch (sensor
# synthesis, mechanization, covariance propagation, GPS update) and a whole trial, all reported
# as items per second = IMU epochs per second on one core. Run it in a Release build:
#   ./build/bench/bench_insmc --benchmark_min_time=0.5
add_executable(bench_insmc bench_insmc.cpp)
target_link_libraries(bench_insmc PRIVATE sim nav benchmark::benchmark)
target_compile_options(bench_insmc PRIVATE ${INSMC_WARNINGS})
target_compile_definitions(bench_insmc PRIVATE INSMC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# The whole-trial benchmark through the harness (mc::runTrial) once the mc library exists.
if(TARGET mc)
  target_link_libraries(bench_insmc PRIVATE mc)
  target_compile_definitions(bench_insmc PRIVATE INSMC_HAVE_MC=1)
endif()
# insmc replay (issue 6): IMU epochs per second with the solution CSV written at every epoch.
if(TARGET replay)
  add_executable(bench_replay bench_replay.cpp)
  target_link_libraries(bench_replay PRIVATE replay benchmark::benchmark)
  target_compile_options(bench_replay PRIVATE ${INSMC_WARNINGS})
  target_compile_definitions(bench_replay PRIVATE INSMC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()
