# What is built from many runs: a Monte Carlo run and its result files, a replay of recorded logs,
# sweeps, gates, the Allan study of a static log; result directories with their provenance (library study, used by app/).
add_library(study STATIC
  files.cpp
  result_dir.cpp
  run_files.cpp
  run.cpp
  sweep.cpp
  gate.cpp
  allan.cpp
  replay_run.cpp
  export.cpp
)
target_include_directories(study PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(study PUBLIC mc replay sim analysis nav nlohmann_json::nlohmann_json)
target_compile_definitions(study PRIVATE INSMC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_compile_options(study PRIVATE ${INSMC_WARNINGS})
