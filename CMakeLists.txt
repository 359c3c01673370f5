cmake_minimum_required(VERSION 3.25)
project(insmc VERSION 0.1 LANGUAGES CXX)

# A Release build is the default: the Monte Carlo and the replay are numerically heavy.
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
# -O3 but never -march=native: results must be bit-identical on every x86-64 machine CI lands on.
set(CMAKE_CXX_FLAGS_RELEASE "-O3 -DNDEBUG")
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")

set(INSMC_WARNINGS -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(SUNDIALS REQUIRED)
find_package(OpenMP REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(Random123 REQUIRED)
find_package(Boost 1.74 REQUIRED)
find_package(GTest REQUIRED)
find_package(benchmark REQUIRED)

enable_testing()

# INSMC_BUILD_SIM=OFF builds the flight code and its tests alone (Eigen is then the only need).
option(INSMC_BUILD_SIM "Build the simulation, analysis and the insmc command" ON)
# INSMC_WITH_MPI=ON adds build/insmc-mpi: `mpirun -np R build/insmc-mpi run|sweep` spreads the work over ranks.
option(INSMC_WITH_MPI "Build insmc with MPI (OpenMPI) to spread trials and sweep points over ranks" OFF)
if(INSMC_WITH_MPI)
  find_package(MPI REQUIRED COMPONENTS CXX)
endif()

add_subdirectory(nav)
if(INSMC_BUILD_SIM)
  add_subdirectory(sim)
endif()
if(INSMC_BUILD_SIM AND EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/analysis/CMakeLists.txt")
  add_subdirectory(analysis)
endif()
if(INSMC_BUILD_SIM)
  add_subdirectory(mc)
endif()
if(INSMC_BUILD_SIM AND EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/replay/CMakeLists.txt")
  add_subdirectory(replay)  # insmc replay: recorded logs through the flight code (issue 6)
endif()
if(INSMC_BUILD_SIM)
  add_subdirectory(study)  # runs, sweeps, gates, Allan studies and their result files
  add_subdirectory(app)    # the insmc command line
endif()
if(INSMC_BUILD_SIM)
  add_subdirectory(bench)  # Google Benchmark: bench_insmc (issue 4, speed)
endif()
add_subdirectory(tests)
