#include "analysis/allan.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <source_location>
#include <stdexcept>
#include <string>
#include <utility>

#include <Eigen/Dense>
#include <boost/math/distributions/chi_squared.hpp>
#include <boost/math/distributions/normal.hpp>
#include <boost/math/tools/minima.hpp>

namespace analysis {
namespace {

[[noreturn]] void fail(const std::string& msg, std::source_location loc = std::source_location::current()) {
  throw std::runtime_error(std::string(loc.file_name()) + ":" + std::to_string(loc.line()) + ": " + msg);
}

// adev of flicker FM is sqrt(2 ln 2 / pi) B = 0.664 B (IEEE Std 952-1997 annex C).
const double kFlickerFloor = std::sqrt(2.0 * std::log(2.0) / 3.14159265358979323846);

// Local log-log slope of adev at each point (centred where both neighbours exist).
std::vector<double> localSlopes(const std::vector<AllanPoint>& p) {
  std::vector<double> s(p.size(), 0.0);
  if (p.size() < 2) return s;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const std::size_t a = i == 0 ? 0 : i - 1;
    const std::size_t b = i + 1 == p.size() ? i : i + 1;
    s[i] = std::log(p[b].adev / p[a].adev) / std::log(p[b].tau / p[a].tau);
  }
  return s;
}

SlopeFit fitSlope(const AllanDeviation& a, double slope, double tau_ref, double tau_min, double tau_max) {
  SlopeFit fit;
  const auto& p = a.points;
  std::size_t i0 = 0, i1 = 0;  // [i0, i1)
  if (tau_max > 0.0) {
    while (i0 < p.size() && p[i0].tau < tau_min * (1.0 - 1e-12)) ++i0;
    i1 = i0;
    while (i1 < p.size() && p[i1].tau <= tau_max * (1.0 + 1e-12)) ++i1;
  } else {
    // Longest run of points whose local slope is near the target; the first run on ties.
    const std::vector<double> s = localSlopes(p);
    std::size_t start = 0;
    for (std::size_t i = 0; i <= p.size(); ++i) {
      const bool ok = i < p.size() && std::abs(s[i] - slope) < 0.1 && p[i].adev > 0.0;
      if (!ok) {
        if (i - start > i1 - i0) {
          i0 = start;
          i1 = i;
        }
        start = i + 1;
      }
    }
  }
  double sw = 0.0, swy = 0.0;
  for (std::size_t i = i0; i < i1; ++i) {
    if (!(p[i].adev > 0.0)) continue;
    const double w = p[i].edf;  // Var(ln adev) ~ 1 / (2 edf)
    sw += w;
    swy += w * (std::log(p[i].adev) - slope * std::log(p[i].tau));
    ++fit.points;
  }
  if (fit.points == 0 || !(sw > 0.0)) return fit;
  fit.valid = true;
  fit.value = std::exp(swy / sw + slope * std::log(tau_ref));
  fit.tau_min = p[i0].tau;
  fit.tau_max = p[i1 - 1].tau;
  return fit;
}

// 1 - (1/(2x)) (3 - 4 e^-x + e^-2x) for x = T / T_c. It is x^2/3 - x^3/4 + ... and the direct form
// cancels at small x, so small x uses the series -(1/2) sum_{n>=3} (-1)^n (2^n - 4) x^(n-1) / n!.
double gmBracket(double x) {
  if (x > 0.1) return 1.0 - (3.0 - 4.0 * std::exp(-x) + std::exp(-2.0 * x)) / (2.0 * x);
  double term = x;  // x^(n-1) / n! for n = 2: x / 2, built up below
  term /= 2.0;
  double pow2 = 4.0;
  double sum = 0.0;
  for (int n = 3; n <= 30; ++n) {
    term *= x / n;
    pow2 *= 2.0;
    const double c = (n % 2 == 0 ? 1.0 : -1.0) * (pow2 - 4.0) * term;
    sum += c;
    if (std::abs(c) < 1e-18 * std::abs(sum)) break;
  }
  return -0.5 * sum;
}

struct LinearSolution {
  Eigen::Vector3d c = Eigen::Vector3d::Zero();  // (N^2, sigma^2, K^2)
  double cost = std::numeric_limits<double>::infinity();
};

// Non-negative weighted least squares by enumerating the active sets (at most 3 unknowns).
LinearSolution solveNonNegative(const Eigen::MatrixXd& A, const Eigen::VectorXd& b, int n_par) {
  LinearSolution best;
  for (int mask = 1; mask < (1 << n_par); ++mask) {
    std::vector<int> cols;
    for (int j = 0; j < n_par; ++j)
      if (mask & (1 << j)) cols.push_back(j);
    Eigen::MatrixXd As(A.rows(), static_cast<Eigen::Index>(cols.size()));
    for (std::size_t j = 0; j < cols.size(); ++j) As.col(static_cast<Eigen::Index>(j)) = A.col(cols[j]);
    const Eigen::VectorXd x = As.colPivHouseholderQr().solve(b);
    if ((x.array() < 0.0).any() || !x.allFinite()) continue;
    const double cost = (As * x - b).squaredNorm();
    if (cost < best.cost) {
      best.cost = cost;
      best.c.setZero();
      for (std::size_t j = 0; j < cols.size(); ++j) best.c[cols[j]] = x[static_cast<Eigen::Index>(j)];
    }
  }
  return best;
}

double avarWhiteGmRrw(const GaussMarkovFit& f, double tau);

// Gauss-Newton covariance of the joint fit (allan.hpp, fitWhiteGaussMarkov): columns of J are the
// derivatives of the relative residual sqrt(edf / 2) (model - AVAR_hat) / model with respect to
// the free parameters (N^2, sigma^2, K^2, ln T_c); a term at its zero bound is not free.
void jointCovariance(const std::vector<const AllanPoint*>& pts, int n_par, GaussMarkovFit& fit) {
  const double c[3] = {fit.white * fit.white, fit.sigma * fit.sigma, fit.rrw * fit.rrw};
  std::vector<int> free;  // 0..2: c[j], 3: ln T_c (free only with sigma)
  for (int j = 0; j < n_par; ++j)
    if (c[j] > 0.0) free.push_back(j);
  if (c[1] > 0.0) free.push_back(3);
  const auto rows = static_cast<Eigen::Index>(pts.size());
  const auto cols = static_cast<Eigen::Index>(free.size());
  if (rows <= cols || cols == 0) return;
  Eigen::MatrixXd J(rows, cols);
  constexpr double h = 1e-4;  // step in ln T_c for the central difference
  for (Eigen::Index i = 0; i < rows; ++i) {
    const double tau = pts[i]->tau;
    const double model = avarWhiteGmRrw(fit, tau);
    const double s = std::sqrt(0.5 * pts[i]->edf) / model;
    for (Eigen::Index k = 0; k < cols; ++k) {
      switch (free[static_cast<std::size_t>(k)]) {
        case 0: J(i, k) = s / tau; break;
        case 1: J(i, k) = s * avarGaussMarkov(1.0, fit.tau_c, tau); break;
        case 2: J(i, k) = s * tau / 3.0; break;
        default:
          J(i, k) = s * (avarGaussMarkov(fit.sigma, fit.tau_c * std::exp(h), tau) -
                         avarGaussMarkov(fit.sigma, fit.tau_c * std::exp(-h), tau)) / (2.0 * h);
      }
    }
  }
  const Eigen::MatrixXd info = J.transpose() * J;
  const Eigen::LDLT<Eigen::MatrixXd> ldlt(info);
  if (ldlt.info() != Eigen::Success || !(ldlt.vectorD().array() > 0.0).all()) return;
  const Eigen::MatrixXd cov0 = ldlt.solve(Eigen::MatrixXd::Identity(cols, cols));
  // Linearised, delta theta = sum_i g_i u_i with u_i = (AVAR_hat_i - model_i) / model_i, sd(u_i) =
  // 1 / sqrt(w_i) and g_i = (cov0 J^T)_i sqrt(w_i). The overlapping-ADEV points are correlated
  // (strongly so at long tau, where they share the few slowest clusters), so cov0 = (J^T W J)^-1
  // would be too small; Minkowski's inequality, sd(sum g_i u_i) <= sum |g_i| sd(u_i), bounds the
  // sd whatever the correlations are: sum_i |(cov0 J^T)_ki|. Scaled by the reduced chi-square if
  // above 1 (misfit).
  const double s2 = std::max(1.0, fit.cost / static_cast<double>(rows - cols));
  const Eigen::MatrixXd gain = cov0 * J.transpose();
  Eigen::VectorXd bound(cols);
  for (Eigen::Index k = 0; k < cols; ++k) bound[k] = std::sqrt(s2) * gain.row(k).cwiseAbs().sum();
  const Eigen::MatrixXd cov = bound.cwiseAbs2().asDiagonal();
  for (Eigen::Index k = 0; k < cols; ++k) {
    const double v = cov(k, k);
    if (!(v > 0.0) || !std::isfinite(v)) continue;
    const int j = free[static_cast<std::size_t>(k)];
    // ln x = ln(x^2) / 2, and sd(ln x^2) = sd(x^2) / x^2 to first order.
    const double sd = j == 3 ? std::sqrt(v) : 0.5 * std::sqrt(v) / c[j];
    (j == 0 ? fit.sd_ln_white : j == 1 ? fit.sd_ln_sigma : j == 2 ? fit.sd_ln_rrw : fit.sd_ln_tau_c) = sd;
  }
}

}  // namespace

double avarWhite(double N, double tau) { return N * N / tau; }
double avarRateRandomWalk(double K, double tau) { return K * K * tau / 3.0; }
double avarGaussMarkov(double sigma, double tau_c, double tau) {
  const double q = 2.0 * sigma * sigma / tau_c;
  return q * tau_c * tau_c / tau * gmBracket(tau / tau_c);
}

namespace {
double avarWhiteGmRrw(const GaussMarkovFit& f, double tau) {
  return avarWhite(f.white, tau) + avarGaussMarkov(f.sigma, f.tau_c, tau) + avarRateRandomWalk(f.rrw, tau);
}
}  // namespace

double overlappingAvar(std::span<const double> x, std::size_t m, double dt) {
  if (x.size() < 3 || m < 1 || 2 * m > x.size() - 1)
    fail("overlappingAvar: cluster size " + std::to_string(m) + " needs at least " + std::to_string(2 * m) +
         " samples, got " + std::to_string(x.size() < 1 ? 0 : x.size() - 1));
  const std::size_t n = x.size() - 1;
  const std::size_t terms = n - 2 * m + 1;
  double sum = 0.0;
  for (std::size_t k = 0; k < terms; ++k) {
    const double d = x[k + 2 * m] - 2.0 * x[k + m] + x[k];
    sum += d * d;
  }
  const double tau = static_cast<double>(m) * dt;
  return sum / (2.0 * tau * tau * static_cast<double>(terms));
}

double edfOverlapping(std::size_t n_phase, std::size_t m_in, EdfModel model) {
  // Howe, Allan, Barnes (1981), as tabulated in NIST SP 1065 table 5; N = phase points.
  const double N = static_cast<double>(n_phase), m = static_cast<double>(m_in);
  double edf = N - 1.0;
  switch (model) {
    case EdfModel::WhiteFm:
    case EdfModel::Auto:
      edf = (3.0 * (N - 1.0) / (2.0 * m) - 2.0 * (N - 2.0) / N) * 4.0 * m * m / (4.0 * m * m + 5.0);
      break;
    case EdfModel::FlickerFm:
      edf = m_in == 1 ? 2.0 * (N - 2.0) / (2.3 * N - 4.9) : 5.0 * N * N / (4.0 * m * (N + 3.0 * m));
      break;
    case EdfModel::RandomWalkFm:
      edf = (N - 2.0) / (m * (N - 3.0) * (N - 3.0)) * ((N - 1.0) * (N - 1.0) - 3.0 * m * (N - 1.0) + 4.0 * m * m);
      break;
  }
  return std::max(edf, 1.0);
}

AllanDeviation overlappingAllan(std::span<const double> rate, double dt, const AllanOptions& options) {
  if (!(dt > 0.0)) fail("overlappingAllan: dt must be > 0");
  if (rate.size() < 3) fail("overlappingAllan: need at least 3 samples, got " + std::to_string(rate.size()));
  if (options.points_per_decade < 1) fail("overlappingAllan: points_per_decade must be >= 1");
  if (!(options.confidence > 0.0 && options.confidence < 1.0)) fail("overlappingAllan: confidence must be in (0, 1)");
  const std::size_t n = rate.size();
  // The mean is removed before integrating: it cancels in the second differences, and without it
  // the integral of a large constant (gravity on an accelerometer) would eat the precision.
  const double mean = std::accumulate(rate.begin(), rate.end(), 0.0) / static_cast<double>(n);
  std::vector<double> x(n + 1, 0.0);
  for (std::size_t k = 0; k < n; ++k) x[k + 1] = x[k] + (rate[k] - mean) * dt;

  AllanDeviation out;
  out.dt = dt;
  out.n = n;
  const std::size_t m_max = (n - 1) / 2;
  std::size_t last = 0;
  const double step = 1.0 / options.points_per_decade;
  for (int j = 0;; ++j) {
    const auto m = static_cast<std::size_t>(std::llround(std::pow(10.0, j * step)));
    if (m > m_max) break;
    if (m == last) continue;
    last = m;
    AllanPoint p;
    p.m = m;
    p.tau = static_cast<double>(m) * dt;
    p.adev = std::sqrt(overlappingAvar(x, m, dt));
    out.points.push_back(p);
  }

  const std::vector<double> slopes = localSlopes(out.points);
  const double lo_p = 0.5 * (1.0 - options.confidence), hi_p = 1.0 - lo_p;
  for (std::size_t i = 0; i < out.points.size(); ++i) {
    AllanPoint& p = out.points[i];
    EdfModel model = options.edf_model;
    if (model == EdfModel::Auto) {
      const double mu = 2.0 * slopes[i];  // AVAR ~ tau^mu: -1 white FM, 0 flicker FM, +1 random-walk FM
      model = mu < -0.5 ? EdfModel::WhiteFm : (mu < 0.5 ? EdfModel::FlickerFm : EdfModel::RandomWalkFm);
    }
    p.edf = edfOverlapping(n + 1, p.m, model);
    const boost::math::chi_squared chi2(p.edf);
    const double avar = p.adev * p.adev;
    p.adev_lo = std::sqrt(avar * p.edf / boost::math::quantile(chi2, hi_p));
    p.adev_hi = std::sqrt(avar * p.edf / boost::math::quantile(chi2, lo_p));
  }
  return out;
}

SlopeFit fitRandomWalk(const AllanDeviation& a, double tau_min, double tau_max) {
  return fitSlope(a, -0.5, 1.0, tau_min, tau_max);
}

SlopeFit fitRateRandomWalk(const AllanDeviation& a, double tau_min, double tau_max) {
  return fitSlope(a, 0.5, 3.0, tau_min, tau_max);
}

BiasInstability fitBiasInstability(const AllanDeviation& a) {
  // Only points averaged over at least 10 independent clusters: the last few points of a record
  // scatter widely and would fake a minimum.
  BiasInstability b;
  for (const AllanPoint& p : a.points) {
    if (p.m * 10 > a.n || !(p.adev > 0.0)) continue;
    if (!b.valid || p.adev < b.adev_min) {
      b.valid = true;
      b.adev_min = p.adev;
      b.tau = p.tau;
    }
  }
  b.value = b.adev_min / kFlickerFloor;
  return b;
}

GaussMarkovFit fitWhiteGaussMarkov(const AllanDeviation& a, const GaussMarkovFitOptions& options) {
  GaussMarkovFit fit;
  std::vector<const AllanPoint*> pts;
  for (const AllanPoint& p : a.points) {
    if (p.tau < options.tau_min * (1.0 - 1e-12)) continue;
    if (options.tau_max > 0.0 && p.tau > options.tau_max * (1.0 + 1e-12)) continue;
    if (p.adev > 0.0) pts.push_back(&p);
  }
  const int n_par = options.include_rrw ? 3 : 2;
  if (static_cast<int>(pts.size()) <= n_par) return fit;
  const auto rows = static_cast<Eigen::Index>(pts.size());

  Eigen::VectorXd denom(rows), sqrt_w(rows);
  for (Eigen::Index i = 0; i < rows; ++i) {
    denom[i] = pts[i]->adev * pts[i]->adev;
    sqrt_w[i] = std::sqrt(0.5 * pts[i]->edf);
  }
  auto solveAt = [&](double tau_c) {
    Eigen::MatrixXd A(rows, n_par);
    Eigen::VectorXd b(rows);
    for (Eigen::Index i = 0; i < rows; ++i) {
      const double tau = pts[i]->tau;
      const double s = sqrt_w[i] / denom[i];
      A(i, 0) = s / tau;
      A(i, 1) = s * avarGaussMarkov(1.0, tau_c, tau);
      if (n_par == 3) A(i, 2) = s * tau / 3.0;
      b[i] = s * pts[i]->adev * pts[i]->adev;
    }
    return solveNonNegative(A, b, n_par);
  };

  const double lo = std::log(pts.front()->tau / 10.0), hi = std::log(pts.back()->tau * 10.0);
  double best_log_tc = lo;
  for (int pass = 0; pass < 3; ++pass) {
    constexpr int kGrid = 80;
    int best_i = 0;
    double best_cost = std::numeric_limits<double>::infinity();
    for (int i = 0; i <= kGrid; ++i) {
      const double c = solveAt(std::exp(lo + (hi - lo) * i / kGrid)).cost;
      if (c < best_cost) {
        best_cost = c;
        best_i = i;
      }
    }
    const double a0 = lo + (hi - lo) * std::max(best_i - 1, 0) / kGrid;
    const double a1 = lo + (hi - lo) * std::min(best_i + 1, kGrid) / kGrid;
    const auto r = boost::math::tools::brent_find_minima([&](double lt) { return solveAt(std::exp(lt)).cost; },
                                                         a0, a1, std::numeric_limits<double>::digits / 2);
    best_log_tc = r.first;
    const LinearSolution sol = solveAt(std::exp(best_log_tc));
    fit.white = std::sqrt(sol.c[0]);
    fit.sigma = std::sqrt(sol.c[1]);
    fit.rrw = n_par == 3 ? std::sqrt(sol.c[2]) : 0.0;
    fit.tau_c = std::exp(best_log_tc);
    fit.cost = sol.cost;
    // Next pass: relative residuals with respect to the model instead of the noisy estimate.
    for (Eigen::Index i = 0; i < rows; ++i) {
      const double tau = pts[i]->tau;
      const double model = avarWhite(fit.white, tau) + avarGaussMarkov(fit.sigma, fit.tau_c, tau) +
                           avarRateRandomWalk(fit.rrw, tau);
      if (model > 0.0) denom[i] = model;
    }
  }
  fit.valid = std::isfinite(fit.cost) && fit.sigma > 0.0;
  fit.points = pts.size();
  if (fit.valid) jointCovariance(pts, n_par, fit);
  return fit;
}

Interval deviationInterval(double value, double edf, double confidence) {
  if (!(edf > 0.0)) fail("deviationInterval: edf must be > 0, got " + std::to_string(edf));
  if (!(confidence > 0.0 && confidence < 1.0)) fail("deviationInterval: confidence must be in (0, 1)");
  const boost::math::chi_squared chi2(edf);
  const double lo_p = 0.5 * (1.0 - confidence);
  return {value * std::sqrt(edf / boost::math::quantile(chi2, 1.0 - lo_p)),
          value * std::sqrt(edf / boost::math::quantile(chi2, lo_p))};
}

double gaussMarkovPeakRatio() {
  static const double ratio = boost::math::tools::brent_find_minima(
                                  [](double x) { return -avarGaussMarkov(1.0, 1.0, x); }, 0.5, 5.0,
                                  std::numeric_limits<double>::digits / 2)
                                  .first;
  return ratio;
}

namespace {

// The curve point with tau in [tau_min, tau_max] nearest tau_ref on a log scale.
const AllanPoint* nearestPoint(const AllanDeviation& a, double tau_ref, double tau_min, double tau_max) {
  const AllanPoint* best = nullptr;
  for (const AllanPoint& p : a.points) {
    if (p.tau < tau_min * (1.0 - 1e-12) || p.tau > tau_max * (1.0 + 1e-12)) continue;
    if (!best || std::abs(std::log(p.tau / tau_ref)) < std::abs(std::log(best->tau / tau_ref))) best = &p;
  }
  return best;
}

NoiseTerm termAt(const AllanDeviation& a, double value, const AllanPoint& p, EdfModel model, double confidence) {
  NoiseTerm t;
  t.valid = true;
  t.value = value;
  t.tau = p.tau;
  t.edf = edfOverlapping(a.n + 1, p.m, model);
  t.interval = deviationInterval(value, t.edf, confidence);
  return t;
}

NoiseTerm lineTerm(const AllanDeviation& a, const SlopeFit& fit, double tau_ref, EdfModel model, double confidence) {
  if (!fit.valid) return {};
  const AllanPoint* p = nearestPoint(a, tau_ref, fit.tau_min, fit.tau_max);
  if (!p) return {};
  NoiseTerm t = termAt(a, fit.value, *p, model, confidence);
  // The line is an edf-weighted mean of ln adev over its points, which are correlated; by
  // Minkowski's inequality its sd is at most the weighted mean of the points' sds, 1 / sqrt(2 edf_i),
  // whatever the correlations, i.e. its edf is at least (sum w_i)^2 / (2 (sum w_i / sqrt(2 edf_i))^2).
  // The interval takes the smaller of that and the reading point's edf.
  double sw = 0.0, swsd = 0.0;
  for (const AllanPoint& q : a.points) {
    if (q.tau < fit.tau_min * (1.0 - 1e-12) || q.tau > fit.tau_max * (1.0 + 1e-12) || !(q.adev > 0.0)) continue;
    sw += q.edf;
    swsd += q.edf / std::sqrt(2.0 * edfOverlapping(a.n + 1, q.m, model));
  }
  if (sw > 0.0 && swsd > 0.0) {
    const double sd = swsd / sw;
    const double edf_line = 1.0 / (2.0 * sd * sd);
    if (edf_line < t.edf) {
      t.edf = edf_line;
      t.interval = deviationInterval(fit.value, t.edf, confidence);
    }
  }
  t.tau_min = fit.tau_min;
  t.tau_max = fit.tau_max;
  return t;
}

// The wider, on each side, of the term's chi-square interval and the joint fit's log-normal one,
// value * exp(+-z sd_ln) (allan.hpp).
void widenByJointFit(NoiseTerm& t, double sd_ln, double confidence) {
  if (!t.valid || !(sd_ln > 0.0)) return;
  const double z = boost::math::quantile(boost::math::normal(), 0.5 * (1.0 + confidence));
  const Interval g{t.value * std::exp(-z * sd_ln), t.value * std::exp(z * sd_ln)};
  if (g.lo < t.interval.lo || g.hi > t.interval.hi) t.sd_ln = sd_ln;
  t.interval.lo = std::min(t.interval.lo, g.lo);
  t.interval.hi = std::max(t.interval.hi, g.hi);
}

// Range of the points where one term of the fitted model makes at least `share` of the model AVAR.
std::pair<double, double> dominatedRange(const AllanDeviation& a, const GaussMarkovFit& m, int term, double share) {
  double lo = 0.0, hi = 0.0;
  for (const AllanPoint& p : a.points) {
    const double w = avarWhite(m.white, p.tau), g = avarGaussMarkov(m.sigma, m.tau_c, p.tau),
                 k = avarRateRandomWalk(m.rrw, p.tau);
    const double part = term == 0 ? w : k;
    if (part > 0.0 && part >= share * (w + g + k)) {
      if (lo == 0.0) lo = p.tau;
      hi = p.tau;
    }
  }
  return {lo, hi};
}

}  // namespace

AxisNoiseFit fitNoiseTerms(const AllanDeviation& a, const AxisFitOptions& options) {
  if (a.points.empty()) fail("fitNoiseTerms: the Allan curve has no points");
  AxisNoiseFit f;
  GaussMarkovFitOptions gm_options;
  gm_options.include_rrw = true;
  f.joint = fitWhiteGaussMarkov(a, gm_options);

  // The IEEE lines go through the points where their term dominates the jointly fitted AVAR, so
  // the other terms bias a line by well under its interval: >= 97 % for the -1/2 line (local
  // slope within 0.015), whose short-tau points have so many degrees of freedom that a small leak
  // would show; >= 90 % for the +1/2 line (slope within 0.05), whose few long-tau points a
  // stricter share would leave almost empty. Without a joint fit: the longest run of points whose
  // local slope is within 0.1 of the line's.
  SlopeFit rw, rrw;
  if (f.joint.valid) {
    const auto [w0, w1] = dominatedRange(a, f.joint, 0, 0.97);
    if (w1 > 0.0) rw = fitRandomWalk(a, w0, w1);
    const auto [k0, k1] = dominatedRange(a, f.joint, 2, 0.90);
    if (k1 > 0.0) rrw = fitRateRandomWalk(a, k0, k1);
  } else {
    rw = fitRandomWalk(a);
    rrw = fitRateRandomWalk(a);
  }
  f.random_walk = lineTerm(a, rw, 1.0, EdfModel::WhiteFm, options.confidence);
  f.rate_random_walk = lineTerm(a, rrw, 3.0, EdfModel::RandomWalkFm, options.confidence);
  if (f.joint.valid && f.rate_random_walk.valid && f.joint.rrw > 0.0) {
    // The joint K with the +1/2 line's point interval, then both widened by the joint covariance:
    // the line reads the same points as the joint fit but ignores the GM tail, so it is not known
    // better than the joint estimate.
    const AllanPoint* p = nearestPoint(a, f.rate_random_walk.tau, f.rate_random_walk.tau, f.rate_random_walk.tau);
    f.joint_rrw = termAt(a, f.joint.rrw, *p, EdfModel::RandomWalkFm, options.confidence);
    f.joint_rrw.tau_min = a.points.front().tau;
    f.joint_rrw.tau_max = a.points.back().tau;
    widenByJointFit(f.joint_rrw, f.joint.sd_ln_rrw, options.confidence);
  }
  if (f.joint.valid) widenByJointFit(f.rate_random_walk, f.joint.sd_ln_rrw, options.confidence);

  const BiasInstability b = fitBiasInstability(a);
  if (b.valid) {
    const AllanPoint* p = nearestPoint(a, b.tau, b.tau, b.tau);
    if (p) {
      f.bias_floor = termAt(a, b.value, *p, EdfModel::FlickerFm, options.confidence);
      f.bias_floor.tau_min = f.bias_floor.tau_max = b.tau;
    }
  }

  if (f.joint.valid) {
    const double tau_peak = gaussMarkovPeakRatio() * f.joint.tau_c;
    const AllanPoint* p = nearestPoint(a, tau_peak, 0.0, std::numeric_limits<double>::infinity());
    f.gm_sigma = termAt(a, f.joint.sigma, *p, EdfModel::FlickerFm, options.confidence);
    f.gm_sigma.tau_min = a.points.front().tau;
    f.gm_sigma.tau_max = a.points.back().tau;
    widenByJointFit(f.gm_sigma, f.joint.sd_ln_sigma, options.confidence);
  }
  return f;
}

}  // namespace analysis
