// A scenario: one experiment described by one YAML file (scenarios/*.yaml).
//
// It names the drive (start point, alignment period, motion segments), the IMU and GPS that
// observe it, the Monte Carlo size and seed, and the filter settings. Every quantity here is SI
// (rad, m, s, m/s, rad/s, m/s^2); the YAML keys carry their units and are converted at load
// (scenario_io.cpp). Frames: l = east-north-up, body = right-forward-up, as in nav/.
#pragma once

#include <cstdint>
#include <numbers>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace sim {

// One motion segment. Each segment's commanded longitudinal acceleration, yaw rate and grade are
// shaped with bounded jerk (the truth generator ramps them smoothly), so a real car could drive it.
struct Segment {
  enum class Kind { Accelerate, Cruise, Turn, Climb, Brake, Wait };
  Kind kind = Kind::Cruise;
  int yaml_line = 0;  // 1-based line of the segment in its file, for error messages

  double speed = 0.0;           // Accelerate: target speed [m/s]
  double accel = 0.0;           // Accelerate / Brake: magnitude of the acceleration [m/s^2] (> 0)
  double duration = 0.0;        // Cruise / Wait / Climb: duration [s]
  double turn_angle = 0.0;      // Turn: signed heading change [rad], positive = right (clockwise)
  double turn_rate = 0.0;       // Turn: yaw rate magnitude [rad/s] (0 if radius given)
  double turn_radius = 0.0;     // Turn: radius [m] (0 if rate given)
  double grade = 0.0;           // Climb: signed grade as the tangent of the road angle [-]
  double jerk_time = 1.0;       // time over which the acceleration / rate ramps [s]
};

struct StartPoint {
  double lat = 30.093283 * std::numbers::pi / 180.0;  // [rad] the paper's start
  double lon = 31.376692 * std::numbers::pi / 180.0;  // [rad]
  double h = 101.4;        // ellipsoidal height [m]
  double azimuth = 0.0;    // initial heading, clockwise from north [rad]
};

// IMU error parameters, per axis (x right, y forward, z up), SI. A profile (mpu6050, tactical,
// navigation, mpu6050_raw) fills these; the scenario may override any entry.
struct ImuErrors {
  Eigen::Vector3d gyro_arw = Eigen::Vector3d::Zero();        // white rate noise density [rad/s/sqrt(Hz)] = ARW [rad/sqrt(s)]
  Eigen::Vector3d accel_vrw = Eigen::Vector3d::Zero();       // white accel noise density [m/s^2/sqrt(Hz)]
  Eigen::Vector3d gyro_turn_on = Eigen::Vector3d::Zero();    // 1-sigma turn-on bias [rad/s]
  Eigen::Vector3d accel_turn_on = Eigen::Vector3d::Zero();   // 1-sigma turn-on bias [m/s^2]
  Eigen::Vector3d gyro_gm_sigma = Eigen::Vector3d::Zero();   // Gauss-Markov drift steady-state sigma [rad/s]
  Eigen::Vector3d gyro_gm_tau = Eigen::Vector3d::Constant(3600.0);  // correlation time [s]
  Eigen::Vector3d accel_gm_sigma = Eigen::Vector3d::Zero();  // [m/s^2]
  Eigen::Vector3d accel_gm_tau = Eigen::Vector3d::Constant(3600.0);  // [s]
  Eigen::Vector3d gyro_rrw = Eigen::Vector3d::Zero();        // rate random walk [rad/s/sqrt(s)]
  Eigen::Vector3d accel_rrw = Eigen::Vector3d::Zero();       // acceleration random walk [m/s^2/sqrt(s)]
  Eigen::Vector3d gyro_scale_sigma = Eigen::Vector3d::Zero();   // 1-sigma scale-factor error [-]
  Eigen::Vector3d accel_scale_sigma = Eigen::Vector3d::Zero();  // [-]
  double gyro_misalign_sigma = 0.0;    // 1-sigma cross-axis coupling per off-diagonal entry [rad]
  double accel_misalign_sigma = 0.0;   // [rad]
  double gyro_g_sensitivity = 0.0;     // 1-sigma linear-acceleration sensitivity [rad/s per m/s^2]
  double gyro_full_scale = 0.0;        // saturation [rad/s]; 0 = none
  double accel_full_scale = 0.0;       // saturation [m/s^2]; 0 = none
  double gyro_lsb = 0.0;               // quantisation step [rad/s]; 0 = none
  double accel_lsb = 0.0;              // quantisation step [m/s^2]; 0 = none
};

struct ImuConfig {
  std::string profile = "mpu6050";
  double rate_hz = 50.0;  // sample rate [Hz]
  Eigen::Vector3d mounting_rpy = Eigen::Vector3d::Zero();  // IMU-to-body mounting roll, pitch, yaw [rad]
  ImuErrors errors;
};

struct OutageWindow {
  double start = 0.0;     // [s] from the scenario start
  double duration = 0.0;  // [s]
};

// Defaults: a u-blox NEO-6 class receiver (references.md): 2.5 m CEP horizontal is 2.12 m per axis
// (CEP = 1.1774 sigma), split into 0.8 m white and 1.96 m correlated error, since its errors are
// correlated over tens of seconds to minutes; vertical (not in the datasheet) twice the horizontal;
// velocity 0.1 m/s.
struct GpsConfig {
  double rate_hz = 1.0;
  double pos_sigma_h = 0.8;   // white horizontal position noise per axis [m]
  double pos_sigma_v = 1.6;   // white vertical position noise [m]
  double vel_sigma = 0.1;     // white velocity noise per axis [m/s]
  double gm_sigma_h = 1.96;   // correlated (first-order Gauss-Markov) horizontal position error [m]
  double gm_sigma_v = 3.93;   // [m]
  double gm_tau = 60.0;       // its correlation time [s]
  Eigen::Vector3d lever_arm_b = Eigen::Vector3d::Zero();  // antenna in the body frame [m]
  double latency = 0.0;       // delivery delay of each fix [s]
  std::vector<OutageWindow> outages;
  double outlier_rate = 0.0;  // probability of an outlier per fix [-]
  double outlier_size = 0.0;  // outlier magnitude (horizontal) [m]
  // The standard deviations each fix reports; defaults to the white + GM sigmas combined.
  std::optional<double> reported_pos_sigma_h, reported_pos_sigma_v, reported_vel_sigma;
};

// Filter settings of the experiment; turned into nav::FilterConfig by the harness.
// The non-holonomic constraint of the *_nhc estimators (nav/nhc.hpp). Unset values follow from
// the scenario's vehicle: block by the rule of sim::filterConfigOf.
struct NhcSettings {
  double rate_hz = 10.0;  // updates per second (a divisor of the IMU rate)
  std::optional<double> sigma_lateral, sigma_vertical;  // 1-sigma of the car's lateral, vertical velocity [m/s]
  // Their correlation times [s] (0: white) and the cornering slip [rad per m/s^2]: for a replay,
  // whose log has no vehicle: block to take them from.
  std::optional<double> tau_lateral, tau_vertical, slip_per_lateral_accel;
  std::optional<Eigen::Vector3d> mounting_rpy;  // the filter's R_vb (roll, pitch, yaw) [rad]; unset: identity
  Eigen::Vector3d lever_arm_b = Eigen::Vector3d::Zero();  // IMU to the constrained point (rear axle), body [m]
};

// The stop detector and updates of the *_zupt estimators (nav/zupt.hpp); unset values by the rule
// of sim::filterConfigOf.
struct ZuptSettings {
  double window = 0.5;        // detector window [s]
  double false_alarm = 0.01;  // probability of calling a stationary window moving [-]
  std::optional<double> threshold;       // the SHOE threshold itself, in place of the rule
  double max_speed = 1.0;     // no update above this filter speed [m/s]
  std::optional<double> sigma_velocity;  // [m/s]
};

// The wheel odometer of the ekf16_odo* estimators (nav/odometer.hpp); unset values follow from the
// scenario's odometer: block by the rule of sim::filterConfigOf.
struct OdometerSettings {
  std::optional<double> sigma_speed;  // white speed noise of one reading [m/s]
  std::optional<double> scale_sigma;  // 1-sigma of the scale-factor state [-]
  std::optional<double> window;       // readings per update window [s] (nav OdometerConfig::window)
};

struct FilterSettings {
  std::vector<std::string> estimators = {"ins_only", "gps_only", "ekf15_full"};
  // Process noise the filter assumes; defaults copy the IMU truth parameters (a matched filter).
  std::optional<Eigen::Vector3d> gyro_arw, accel_vrw, gyro_gm_sigma, gyro_gm_tau, accel_gm_sigma, accel_gm_tau;
  double q_scale_attitude = 1.0, q_scale_velocity = 1.0, q_scale_gyro = 1.0, q_scale_accel = 1.0;
  double r_scale_position = 1.0, r_scale_velocity = 1.0;
  double gate_probability = 0.9999;     // chi-square gate on the GPS innovation [-]
  double gps_reset_after = 10.0;        // all fixes rejected this long: reset to the fix [s]; 0 never
  // Floors on the receiver's reported sigmas (nav::FilterConfig::gps_min_pos_sigma); unset: nav's
  // derived defaults (0.17 m, 0.028 m/s).
  std::optional<double> gps_min_pos_sigma, gps_min_vel_sigma;  // [m], [m/s]
  // The latency the filter assumes between a fix's time of validity and its arrival [s]. Unset:
  // the fix's own time tag is its time of validity (a receiver's message says when it measured;
  // in a replay, the log's stamp minus gnss_log.latency_s). Set to L: the fix is taken as valid L
  // before it reached the filter (a filter told a wrong latency, or a log of arrival stamps); 0
  // applies each fix as if valid on arrival, as a filter without a state history does.
  std::optional<double> gps_latency;
  // A stopped car's rocking the NHC, ZUPT and odometer updates allow for (nav::IdleMotionConfig):
  // sigma per vehicle axis [m/s] and correlation time [s]. Unset: the scenario's vehicle: idle_*
  // (a replay's: none unless set).
  std::optional<double> idle_sigma, idle_tau;
  // The receiver's coloured position error the ekf18_gps / ekf24 layouts carry as states: sigma
  // per horizontal axis and vertical [m], correlation time [s]. Unset: the scenario's own gps:
  // Gauss-Markov model (gm_sigma_h_m, gm_sigma_v_m, gm_tau_s), which a replay does not have, so a
  // replay with those layouts must set them.
  std::optional<double> gps_error_sigma_h, gps_error_sigma_v, gps_error_tau;
  // The scale-factor sigmas of ekf21_sf / ekf24, body axes [-]. Unset: the IMU's scale-factor
  // sigma through the mounting (sim::filterConfigOf).
  std::optional<Eigen::Vector3d> gyro_scale_sigma, accel_scale_sigma;
  // The g-sensitivity sigma of ekf27_gs / ekf33, each element [rad/s per m/s^2]. Unset: the IMU's.
  std::optional<double> gyro_g_sensitivity_sigma;
  double alignment_speed = 2.0;         // speed at which azimuth is taken from GPS velocity [m/s]
  bool azimuth_given = false;           // take the initial azimuth from the scenario instead
  double azimuth_sigma = 0.0;           // 1-sigma error of a given azimuth [rad]
  // `azimuth: unknown`: the filter's azimuth drawn uniformly in +-180 deg per trial, and the filter
  // told so: azimuth_given with azimuth_sigma = pi / sqrt(3), the uniform's standard deviation.
  bool azimuth_unknown = false;
  double output_rate_hz = 1.0;          // statistics epoch rate [Hz]
  // Initial 1-sigma uncertainties (nav::InitialUncertainty); unset: the harness's defaults.
  std::optional<Eigen::Vector3d> p0_pos;         // E, N, U [m]
  std::optional<Eigen::Vector3d> p0_vel;         // E, N, U [m/s]
  std::optional<Eigen::Vector3d> p0_att;         // misalignment E, N, U [rad]
  std::optional<Eigen::Vector3d> p0_gyro_bias;   // body axes [rad/s]
  std::optional<Eigen::Vector3d> p0_accel_bias;  // body axes [m/s^2]
  // nav::FilterConfig::covariance_decimation: P propagated every n IMU samples with the averaged
  // specific force (0.2 s at 50 Hz). tests/mc/test_decimation.cpp shows RMS errors and ANEES stay
  // within 1 % of propagating at every sample.
  int covariance_decimation = 10;
  NhcSettings nhc;
  ZuptSettings zupt;
  OdometerSettings odometer;
};

// How the car itself departs from a rolling wheel's constraints, and how the IMU sits in it
// (issue 16). The truth's vehicle frame v is right-forward-up like the body frame; without these
// keys the car neither slips nor bounces and the IMU's body axes (after imu.mounting_rpy) are v.
//   - Sideslip: the vehicle-frame lateral velocity is -slip_per_lateral_accel s a_lat (the rear
//     axle slides towards the outside of a turn, slip angle proportional to the lateral
//     acceleration a_lat = s A', the cornering compliance of a car) plus slip_noise_sigma of
//     random lateral velocity, correlated over slip_noise_tau.
//   - Road roughness: a vertical vehicle-frame velocity of roughness_sigma, correlated over
//     roughness_tau.
//   Both random parts are scaled by s^2 / (s^2 + (2 m/s)^2), so a stopped car does not slip, and
//   are smooth sums of sinusoids drawn per trial (sim/vehicle_motion.hpp).
//   - Idle: a car standing with its engine running is not still: it rocks on its suspension and
//     creeps against its brakes, a velocity of idle_sigma in each vehicle axis correlated over
//     idle_tau, scaled by ((2 m/s)^2 / (s^2 + (2 m/s)^2))^2: there at rest, gone at
//     speed. Its forward part turns the wheels (the odometer counts it); it does not turn the car.
//     Without it a stopped car is exactly still and the zero-velocity update a measurement
//     without error.
//   - Mounting error: the IMU's body frame (its axes after the known imu.mounting_rpy) is turned
//     against the vehicle by this roll, pitch, yaw (mountingRotation's convention: R_vb), which
//     nothing in the harness tells the filter; the truth of the filter's attitude is the IMU's.
struct VehicleConfig {
  double slip_per_lateral_accel = 0.0;  // slip angle per lateral acceleration [rad per m/s^2]
  double slip_noise_sigma = 0.0;        // [m/s]
  double slip_noise_tau = 1.0;          // [s]
  double roughness_sigma = 0.0;         // [m/s]
  double roughness_tau = 0.2;           // [s]
  double idle_sigma = 0.0;              // [m/s] per vehicle axis
  double idle_tau = 1.0;                // [s]
  Eigen::Vector3d mounting_error_rpy = Eigen::Vector3d::Zero();  // [rad]
  bool any() const {
    return slip_per_lateral_accel != 0.0 || slip_noise_sigma != 0.0 || roughness_sigma != 0.0 || idle_sigma != 0.0 ||
           !mounting_error_rpy.isZero(0.0);
  }
};

// The car's wheel odometer (sim/odometer_model.hpp): a pulse counter on the wheels, read at
// rate_hz; present only when the scenario has an `odometer:` block.
struct OdometerSensor {
  bool present = false;
  double rate_hz = 10.0;        // readings per second (a divisor of the IMU rate)
  double wheel_radius = 0.31;   // nominal rolling radius the pulses are converted with [m]
  int pulses_per_rev = 96;      // counted edges per wheel revolution
  double scale_sigma = 0.005;   // 1-sigma of the per-trial scale factor k (effective radius error) [-]
  double speed_noise = 0.02;    // white speed noise of one reading [m/s] (tyre slip; fades at rest)
  double dropout = 0.0;         // probability that a reading is lost [-]
  double quantum() const { return 2.0 * std::numbers::pi * wheel_radius / pulses_per_rev; }  // [m per pulse]
};

struct Scenario {
  std::string name;         // file stem unless `name:` is given
  std::string source_path;  // the YAML file it came from
  std::string description;
  StartPoint start;
  double alignment_duration = 60.0;  // initial stationary period [s]
  std::vector<Segment> segments;
  VehicleConfig vehicle;
  OdometerSensor odometer;
  ImuConfig imu;
  GpsConfig gps;
  int trials = 100;
  std::uint64_t seed = 1;
  FilterSettings filter;
};

}  // namespace sim
