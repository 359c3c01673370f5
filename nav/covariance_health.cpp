#include "nav/covariance_health.hpp"

#include <algorithm>
#include <cmath>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include "nav/earth.hpp"

namespace nav {

template <int N>
Eigen::Matrix<double, N, 1> ceilingVariances(const CovarianceCeilings& c, double lat, double h,
                                            const Eigen::Matrix<double, N, 1>& sensor_sigma) {
  const earth::Radii r = earth::radii(lat);
  Eigen::Matrix<double, N, 1> sd;
  sd(0) = c.pos_sigma_m / (r.M + h);
  sd(1) = c.pos_sigma_m / ((r.N + h) * std::cos(lat));
  sd(2) = c.pos_sigma_m;
  sd.template segment<3>(state::kVel.index).setConstant(c.vel_sigma_mps);
  sd.template segment<3>(state::kAtt.index).setConstant(c.att_sigma_rad);
  for (int i = 9; i < N; ++i) sd(i) = c.sensor_sigma_factor * sensor_sigma(i);
  return sd.cwiseProduct(sd);
}

template <int N>
void CovarianceGuard<N>::reset(const Matrix& P0, const Vector& ceiling_variances, int full_check_interval) {
  last_good_ = P0;
  ceiling_ = ceiling_variances;
  interval_ = std::max(1, full_check_interval);
  since_full_ = 0;
  health_ = CovarianceHealth{};
}

template <int N>
void CovarianceGuard<N>::repaired(std::uint64_t& counter, double t) {
  ++counter;
  health_.last_repair_t = t;
  repaired_now_ = true;
}

template <int N>
bool CovarianceGuard<N>::check(Matrix& P, double t, bool full) {
  ++health_.steps;
  repaired_now_ = false;
  const auto d = P.diagonal().array();
  // The sum is finite iff every entry is (short of an overflow of finite entries near 1e308, which
  // only costs a full check that then finds them finite): cheaper than testing each entry.
  const bool cheap_ok = std::isfinite(P.sum()) && (d >= 0.0).all() && (d <= ceiling_.array()).all();
  if (cheap_ok && !full && ++since_full_ < interval_) return false;
  fullCheck(P, t);
  return repaired_now_;
}

template <int N>
bool CovarianceGuard<N>::fullCheck(Matrix& P, double t) {
  ++health_.full_checks;
  since_full_ = 0;
  if (!P.allFinite()) {
    P = last_good_;
    repaired(health_.restored_non_finite, t);
    return false;
  }
  if ((P.diagonal().array() < 0.0).any()) {
    P = last_good_;
    repaired(health_.restored_negative, t);
    return false;
  }
  for (int i = 0; i < N; ++i) {
    if (P(i, i) > ceiling_(i)) {
      P.row(i).setZero();
      P.col(i).setZero();
      P(i, i) = ceiling_(i);
      repaired(health_.clamped_to_ceiling, t);
    }
  }
  if (!(P.array() == P.transpose().array()).all()) {
    P = 0.5 * (P + P.transpose()).eval();
    repaired(health_.symmetrised, t);
  }
  // The correlation matrix; a zero-variance state is a known constant: its row must be zero, and it
  // takes no part in the test (a unit row of C).
  Vector isd;
  bool zero_row_repaired = false;
  for (int i = 0; i < N; ++i) {
    if (P(i, i) > 0.0) {
      isd(i) = 1.0 / std::sqrt(P(i, i));
    } else {
      isd(i) = 0.0;
      if (P.row(i).cwiseAbs().sum() > 0.0) {
        P.row(i).setZero();
        P.col(i).setZero();
        zero_row_repaired = true;
      }
    }
  }
  if (zero_row_repaired) repaired(health_.eigenvalue_floored, t);
  Matrix C = isd.asDiagonal() * P * isd.asDiagonal();
  for (int i = 0; i < N; ++i)
    if (isd(i) == 0.0) C(i, i) = 1.0;
  const Eigen::LLT<Matrix> llt(C);
  const bool pd = llt.info() == Eigen::Success && llt.matrixLLT().diagonal().cwiseAbs2().minCoeff() >= kMinPivot;
  if (!pd) {
    const Eigen::SelfAdjointEigenSolver<Matrix> es(C);
    const Vector lambda = es.eigenvalues().cwiseMax(kEigenFloor);
    C.noalias() = es.eigenvectors() * lambda.asDiagonal() * es.eigenvectors().transpose();
    Vector sd;
    for (int i = 0; i < N; ++i) sd(i) = isd(i) > 0.0 ? 1.0 / isd(i) : 0.0;
    P = sd.asDiagonal() * C * sd.asDiagonal();
    P = 0.5 * (P + P.transpose()).eval();
    repaired(health_.eigenvalue_floored, t);
  }
  if (!P.allFinite()) {  // an eigen-decomposition cannot fail on a finite symmetric matrix; belt and braces
    P = last_good_;
    repaired(health_.restored_non_finite, t);
    return false;
  }
  last_good_ = P;
  return true;
}

#define NAV_GUARD_INSTANTIATE(N)   \
  template class CovarianceGuard<N>; \
  template Eigen::Matrix<double, N, 1> ceilingVariances<N>(const CovarianceCeilings&, double, double, const Eigen::Matrix<double, N, 1>&);
NAV_GUARD_INSTANTIATE(9)
NAV_GUARD_INSTANTIATE(15)
NAV_GUARD_INSTANTIATE(18)
NAV_GUARD_INSTANTIATE(21)
NAV_GUARD_INSTANTIATE(24)
NAV_GUARD_INSTANTIATE(27)
NAV_GUARD_INSTANTIATE(33)
NAV_GUARD_INSTANTIATE(48)
NAV_GUARD_INSTANTIATE(16)
NAV_GUARD_INSTANTIATE(17)
NAV_GUARD_INSTANTIATE(19)
#undef NAV_GUARD_INSTANTIATE

}  // namespace nav
