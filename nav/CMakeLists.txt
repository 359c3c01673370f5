# The flight code: Eigen only, no exceptions or heap in the step functions, no I/O.
set(NAV_SOURCES
  mechanization.cpp
  error_model.cpp
  ekf.cpp
  gps_update.cpp
  alignment.cpp
)
add_library(nav STATIC ${NAV_SOURCES})
target_include_directories(nav PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(nav PUBLIC Eigen3::Eigen)
target_compile_options(nav PRIVATE ${INSMC_WARNINGS})

# The same sources built with exceptions disabled proves they never throw or catch.
add_library(nav_noexcept STATIC ${NAV_SOURCES})
target_include_directories(nav_noexcept PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(nav_noexcept PUBLIC Eigen3::Eigen)
target_compile_options(nav_noexcept PRIVATE ${INSMC_WARNINGS} -fno-exceptions)
