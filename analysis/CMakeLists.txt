# Analysis tools shared by the tests and the insmc command: Allan deviation and its fits.
add_library(analysis STATIC
  allan.cpp
  consistency.cpp
  trial_consistency.cpp
)
target_include_directories(analysis PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(analysis PUBLIC Eigen3::Eigen PRIVATE Boost::headers)
target_compile_options(analysis PRIVATE ${INSMC_WARNINGS})
