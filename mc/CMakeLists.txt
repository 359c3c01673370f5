# The Monte Carlo engine: trials (sensors -> alignment -> estimators), their statistics and results.
add_library(mc STATIC
  trial.cpp
  montecarlo.cpp
)
target_include_directories(mc PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(mc PUBLIC sim analysis nav Boost::headers OpenMP::OpenMP_CXX)
target_compile_options(mc PRIVATE ${INSMC_WARNINGS})
