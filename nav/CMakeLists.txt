# The flight code: Eigen only, no exceptions or heap in the step functions, no I/O.
set(NAV_SOURCES
  mechanization.cpp
  error_model.cpp
  ekf.cpp
  gps_update.cpp
  nhc.cpp
  odometer.cpp
  zupt.cpp
  alignment.cpp
  covariance_health.cpp
  invariant_error.cpp
  yaw_bank.cpp
)
add_library(nav STATIC ${NAV_SOURCES})
target_include_directories(nav PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(nav PUBLIC Eigen3::Eigen)
target_compile_options(nav PRIVATE ${INSMC_WARNINGS})

# The flight-check build: the same sources with exceptions disabled (they must never throw or
# catch) and Eigen's run-time heap check compiled in (EIGEN_RUNTIME_NO_MALLOC, with assertions on
# so that a forbidden allocation aborts). tests/nav/test_flight_rules.cpp runs it.
add_library(nav_flightcheck STATIC ${NAV_SOURCES})
target_include_directories(nav_flightcheck PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(nav_flightcheck PUBLIC Eigen3::Eigen)
target_compile_definitions(nav_flightcheck PUBLIC EIGEN_RUNTIME_NO_MALLOC)
target_compile_options(nav_flightcheck PUBLIC -UNDEBUG PRIVATE ${INSMC_WARNINGS} -fno-exceptions)
