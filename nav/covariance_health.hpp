// Covariance health: keeps the filter's P a covariance matrix (symmetric, finite, positive
// definite, bounded) after every propagation and update, repairs it when it is not, and counts
// every repair so that the harness can report them. Nothing non-finite ever leaves P.
//
// What goes wrong in practice, and the rule for each (checked in this order):
//   - a non-finite entry anywhere (NaN, inf): P is restored to the last covariance that passed the
//     full check (at most full_check_interval steps old, so it lacks at most that much process
//     noise; a propagation that produced NaN would do so again from anything newer);
//   - a negative diagonal entry: restored the same way (no repair of one entry can make a matrix
//     with a negative variance a covariance without inventing correlations);
//   - a variance above its ceiling (ceilingVariances(): a documented error far beyond anything a
//     working filter has): the state carries no information any more, so its row and column are
//     zeroed and its variance set to the ceiling. Zeroing a row and column of a positive
//     semi-definite matrix and putting a positive number on its diagonal keeps it positive
//     semi-definite, and, unlike a scaling, removes the correlation through which a runaway mode
//     (the free-inertial vertical channel, time constant sqrt(R / 2 g) = 570 s) would otherwise
//     make every other state numerically collinear with it;
//   - asymmetry (P is symmetrised by construction after every step; anything else is a bug):
//     P <- (P + P^T) / 2;
//   - a zero-variance state with non-zero correlations (impossible for a covariance): its row and
//     column are zeroed (a state whose variance is exactly zero, a sensor error configured with
//     sigma 0, is otherwise allowed);
//   - not positive definite, or so near it that a state is all but a linear combination of the
//     others: the correlation matrix C = D^-1/2 P D^-1/2 (D = diag P; scale-free, since P mixes
//     radians of latitude with m/s) is tested by Cholesky; if it fails, or the smallest pivot, the
//     fraction of a state's variance the states before it do not explain (>= the smallest
//     eigenvalue of C), is below kMinPivot = 1e-12, C's eigenvalues are raised to at least
//     kEigenFloor = 1e-10 (hysteresis: the repaired matrix passes the test) and P = D^1/2 C D^1/2.
// Cost: every step a finiteness check of P (its sum) and a look at its diagonal; the full check
// (symmetry, Cholesky of C, and the copy kept as the last good P) every full_check_interval steps,
// or at once when the cheap one trips. Fixed size, no heap, no exceptions.
#pragma once

#include <cstdint>
#include <limits>

#include <Eigen/Core>

#include "nav/error_state.hpp"

namespace nav {

// The ceilings (1-sigma) of the filter's states. Chosen far beyond any error a working filter has,
// so that they bound only what has lost all meaning:
//   position 1e7 m: more than the Earth's radius; a free-inertial MPU-6050 reaches ~4e6 m in height
//     after an hour (its 5 mg bias driving the unstable vertical channel), which stays inside;
//   velocity 1e7 m / 570 s = 1.75e4 m/s (above escape velocity): the vertical channel's own
//     velocity at that height error, so that its mode meets both ceilings together;
//   attitude pi rad: beyond half a turn a misalignment has no meaning;
//   sensor errors 1e3 x the largest of their initial and Gauss-Markov sigmas: a sensor state's
//     variance relaxes towards sigma^2 from its initial value and updates only lower it, so no
//     working filter goes beyond max(initial, sigma).
struct CovarianceCeilings {
  double pos_sigma_m = 1e7;
  double vel_sigma_mps = 1.75e4;
  double att_sigma_rad = 3.141592653589793;
  double sensor_sigma_factor = 1e3;
};

// What the guard has done since the filter was initialised.
struct CovarianceHealth {
  std::uint64_t steps = 0;                // cheap checks (one per propagation and per update)
  std::uint64_t full_checks = 0;
  std::uint64_t restored_non_finite = 0;  // repairs by restoring the last good P: a NaN or inf entry
  std::uint64_t restored_negative = 0;    // ... a negative variance
  std::uint64_t clamped_to_ceiling = 0;   // states decorrelated and set to their ceiling
  std::uint64_t symmetrised = 0;
  std::uint64_t eigenvalue_floored = 0;   // not positive definite (or nearly so, or a zero-variance
                                          // state with correlations): the eigenvalue floor
  double last_repair_t = std::numeric_limits<double>::quiet_NaN();  // filter time of the last repair [s]

  std::uint64_t repairs() const {
    return restored_non_finite + restored_negative + clamped_to_ceiling + symmetrised + eigenvalue_floored;
  }
};

template <int N>
class CovarianceGuard {
 public:
  using Matrix = Eigen::Matrix<double, N, N>;
  using Vector = Eigen::Matrix<double, N, 1>;
  static constexpr double kMinPivot = 1e-12;
  static constexpr double kEigenFloor = 1e-10;

  // Starts with P0 as the last good covariance (the caller has checked it), the ceilings as
  // variances in filter units, and a full check every full_check_interval steps (>= 1).
  void reset(const Matrix& P0, const Vector& ceiling_variances, int full_check_interval);

  // Checks P after a step at filter time t and repairs it in place; full forces the full check.
  // Returns true if P was repaired.
  bool check(Matrix& P, double t, bool full = false);

  const CovarianceHealth& health() const { return health_; }

 private:
  bool fullCheck(Matrix& P, double t);
  void repaired(std::uint64_t& counter, double t);

  Matrix last_good_ = Matrix::Identity();
  Vector ceiling_ = Vector::Constant(std::numeric_limits<double>::infinity());
  int interval_ = 1;
  int since_full_ = 0;
  bool repaired_now_ = false;
  CovarianceHealth health_;
};

// The ceilings as variances in filter units (position rows in radians at latitude lat and height
// h): sensor states from P0's diagonal and the configured Gauss-Markov and initial sigmas.
template <int N>
Eigen::Matrix<double, N, 1> ceilingVariances(const CovarianceCeilings& c, double lat, double h,
                                            const Eigen::Matrix<double, N, 1>& sensor_sigma_scale);

extern template class CovarianceGuard<state::kFull>;
extern template class CovarianceGuard<state::kNav>;
extern template class CovarianceGuard<state::kGps>;
extern template class CovarianceGuard<state::kScale>;
extern template class CovarianceGuard<state::kAll>;
extern template class CovarianceGuard<state::kGpsGSens>;
extern template class CovarianceGuard<state::kEvery>;
extern template class CovarianceGuard<state::kComplete>;
extern template class CovarianceGuard<state::kOdo>;
extern template class CovarianceGuard<state::kSlip>;
extern template class CovarianceGuard<state::kSlip2>;

}  // namespace nav
