# The Monte Carlo engine: trials (sensors -> alignment -> estimators), their statistics and results.
add_library(mc STATIC
  trial.cpp
  montecarlo.cpp
  cluster.cpp
)
target_include_directories(mc PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(mc PUBLIC sim analysis nav Boost::headers OpenMP::OpenMP_CXX)
target_compile_options(mc PRIVATE ${INSMC_WARNINGS})
# -DINSMC_WITH_MPI=ON adds the MPI flavour of mc/cluster.cpp as object files, which build/insmc-mpi
# links ahead of libmc.a: its objects then define every Cluster symbol, so the linker never takes
# the single-process cluster.o out of the archive. Everything else is the same compiled code as in
# build/insmc, which the MPI tests compare against. The default build has no MPI at all.
if(INSMC_WITH_MPI)
  add_library(mc_cluster_mpi OBJECT cluster.cpp)
  target_include_directories(mc_cluster_mpi PUBLIC ${PROJECT_SOURCE_DIR})
  target_link_libraries(mc_cluster_mpi PUBLIC MPI::MPI_CXX)
  target_compile_definitions(mc_cluster_mpi PRIVATE INSMC_WITH_MPI=1)
  target_compile_options(mc_cluster_mpi PRIVATE ${INSMC_WARNINGS})
endif()
