include(GoogleTest)

# insmc_test(NAME source... LIBS lib...): one GoogleTest executable registered with ctest.
function(insmc_test name)
  cmake_parse_arguments(T "" "" "LIBS" ${ARGN})
  if(NOT INSMC_BUILD_SIM)
    foreach(lib IN LISTS T_LIBS)
      if(NOT lib STREQUAL "nav" AND NOT lib STREQUAL "nav_flightcheck")
        return()  # a simulation test, not part of a flight-code-only build
      endif()
    endforeach()
  endif()
  add_executable(${name} ${T_UNPARSED_ARGUMENTS})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main)
  target_compile_options(${name} PRIVATE ${INSMC_WARNINGS})
  gtest_discover_tests(${name} WORKING_DIRECTORY ${PROJECT_SOURCE_DIR} DISCOVERY_TIMEOUT 60
                       PROPERTIES ENVIRONMENT "INSMC_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
endfunction()

insmc_test(test_earth nav/test_earth.cpp LIBS nav)
insmc_test(test_truth sim/test_truth.cpp LIBS sim nav)
insmc_test(test_mechanization nav/test_mechanization.cpp LIBS nav)
insmc_test(test_error_model nav/test_error_model.cpp LIBS nav)
insmc_test(test_scenario_io sim/test_scenario_io.cpp LIBS sim nav)
insmc_test(test_ekf nav/test_ekf.cpp LIBS nav)
insmc_test(test_flight_rules nav/test_flight_rules.cpp LIBS nav_flightcheck)
insmc_test(test_sensors sim/test_sensors.cpp LIBS sim analysis nav OpenMP::OpenMP_CXX)
insmc_test(test_consistency analysis/test_consistency.cpp LIBS analysis Boost::headers OpenMP::OpenMP_CXX)
insmc_test(test_montecarlo mc/test_montecarlo.cpp LIBS mc sim analysis nav)
