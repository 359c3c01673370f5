// Named IMU error profiles: the sim::ImuErrors a scenario starts from before its overrides.
//
//   mpu6050      the paper's MPU-6050 after the calibration the paper describes (what is left of
//                the datasheet offsets once they have been calibrated out; see imu_profiles.cpp)
//   mpu6050_raw  the same sensor uncalibrated: the datasheet's initial offsets and tolerances
//   tactical     a typical tactical-grade IMU (~1 deg/h, 0.1 deg/sqrt(h), ~1 mg)
//   navigation   a typical navigation-grade IMU (~0.01 deg/h)
//
// Axes are the IMU's (x right, y forward, z up when mounted without rotation); every value is SI
// (rad/s, m/s^2, rad/sqrt(s), ...). Each number's source is given beside it in imu_profiles.cpp.
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "sim/scenario.hpp"

namespace sim {

// Standard gravity [m/s^2]: the "g" of datasheet units (mg, LSB/g, deg/s/g), not local gravity.
inline constexpr double kStandardGravity = 9.80665;

// An Allan-variance bias instability B (the flicker floor, sigma_A = sqrt(2 ln 2 / pi) B = 0.664 B)
// becomes the steady-state sigma of a first-order Gauss-Markov process whose Allan deviation peaks
// at the same level: that peak is 0.6174 sigma (at T = 1.89 tau), so sigma = 0.6643 / 0.6174 B.
// The *_bias_instability_* keys of the scenario files use the same factor.
inline constexpr double kBiasInstabilityToGmSigma = 1.0760;

// The profile names, in the order they are documented.
const std::vector<std::string>& imuProfileNames();

bool isImuProfile(std::string_view name);

// The two MPU-6050 profiles share the device's selectable full-scale ranges and their LSBs.
bool isMpu6050Profile(std::string_view name);

// Error parameters of a named profile. Throws std::invalid_argument for an unknown name (the
// scenario loader reports it with the file and line).
ImuErrors imuProfile(std::string_view name);

// MPU-6050 quantisation step [rad/s] for a gyro full-scale range given in deg/s: one LSB of the
// datasheet sensitivity (131, 65.5, 32.8, 16.4 LSB per deg/s). nullopt if the range is not one of
// 250, 500, 1000, 2000.
std::optional<double> mpu6050GyroLsb(double full_scale_dps);

// MPU-6050 quantisation step [m/s^2] for an accelerometer range in g (2, 4, 8, 16 at 16384, 8192,
// 4096, 2048 LSB/g). nullopt if the range is not one of them.
std::optional<double> mpu6050AccelLsb(double full_scale_g);

}  // namespace sim
