# The insmc command line and its result writers (library insmc_app, shared with the tests).
add_library(insmc_app STATIC
  results_io.cpp
  progress.cpp
  run_cmd.cpp
)
target_include_directories(insmc_app PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(insmc_app PUBLIC mc sim analysis nav nlohmann_json::nlohmann_json CLI11::CLI11)
target_compile_definitions(insmc_app PRIVATE INSMC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_compile_options(insmc_app PRIVATE ${INSMC_WARNINGS})

add_executable(insmc insmc.cpp)
target_link_libraries(insmc PRIVATE insmc_app CLI11::CLI11)
target_compile_options(insmc PRIVATE ${INSMC_WARNINGS})
# build/insmc, where scripts/demo and the README call it.
set_target_properties(insmc PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
