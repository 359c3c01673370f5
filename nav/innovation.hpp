// The part every measurement update shares (GPS, non-holonomic constraint, stops): the innovation
// covariance S = H P H^T + R, its Cholesky factor, the NIS nu^T S^-1 nu and the chi-square gate;
// then, for an accepted innovation, the gain K = P H^T S^-1, the Joseph update of P and the
// closed-loop feedback. An update may gate with one R (the innovation's own variance) and weight
// with another (nhc.hpp's white-equivalent R of a correlated error), and carry a cross-covariance
// between its noise and the prior error (updateCorrelatedInnovation). Flight code: fixed sizes.
#pragma once

#include <cmath>

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include "nav/ekf.hpp"
#include "nav/invariant_error.hpp"

namespace nav {

template <int N, int M>
struct Innovation {
  Eigen::Matrix<double, N, M> PHt;
  Eigen::Matrix<double, M, M> S;
  Eigen::LLT<Eigen::Matrix<double, M, M>> llt;
  double nis = 0.0;
};

// S = H in.PHt + R from the P H^T already in `in` (plus C for a correlated update, R then
// carrying C^T H^T), its factor, the NIS and the gate: the step gateInnovation and
// updateCorrelatedInnovation share.
template <int N, int M>
Status gatePrepared(const Eigen::Matrix<double, M, N>& H, const Eigen::Matrix<double, M, 1>& nu,
                    const Eigen::Matrix<double, M, M>& R, double gate, Innovation<N, M>& in) {
  in.S.noalias() = H * in.PHt;
  in.S += R;
  in.llt.compute(in.S);
  if (in.llt.info() != Eigen::Success) return Status::kNumericalError;
  in.nis = nu.dot(in.llt.solve(nu));
  if (!std::isfinite(in.nis)) return Status::kNumericalError;
  return in.nis > gate ? Status::kRejectedByGate : Status::kOk;
}

// S, its factor and the NIS for P, H, nu and R. kNumericalError if S is not positive definite or
// the NIS not finite, kRejectedByGate above `gate`, else kOk.
template <int N, int M>
Status gateInnovation(const Eigen::Matrix<double, N, N>& P, const Eigen::Matrix<double, M, N>& H,
                      const Eigen::Matrix<double, M, 1>& nu, const Eigen::Matrix<double, M, M>& R, double gate,
                      Innovation<N, M>& in) {
  in.PHt.noalias() = P * H.transpose();
  return gatePrepared<N, M>(H, nu, R, gate, in);
}

// The update of a gated innovation with noise R_update (the R it was gated with, or another
// weighting): K from H P H^T + R_update, the Joseph update and the feedback. kNumericalError
// (nothing changed) if that matrix is not positive definite or the gain not finite. With C (a
// noise correlated with the prior error, updateCorrelatedInnovation; in.PHt then holds P H^T + C)
// the matrix gains H C + C^T H^T and the Joseph form its cross terms.
template <int N, int M>
Status applyInnovation(Ekf<N>& ekf, const Eigen::Matrix<double, M, N>& H, const Eigen::Matrix<double, M, 1>& nu,
                       const Eigen::Matrix<double, M, M>& R_update, Innovation<N, M>& in,
                       const Eigen::Matrix<double, N, M>* C = nullptr) {
  Eigen::Matrix<double, M, M> S_update;
  S_update.noalias() = H * in.PHt;
  S_update += R_update;
  if (C) S_update.noalias() += C->transpose() * H.transpose();
  in.llt.compute(S_update);
  if (in.llt.info() != Eigen::Success) return Status::kNumericalError;
  // K = P H^T S^-1, computed as (S^-1 H P)^T since S and P are symmetric.
  const Eigen::Matrix<double, N, M> K = in.llt.solve(in.PHt.transpose()).transpose();
  const Eigen::Matrix<double, N, 1> dx = K * nu;
  if (!dx.allFinite() || !K.allFinite()) return Status::kNumericalError;
  if (C) ekf.josephUpdate(K, H, R_update, *C);
  else ekf.josephUpdate(K, H, R_update);
  ekf.feedback(dx);
  return Status::kOk;
}

// Both steps: gated with R_gate, applied with R_update. `in` holds S and the NIS either way.
template <int N, int M>
Status updateInnovation(Ekf<N>& ekf, const Eigen::Matrix<double, M, N>& H, const Eigen::Matrix<double, M, 1>& nu,
                        const Eigen::Matrix<double, M, M>& R_gate, const Eigen::Matrix<double, M, M>& R_update,
                        double gate, Innovation<N, M>& in) {
  const Status st = gateInnovation<N, M>(ekf.covariance(), H, nu, R_gate, gate, in);
  return st == Status::kOk ? applyInnovation<N, M>(ekf, H, nu, R_update, in) : st;
}

// An update whose noise v is correlated with the prior error, C = E[dx v^T] for nu = H dx + v
// (zupt.hpp: the ZARU's window mean rate carries the white rate noise that, integrated over the
// same window, is part of the attitude error). Then the innovation's covariance is
// S = H P H^T + R + H C + C^T H^T and the gain K = (P H^T + C) S^-1 (the Kalman filter with
// correlated measurement noise, e.g. Simon, Optimal State Estimation, 7.1); the Joseph form carries
// C as well. Gated with R_gate, weighted with R_update, as updateInnovation; `in.PHt` holds P H^T + C.
template <int N, int M>
Status updateCorrelatedInnovation(Ekf<N>& ekf, const Eigen::Matrix<double, M, N>& H,
                                  const Eigen::Matrix<double, M, 1>& nu, const Eigen::Matrix<double, M, M>& R_gate,
                                  const Eigen::Matrix<double, M, M>& R_update, const Eigen::Matrix<double, N, M>& C,
                                  double gate, Innovation<N, M>& in) {
  in.PHt.noalias() = ekf.covariance() * H.transpose();
  in.PHt += C;
  // H (P H^T + C) + (R + C^T H^T) = H P H^T + H C + C^T H^T + R.
  Eigen::Matrix<double, M, M> R_gate_cross = R_gate;
  R_gate_cross.noalias() += C.transpose() * H.transpose();
  const Status st = gatePrepared<N, M>(H, nu, R_gate_cross, gate, in);
  return st == Status::kOk ? applyInnovation<N, M>(ekf, H, nu, R_update, in, &C) : st;
}

// H written in the standard error coordinates (error_state.hpp) turned into the filter's own: the
// invariant filter's navigation columns through standardFromInvariant at the state s the
// measurement is compared at (the chain rule; a standard filter's H is left as it is).
template <int N, int M>
void toFilterCoordinates(const Ekf<N>& ekf, const NavState& s, Eigen::Matrix<double, M, N>& H) {
  if (!ekf.invariant()) return;
  const Eigen::Matrix<double, M, 9> H_std = H.template leftCols<9>();
  H.template leftCols<9>().noalias() = H_std * standardFromInvariant(s);
}

}  // namespace nav
