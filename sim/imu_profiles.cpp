#include "sim/imu_profiles.hpp"

#include <cmath>
#include <numbers>
#include <stdexcept>

namespace sim {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;      // [rad]
constexpr double kDegPerHour = kDeg / 3600.0;          // [rad/s]
constexpr double kDegPerRootHour = kDeg / 60.0;        // [rad/sqrt(s)]
constexpr double kMpsPerRootHour = 1.0 / 60.0;         // [m/s/sqrt(s)]
constexpr double kMg = 1e-3 * kStandardGravity;        // [m/s^2]
constexpr double kUg = 1e-6 * kStandardGravity;        // [m/s^2]

Eigen::Vector3d all(double v) { return Eigen::Vector3d::Constant(v); }

// Terms the two MPU-6050 profiles share: calibration does not change them.
// Source of every figure: InvenSense PS-MPU-6000A-00 rev 3.4 (references.md, "MPU-6050") unless
// marked as our choice.
ImuErrors mpu6050Common() {
  ImuErrors e;
  // Rate noise spectral density 0.005 deg/s/sqrt(Hz) (datasheet) = 0.30 deg/sqrt(h), the top of the
  // published Allan range 0.14-0.30 deg/sqrt(h): the datasheet figure is the conservative one.
  e.gyro_arw = all(0.005 * kDeg);
  // Accelerometer noise power spectral density 400 ug/sqrt(Hz) (datasheet).
  e.accel_vrw = all(400.0 * kUg);
  // Bias instability 10 deg/h: the middle of the published Allan results (4-16 deg/h). The
  // correlation time is our choice: 100 s puts the Gauss-Markov Allan peak (1.89 tau) near the
  // ~100-300 s where those published Allan curves reach their floor.
  e.gyro_gm_sigma = all(10.0 * kBiasInstabilityToGmSigma * kDegPerHour);
  e.gyro_gm_tau = all(100.0);
  // Accelerometer bias instability and correlation time are not well published (references.md):
  // our choice 0.1 mg with 1000 s, the middle of the suggested sweep (100, 1000, 3600 s).
  e.accel_gm_sigma = all(0.1 * kMg);
  e.accel_gm_tau = all(1000.0);
  // Linear acceleration sensitivity 0.1 deg/s/g (datasheet); no calibration the paper describes
  // touches it.
  e.gyro_g_sensitivity = 0.1 * kDeg / kStandardGravity;
  // Full scale +-250 deg/s and +-2 g: the power-on defaults (FS_SEL = 0, AFS_SEL = 0), ample for a
  // car and the finest resolution. One LSB of the datasheet sensitivity: 1/131 deg/s, 1/16384 g.
  e.gyro_full_scale = 250.0 * kDeg;
  e.accel_full_scale = 2.0 * kStandardGravity;
  e.gyro_lsb = *mpu6050GyroLsb(250.0);
  e.accel_lsb = *mpu6050AccelLsb(2.0);
  return e;
}

// The paper calibrates the sensor beforehand ("intensive calibration procedure") and then treats
// its errors as known. What such a calibration cannot remove is how the offsets move between the
// calibration and the drive, dominated by temperature; we take a 1 degC (1-sigma) difference,
// the same day with the board warmed up, plus the calibration's own resolution.
ImuErrors mpu6050Calibrated() {
  ImuErrors e = mpu6050Common();
  // ZRO variation over temperature +-20 deg/s over -40..+85 degC (datasheet) = 0.16 deg/s per degC,
  // times 1 degC. Averaging at rest adds nothing comparable (0.005 deg/s/sqrt(Hz) over 60 s is
  // 0.0006 deg/s). The paper's own INS-only drift needs a residual of this order (paper_drive.yaml).
  e.gyro_turn_on = all(20.0 / 125.0 * kDeg);
  // Zero-g change vs temperature over 0..70 degC: +-35 mg (x, y), +-60 mg (z) (datasheet), i.e.
  // 0.50 and 0.86 mg per degC, times 1 degC, root-sum-squared with a 1 mg six-position calibration
  // residual (our choice, the "1-2 mg residual accel bias" anchor of references.md).
  e.accel_turn_on = Eigen::Vector3d(std::hypot(35.0 / 70.0, 1.0), std::hypot(35.0 / 70.0, 1.0),
                                    std::hypot(60.0 / 70.0, 1.0)) * kMg;
  // Gyro: a linear calibration leaves the 0.2 % nonlinearity (datasheet); the scale variation
  // over temperature (+-2 % over 125 degC, datasheet) adds 0.016 % per degC.
  e.gyro_scale_sigma = all(std::hypot(0.2, 2.0 / 125.0) * 1e-2);
  // Accelerometer: a +-1 g calibration resolves the scale to about 0.1 % (our choice); sensitivity
  // change vs temperature 0.02 %/degC (datasheet).
  e.accel_scale_sigma = all(std::hypot(0.1, 0.02) * 1e-2);
  // Cross-axis +-2 % before calibration (datasheet); 1 mrad (0.1 %) after it (our choice).
  e.gyro_misalign_sigma = 1e-3;
  e.accel_misalign_sigma = 1e-3;
  return e;
}

// The uncalibrated device: the datasheet's typical +- figures are taken as 1-sigma values.
ImuErrors mpu6050Raw() {
  ImuErrors e = mpu6050Common();
  e.gyro_turn_on = all(20.0 * kDeg);                          // initial ZRO tolerance +-20 deg/s
  e.accel_turn_on = Eigen::Vector3d(50.0, 50.0, 80.0) * kMg;  // zero-g output +-50 mg x, y; +-80 mg z
  e.gyro_scale_sigma = all(0.03);                             // scale factor tolerance +-3 %
  e.accel_scale_sigma = all(0.03);                            // initial calibration tolerance +-3 %
  e.gyro_misalign_sigma = 0.02;                               // cross-axis sensitivity +-2 %
  e.accel_misalign_sigma = 0.02;                              // cross-axis sensitivity +-2 %
  return e;
}

// Typical tactical-grade figures (issue 3: ~1 deg/h, 0.1 deg/sqrt(h), ~1 mg; the class of an
// HG1700-like IMU). Not from references.md: order-of-magnitude values for comparison runs.
ImuErrors tactical() {
  ImuErrors e;
  e.gyro_arw = all(0.1 * kDegPerRootHour);
  e.accel_vrw = all(0.05 * kMpsPerRootHour);  // 0.05 m/s/sqrt(h) = 85 ug/sqrt(Hz)
  e.gyro_turn_on = all(1.0 * kDegPerHour);
  e.accel_turn_on = all(1.0 * kMg);
  e.gyro_gm_sigma = all(0.1 * kBiasInstabilityToGmSigma * kDegPerHour);  // bias instability 0.1 deg/h
  e.gyro_gm_tau = all(3600.0);
  e.accel_gm_sigma = all(50.0 * kBiasInstabilityToGmSigma * kUg);        // bias instability 50 ug
  e.accel_gm_tau = all(3600.0);
  e.gyro_scale_sigma = all(150e-6);
  e.accel_scale_sigma = all(300e-6);
  e.gyro_misalign_sigma = 0.1e-3;
  e.accel_misalign_sigma = 0.1e-3;
  e.gyro_g_sensitivity = 1.0 * kDegPerHour / kStandardGravity;  // 1 deg/h/g
  e.gyro_full_scale = 1000.0 * kDeg;
  e.accel_full_scale = 30.0 * kStandardGravity;
  // No quantisation: a tactical IMU's increments resolve far below its noise.
  return e;
}

// Typical navigation-grade figures (issue 3: ~0.01 deg/h; ring-laser-gyro class). Not from
// references.md. Its 60 s outage drift should land near the 0.65 m anchor of references.md.
ImuErrors navigation() {
  ImuErrors e;
  e.gyro_arw = all(0.002 * kDegPerRootHour);
  e.accel_vrw = all(0.005 * kMpsPerRootHour);  // 8.5 ug/sqrt(Hz)
  e.gyro_turn_on = all(0.01 * kDegPerHour);
  e.accel_turn_on = all(25.0 * kUg);
  e.gyro_gm_sigma = all(0.003 * kBiasInstabilityToGmSigma * kDegPerHour);
  e.gyro_gm_tau = all(3600.0);
  e.accel_gm_sigma = all(10.0 * kBiasInstabilityToGmSigma * kUg);
  e.accel_gm_tau = all(3600.0);
  e.gyro_scale_sigma = all(5e-6);
  e.accel_scale_sigma = all(50e-6);
  e.gyro_misalign_sigma = 20e-6;  // 4 arcsec
  e.accel_misalign_sigma = 20e-6;
  // Ring-laser gyros have no meaningful g-sensitivity; no saturation or quantisation modelled.
  return e;
}

}  // namespace

const std::vector<std::string>& imuProfileNames() {
  static const std::vector<std::string> names = {"mpu6050", "mpu6050_raw", "tactical", "navigation"};
  return names;
}

bool isImuProfile(std::string_view name) {
  for (const auto& n : imuProfileNames()) {
    if (n == name) return true;
  }
  return false;
}

bool isMpu6050Profile(std::string_view name) { return name == "mpu6050" || name == "mpu6050_raw"; }

ImuErrors imuProfile(std::string_view name) {
  if (name == "mpu6050") return mpu6050Calibrated();
  if (name == "mpu6050_raw") return mpu6050Raw();
  if (name == "tactical") return tactical();
  if (name == "navigation") return navigation();
  throw std::invalid_argument("unknown IMU profile '" + std::string(name) + "'");
}

std::optional<double> mpu6050GyroLsb(double full_scale_dps) {
  // Datasheet gyroscope sensitivity scale factor per FS_SEL [LSB per deg/s].
  if (full_scale_dps == 250.0) return kDeg / 131.0;
  if (full_scale_dps == 500.0) return kDeg / 65.5;
  if (full_scale_dps == 1000.0) return kDeg / 32.8;
  if (full_scale_dps == 2000.0) return kDeg / 16.4;
  return std::nullopt;
}

std::optional<double> mpu6050AccelLsb(double full_scale_g) {
  // Datasheet accelerometer sensitivity scale factor per AFS_SEL [LSB/g].
  if (full_scale_g == 2.0) return kStandardGravity / 16384.0;
  if (full_scale_g == 4.0) return kStandardGravity / 8192.0;
  if (full_scale_g == 8.0) return kStandardGravity / 4096.0;
  if (full_scale_g == 16.0) return kStandardGravity / 2048.0;
  return std::nullopt;
}

}  // namespace sim
