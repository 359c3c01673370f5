#include "nav/odometer.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "nav/attitude.hpp"
#include "nav/innovation.hpp"
#include "nav/nhc.hpp"

namespace nav {

namespace {

// Forward speed of the constrained point for one history sample [m/s] and its H row.
template <int N>
double forwardSpeed(const NhcConfig& frame, const HistorySample& h, Eigen::Matrix<double, 1, N>& H) {
  Eigen::Vector3d v_v;
  Eigen::Matrix<double, 3, N> H_v;
  vehicleVelocityMeasurement<N>(frame.R_vb, frame.lever_arm_b, h.state, h.omega_ib_b, h.f_ib_b, v_v, H_v);
  H = H_v.row(1);
  return v_v.y();
}

bool validConfig(const OdometerConfig& c) {
  return c.sigma_speed >= 0.0 && std::isfinite(c.sigma_speed) && (c.sigma_speed > 0.0 || c.quantum > 0.0) &&
         c.slip_fade_speed >= 0.0 && std::isfinite(c.slip_fade_speed) && c.nominal_interval > 0.0 &&
         std::isfinite(c.nominal_interval) && c.quantum >= 0.0 && std::isfinite(c.quantum) && c.min_interval > 0.0 &&
         c.max_interval >= c.min_interval && std::isfinite(c.max_interval) && c.gate_chi2 > 0.0;
}

}  // namespace

double roundingVariance(double q, double mean, double sigma) {
  if (!(q > 0.0)) return 0.0;
  sigma = std::abs(sigma);
  const double q2 = q * q;
  if (sigma >= 0.5 * q) {
    constexpr double kPi = std::numbers::pi;
    double sum = 0.0;
    for (int k = 1; k <= 16; ++k) {
      const double damp = std::exp(-2.0 * std::pow(kPi * k * sigma / q, 2));
      if (damp < 1e-17) break;
      sum += std::cos(2.0 * kPi * k * mean / q) * damp / (k * k);
    }
    return std::max(0.0, q2 / 6.0 - q2 / (kPi * kPi) * sum);
  }
  if (!(sigma > 0.0)) {
    const double r = mean - q * std::floor(mean / q);
    return r * (q - r);
  }
  // Period j, d in [j q, (j + 1) q): r = c + e with c = mean - j q and e = d - mean, and
  // r (q - r) = (q c - c^2) + (q - 2 c) e - e^2, whose moments over the period are those of the
  // normal distribution's pieces: M0 = Phi(b) - Phi(a), M1 = sigma (phi(a) - phi(b)),
  // M2 = sigma^2 (M0 + a phi(a) - b phi(b)) (a, b the period's ends in sigmas).
  const auto Phi = [](double z) { return 0.5 * std::erfc(-z / std::numbers::sqrt2); };
  const auto phi = [](double z) { return std::exp(-0.5 * z * z) / std::sqrt(2.0 * std::numbers::pi); };
  const double j0 = std::floor((mean - 8.0 * sigma) / q), j1 = std::floor((mean + 8.0 * sigma) / q);
  double sum = 0.0;
  for (double j = j0; j <= j1; j += 1.0) {
    const double a = (j * q - mean) / sigma, b = ((j + 1.0) * q - mean) / sigma, c = mean - j * q;
    const double M0 = Phi(b) - Phi(a), M1 = sigma * (phi(a) - phi(b));
    const double M2 = sigma * sigma * (M0 + a * phi(a) - b * phi(b));
    sum += (q * c - c * c) * M0 + (q - 2.0 * c) * M1 - M2;
  }
  return std::max(0.0, sum);
}

template <int N>
Status odometerMeasurement(const Ekf<N>& ekf, const OdometerMeasurement& m, double& predicted, Eigen::Matrix<double, 1, N>& H) {
  using L = StateLayout<N>;
  const auto& hist = ekf.history();
  constexpr double tol = Ekf<N>::kFixTimeTolerance;
  const NhcConfig& frame = ekf.config().nhc;  // the vehicle frame and point the two aids share
  HistorySample a, b;
  const HistoryLookup la = hist.at(m.t0, tol, a);
  const HistoryLookup lb = hist.at(m.t1, tol, b);
  if (la == HistoryLookup::kTooOld || lb == HistoryLookup::kTooOld) return Status::kFixTooOld;
  if (la == HistoryLookup::kInFuture || lb == HistoryLookup::kInFuture) return Status::kFixInFuture;
  // Trapezoid over t0, the samples strictly inside, t1 (oldest first), of the speed and of its H
  // row, each row carried to the filter's epoch the way the feedback moves the history (ekf.cpp):
  // a sample at t has the velocity error dv + I_f x eps - (now - t) R_lb db_a, I_f the integral
  // of f_l over (t, now] (StateHistory::carryIntegral), so the mean's derivative is the mean of
  // the carried rows. Over a 0.5 s window the carry is not small: a 1 mrad tilt moves the
  // velocity error by g tau = 5 mm/s against the window's 10 mm/s of noise. I_f is taken once at
  // t0 and shortened sample by sample (each inner sample's interval ends at it), once at t1.
  const double t_now = hist.newest().state.t;
  const Eigen::Matrix3d R_lb_now = hist.newest().state.q_lb.toRotationMatrix();
  const auto carried = [&](double t, const Eigen::Vector3d& I_f, double p, Eigen::Matrix<double, 1, N>& H_row) {
    if constexpr (N >= state::kFull) {
      const Eigen::RowVector3d H_v = H_row.template segment<3>(state::kVel.index);
      H_row.template segment<3>(state::kAtt.index) += H_v * skew(I_f);
      H_row.template segment<3>(state::kAccelBias.index) -= (t_now - t) * H_v * R_lb_now;
    }
    return p;
  };
  Eigen::Matrix<double, 1, N> H_prev, H_i, H_area = Eigen::Matrix<double, 1, N>::Zero();
  double t_prev = m.t0, area = 0.0;
  Eigen::Vector3d I_f = hist.carryIntegral(m.t0, tol);
  double p_prev = carried(m.t0, I_f, forwardSpeed<N>(frame, a, H_prev), H_prev);
  const auto add = [&](double t, double p) {
    area += 0.5 * (p + p_prev) * (t - t_prev);
    H_area += 0.5 * (H_i + H_prev) * (t - t_prev);
    t_prev = t;
    p_prev = p;
    H_prev = H_i;
  };
  for (int i = hist.size() - 1; i >= 0; --i) {
    const HistorySample& h = hist.fromNewest(i);
    if (h.state.t <= m.t0 + tol || h.state.t >= m.t1 - tol) continue;
    I_f -= h.f_ib_l * (h.state.t - t_prev);
    add(h.state.t, carried(h.state.t, I_f, forwardSpeed<N>(frame, h, H_i), H_i));
  }
  add(m.t1, carried(m.t1, hist.carryIntegral(m.t1, tol), forwardSpeed<N>(frame, b, H_i), H_i));
  predicted = area / (m.t1 - m.t0);
  H = H_area / (m.t1 - m.t0);
  if constexpr (L::kHasOdoScale) H(L::kOdoScale.index) = -predicted;
  toFilterCoordinates<N, 1>(ekf, b.state, H);
  return Status::kOk;
}

int odometerRestEvery(const IdleMotionConfig& idle, double speed, double dt_u) {
  return idle.atRest(speed) ? idle.restSpacing(dt_u) : 1;
}

template <int N>
OdometerUpdateReport updateOdometer(Ekf<N>& ekf, const OdometerConfig& c, const OdometerMeasurement& m,
                                    double interval) {
  OdometerUpdateReport rep;
  if (!ekf.initialised()) return rep;
  const double T = m.t1 - m.t0;
  if (!validConfig(c) || !std::isfinite(m.t0) || !std::isfinite(m.t1) || !std::isfinite(m.distance) ||
      !(T >= c.min_interval) || !(T <= c.max_interval)) {
    rep.status = Status::kBadInput;
    return rep;
  }
  ekf.flushCovariance();
  double predicted = 0.0;
  Eigen::Matrix<double, 1, N> H;
  rep.status = odometerMeasurement<N>(ekf, m, predicted, H);
  if (rep.status != Status::kOk) return rep;
  const double one_k = 1.0 + ekf.odometerScale();
  const double z = m.distance / (T * one_k);
  // White speed noise of the nominal interval, averaged over this one and faded at low speed, and
  // the counter's rounding at both ends (filter_config.hpp), whose variance depends on the
  // distance rolled (roundingVariance): taken at the filter's prediction of it with the
  // uncertainty of its speed and of the slip. Both divided by (1 + k_est). (A stopped car's
  // rocking, IdleMotionConfig, turns the wheels with it: the counter measures it, no noise.)
  const double sigma = c.sigma_speed * slipFade(predicted, c.slip_fade_speed);
  const double var_slip = sigma * sigma * c.nominal_interval / T;
  Eigen::Matrix<double, 1, 1> nu, R, R_u;
  nu(0) = predicted - z;
  const IdleMotionConfig& idle = ekf.config().idle;
  if (idle.atRest(predicted)) {
    // At rest (odometerRestEvery): a zero count's error is the creep, the rocking's mean over the
    // window (a Gauss-Markov process's, 2 (x - 1 + e^-x) / x^2 of its variance, x = T / tau),
    // weighted for the interval since the last applied window; an edge crossed, one pulse.
    const double x = T / idle.tau;
    const double var_mean = idle.variance(predicted) * (x > 1e-6 ? 2.0 * (x - 1.0 + std::exp(-x)) / (x * x) : 1.0);
    const double var_count = m.distance == 0.0 ? 0.0 : c.quantum * c.quantum / (T * T);
    const double var_white = (var_slip + var_count) / (one_k * one_k);
    R(0) = var_white + var_mean;
    R_u(0) = var_white + var_mean * std::max(1.0, 2.0 * idle.tau / std::max(T, interval));
  } else {
    const double var_speed = (H * ekf.covariance() * H.transpose())(0);
    const double sigma_d = T * one_k * std::sqrt(std::max(0.0, var_speed) + var_slip);
    const double var_q = roundingVariance(c.quantum, predicted * T * one_k, sigma_d) / (T * T);
    R(0) = (var_slip + var_q) / (one_k * one_k);
    R_u = R;
  }
  rep.innovation = nu(0);
  Innovation<N, 1> in;
  rep.status = updateInnovation<N, 1>(ekf, H, nu, R, R_u, c.gate_chi2, in);
  rep.S = in.S(0);
  rep.nis = in.nis;
  rep.accepted = rep.status == Status::kOk;
  return rep;
}

#define NAV_ODOMETER_INSTANTIATE(N)                                                                                 \
  template Status odometerMeasurement<N>(const Ekf<N>&, const OdometerMeasurement&, double&, Eigen::Matrix<double, 1, N>&); \
  template OdometerUpdateReport updateOdometer<N>(Ekf<N>&, const OdometerConfig&, const OdometerMeasurement&, double);
NAV_ODOMETER_INSTANTIATE(9)
NAV_ODOMETER_INSTANTIATE(15)
NAV_ODOMETER_INSTANTIATE(16)
NAV_ODOMETER_INSTANTIATE(17)
NAV_ODOMETER_INSTANTIATE(19)
NAV_ODOMETER_INSTANTIATE(18)
NAV_ODOMETER_INSTANTIATE(21)
NAV_ODOMETER_INSTANTIATE(24)
NAV_ODOMETER_INSTANTIATE(27)
NAV_ODOMETER_INSTANTIATE(33)
NAV_ODOMETER_INSTANTIATE(48)
#undef NAV_ODOMETER_INSTANTIATE

}  // namespace nav
