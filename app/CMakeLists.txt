# The insmc command line: one thin file per subcommand (options, progress, exit codes) over study/.
add_library(insmc_app STATIC
  allan_cmd.cpp
  progress.cpp
  run_cmd.cpp
  sweep_cmd.cpp
  gate_cmd.cpp
  replay_cmd.cpp
  export_cmd.cpp
)
target_include_directories(insmc_app PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(insmc_app PUBLIC study CLI11::CLI11)
target_compile_options(insmc_app PRIVATE ${INSMC_WARNINGS})

add_executable(insmc insmc.cpp)
target_link_libraries(insmc PRIVATE insmc_app CLI11::CLI11)
target_compile_options(insmc PRIVATE ${INSMC_WARNINGS})
# build/insmc, where scripts/demo and the README call it.
set_target_properties(insmc PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})

# -DINSMC_WITH_MPI=ON: build/insmc-mpi, the same command with trials and sweep points spread over
# MPI ranks (`mpirun -np R build/insmc-mpi run ...`); build/insmc stays MPI-free.
if(INSMC_WITH_MPI)
  add_executable(insmc-mpi insmc.cpp)
  target_link_libraries(insmc-mpi PRIVATE mc_cluster_mpi insmc_app CLI11::CLI11 MPI::MPI_CXX)
  target_compile_options(insmc-mpi PRIVATE ${INSMC_WARNINGS})
  set_target_properties(insmc-mpi PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
endif()
