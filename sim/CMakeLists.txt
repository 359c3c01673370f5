# Simulation: scenario files, truth trajectory (CVODE) and sensor models.
add_library(sim STATIC
  scenario_io.cpp
  imu_profiles.cpp
  truth.cpp
  truth_profile.cpp
  vehicle_motion.cpp
  imu_model.cpp
  effective_error.cpp
  filter_setup.cpp
  gps_model.cpp
  odometer_model.cpp
)
target_include_directories(sim PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(sim PUBLIC nav Eigen3::Eigen SUNDIALS::cvode_shared Random123::Random123)
target_link_libraries(sim PUBLIC yaml-cpp)  # scenario_io.hpp exposes YAML::Node
target_link_libraries(sim PRIVATE Boost::headers)  # chi-square gates (filter_setup.cpp)
target_compile_options(sim PRIVATE ${INSMC_WARNINGS})
