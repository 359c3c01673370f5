// Scenario YAML lines for tests whose truth must hold only the errors the filter models (white
// noise and first-order Gauss-Markov biases): every other IMU error of the profile switched off.
// Placed inside an `imu:` map.
#pragma once

namespace testdata {
inline constexpr const char* kImuUnmodelledErrorsOff = R"(  gyro_turn_on_dps: 0
  accel_turn_on_mg: 0
  gyro_scale_factor_ppm: 0
  accel_scale_factor_ppm: 0
  gyro_misalignment_mrad: 0
  accel_misalignment_mrad: 0
  gyro_g_sensitivity_dps_per_g: 0
  gyro_full_scale_dps: 0
  accel_full_scale_g: 0
)";
}  // namespace testdata
