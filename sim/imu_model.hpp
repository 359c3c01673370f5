// MPU-6050-class IMU synthesis: the truth trajectory's ideal increments turned into what the sensor
// reports, one sample at a time.
//
// Frames: b = body (right-forward-up), s = the IMU's own axes. ImuConfig::mounting_rpy = (roll,
// pitch, yaw) of s relative to b, right-handed about the body forward (y), right (x) and up (z)
// axes, in the sequence of nav/attitude.hpp: R_bs = Rz(yaw) Rx(pitch) Ry(roll), v_b = R_bs v_s.
// The output increments are in s (the fields are named dtheta_b / dvel_b by nav::ImuIncrement;
// the harness rotates them with R_bs()). Units SI: rad/s, m/s^2, s.
//
// Sample k (k = 1, 2, ...) covers (t_{k-1}, t_k]. The sensor reports the average rate and specific
// force over the interval; the increments are those averages times dt. Per axis, in s:
//   w_meas = (I + S_g + M_g) w_s + G f_s + b_g + n_g,     f_meas = (I + S_a + M_a) f_s + b_a + n_a
// with w_s, f_s the true interval averages, S diagonal scale-factor errors, M the off-diagonal
// cross-axis coupling, G the gyro g-sensitivity (full 3x3), b the bias (turn-on constant +
// first-order Gauss-Markov drift + random walk), n white noise (sigma of the interval average =
// density / sqrt(dt)). Then saturation at full scale and quantisation of the reported average rate to
// the LSB: the output is q * LSB with the integer q clamped to |q| <= floor(full_scale / LSB).
//
// The GM drift and the random walk enter as their EXACT interval averages, not their end values:
// given the state at t_{k-1}, the end value and the interval average of each process are jointly
// Gaussian with closed-form covariance (derived in imu_model.cpp), and one lower-triangular factor
// per axis draws [GM end, RW end, interval average + white noise] from three independent normals
// (GM stream, RW stream, white stream). The sequence of samples is then exactly the continuous
// process averaged over each interval, so the Allan variance is the closed form at any sample rate
// and sums of consecutive samples at 200 Hz have exactly the statistics of one 50 Hz sample. The
// GM state starts from its stationary distribution, the random walk from zero.
//
// Cost: about 12 normal deviates per sample (18 with random walk), no allocation; the synthesizer
// keeps O(1) state and only reads the shared trajectory.
#pragma once

#include <cstdint>

#include <Eigen/Core>

#include "nav/nav_state.hpp"
#include "sim/random.hpp"
#include "sim/scenario.hpp"
#include "sim/truth.hpp"

namespace sim {

// The per-trial constants, drawn once at construction. Sensor axes (s).
struct ImuTrialConstants {
  Eigen::Vector3d gyro_turn_on_s = Eigen::Vector3d::Zero();   // [rad/s]
  Eigen::Vector3d accel_turn_on_s = Eigen::Vector3d::Zero();  // [m/s^2]
  Eigen::Matrix3d gyro_scale = Eigen::Matrix3d::Zero();       // S_g, diagonal [-]
  Eigen::Matrix3d gyro_misalign = Eigen::Matrix3d::Zero();    // M_g, zero diagonal [rad]
  Eigen::Matrix3d accel_scale = Eigen::Matrix3d::Zero();      // S_a [-]
  Eigen::Matrix3d accel_misalign = Eigen::Matrix3d::Zero();   // M_a [rad]
  Eigen::Matrix3d gyro_g_sensitivity = Eigen::Matrix3d::Zero();  // G [rad/s per m/s^2]
};

// The true sensor-error state at the current sample time t_k (end values of the processes).
struct ImuErrorState {
  double t = 0.0;
  // What the filter's sensor-error states stand for (sim/effective_error.hpp): the whole bias plus
  // the scale-factor, misalignment and g-sensitivity error at the last sample's true rate and
  // specific force, body axes. The truth of nav/error_state.hpp's gyro-drift and accel-bias states.
  Eigen::Vector3d gyro_error_b = Eigen::Vector3d::Zero();   // [rad/s]
  Eigen::Vector3d accel_error_b = Eigen::Vector3d::Zero();  // [m/s^2]
  // For a filter with scale-factor states (nav::StateLayout<21>, <24>): the truth of those states,
  // the diagonal of the scale-factor matrix in body axes, diag(R_bs S R_sb) [-], and of its bias
  // states, the effective error above minus that diagonal times the true rate (specific force).
  Eigen::Vector3d gyro_scale_b = Eigen::Vector3d::Zero();
  Eigen::Vector3d accel_scale_b = Eigen::Vector3d::Zero();
  Eigen::Vector3d gyro_error_without_scale_b = Eigen::Vector3d::Zero();   // [rad/s]
  Eigen::Vector3d accel_error_without_scale_b = Eigen::Vector3d::Zero();  // [m/s^2]
  // For g-sensitivity states (StateLayout<27>, <33>): their truth G_b = R_bs G R_sb [rad/s per
  // m/s^2], and the gyro bias states' truth without G_b f_b (27), without it and the scale part (33).
  Eigen::Matrix3d gyro_g_sensitivity_b = Eigen::Matrix3d::Zero();
  Eigen::Vector3d gyro_error_without_g_b = Eigen::Vector3d::Zero();
  Eigen::Vector3d gyro_error_without_scale_g_b = Eigen::Vector3d::Zero();
  // For the 48-state layout (misalignment and in-run drift states): the misalignments' truth, the
  // off-diagonal of R_bs (S + M) R_sb (zero diagonal), the in-run drift's, R_bs times the GM part,
  // and the bias states' truth without the scale, g-sensitivity, misalignment and that GM part.
  Eigen::Matrix3d gyro_misalign_b = Eigen::Matrix3d::Zero();
  Eigen::Matrix3d accel_misalign_b = Eigen::Matrix3d::Zero();
  Eigen::Vector3d gyro_wander_b = Eigen::Vector3d::Zero();
  Eigen::Vector3d gyro_error_complete_b = Eigen::Vector3d::Zero();
  Eigen::Vector3d accel_error_complete_b = Eigen::Vector3d::Zero();
  // The bias alone (no motion-dependent part):
  Eigen::Vector3d gyro_bias_b = Eigen::Vector3d::Zero();   // R_bs (turn-on + GM + RRW) [rad/s]
  Eigen::Vector3d accel_bias_b = Eigen::Vector3d::Zero();  // [m/s^2]
  Eigen::Vector3d gyro_bias_s = Eigen::Vector3d::Zero();
  Eigen::Vector3d accel_bias_s = Eigen::Vector3d::Zero();
  Eigen::Vector3d gyro_gm_s = Eigen::Vector3d::Zero();     // the GM part alone
  Eigen::Vector3d accel_gm_s = Eigen::Vector3d::Zero();
  Eigen::Vector3d gyro_rw_s = Eigen::Vector3d::Zero();     // the random-walk part alone
  Eigen::Vector3d accel_rw_s = Eigen::Vector3d::Zero();
};

class ImuSynthesizer {
 public:
  // The trajectory must outlive the synthesizer. Throws std::runtime_error for an invalid config
  // (non-positive rate, a GM sigma with a non-positive tau, a rate that does not match the
  // trajectory's sample interval, negative sigmas).
  ImuSynthesizer(const ImuConfig& config, const Trajectory& trajectory, std::uint64_t seed, std::uint32_t trial);

  // Sample k = 1, 2, ... in order. Throws std::runtime_error past the end of the trajectory.
  nav::ImuIncrement next();
  bool hasNext() const { return k_ + 1 < trajectory_->size(); }
  std::size_t index() const { return k_; }  // index of the last sample produced (0 before the first)

  const Eigen::Matrix3d& R_bs() const { return R_bs_; }
  const ImuTrialConstants& constants() const { return constants_; }
  ImuErrorState errorState() const;

  // The reported average rate / specific force of the last sample (s axes), before and after
  // saturation and quantisation (the former lets a test see the quantisation error).
  const Eigen::Vector3d& lastGyroUnquantised() const { return gyro_raw_; }
  const Eigen::Vector3d& lastAccelUnquantised() const { return accel_raw_; }

 private:
  // One triad's bias and noise processes with their per-axis discretisation coefficients.
  struct Channel {
    Eigen::Array3d phi = Eigen::Array3d::Zero();        // exp(-dt / tau)
    Eigen::Array3d gm_mean = Eigen::Array3d::Zero();    // E[interval average | GM start] / GM start
    Eigen::Array3d l_gm_end = Eigen::Array3d::Zero();   // factor entries, see imu_model.cpp
    Eigen::Array3d l_rw_end = Eigen::Array3d::Zero();
    Eigen::Array3d l_avg_gm = Eigen::Array3d::Zero();
    Eigen::Array3d l_avg_rw = Eigen::Array3d::Zero();
    Eigen::Array3d l_avg_white = Eigen::Array3d::Zero();
    bool has_gm = false, has_rw = false;
    Eigen::Array3d gm = Eigen::Array3d::Zero();  // GM state at t_k
    Eigen::Array3d rw = Eigen::Array3d::Zero();  // random-walk state at t_k
    Eigen::Array3d turn_on = Eigen::Array3d::Zero();
    RandomStream white, gm_stream, rw_stream;
    double lsb = 0.0, inv_lsb = 0.0, full_scale = 0.0, q_max = 0.0;

    Channel(std::uint64_t seed, std::uint32_t trial, NoiseSource w, NoiseSource g, NoiseSource r)
        : white(seed, trial, w), gm_stream(seed, trial, g), rw_stream(seed, trial, r) {}
    void setup(double dt, const Eigen::Vector3d& density, const Eigen::Vector3d& gm_sigma,
               const Eigen::Vector3d& gm_tau, const Eigen::Vector3d& rw_density, const char* what);
    // Bias + noise averaged over the next interval; advances the end-value states.
    Eigen::Vector3d step();
    Eigen::Vector3d quantise(const Eigen::Vector3d& v) const;
  };

  const Trajectory* trajectory_;
  std::size_t k_ = 0;
  double dt_;
  Eigen::Matrix3d R_bs_;
  Eigen::Matrix3d A_g_;  // (I + S_g + M_g) R_sb: body rate -> sensor rate
  Eigen::Matrix3d G_b_;  // G R_sb: body specific force -> gyro error
  Eigen::Matrix3d A_a_;  // (I + S_a + M_a) R_sb
  ImuTrialConstants constants_;
  Eigen::Vector3d omega_ib_b_ = Eigen::Vector3d::Zero(), f_ib_b_ = Eigen::Vector3d::Zero();  // last sample's truth
  Channel gyro_, accel_;
  Eigen::Vector3d gyro_raw_ = Eigen::Vector3d::Zero(), accel_raw_ = Eigen::Vector3d::Zero();
};

// The R_bs of a mounting (roll, pitch, yaw) [rad], as documented above.
Eigen::Matrix3d mountingRotation(const Eigen::Vector3d& rpy);

}  // namespace sim
