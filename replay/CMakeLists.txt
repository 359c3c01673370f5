# Replay of recorded IMU and GNSS logs through the flight code (`insmc replay`, issue 6); the IMU
# log reader is shared with `insmc allan`.
add_library(replay STATIC
  log_text.cpp
  imu_log.cpp
  gnss_log.cpp
  reference_log.cpp
  odometer_log.cpp
  replay_config.cpp
  replay.cpp
)
target_include_directories(replay PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(replay PUBLIC analysis sim nav Eigen3::Eigen yaml-cpp)
target_compile_options(replay PRIVATE ${INSMC_WARNINGS})
