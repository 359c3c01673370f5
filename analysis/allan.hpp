// Overlapping Allan deviation of a sampled rate series, with confidence intervals and the fits
// used to read inertial-sensor noise parameters off it (IEEE Std 952-1997 annex C; NIST SP 1065).
//
// Input: y_k, the average rate over consecutive intervals of length dt (a gyro's rad/s, an
// accelerometer's m/s^2, or anything else: the deviation has the unit of y). For cluster size m
// (tau = m dt) with the integrated series x_k = dt sum_{i<k} y_i,
//   AVAR(tau) = 1 / (2 tau^2 (n - 2m + 1)) sum_{k=0}^{n-2m} (x_{k+2m} - 2 x_{k+m} + x_k)^2,
// O(n) per tau from the cumulative sum. Cluster sizes are log-spaced integers up to (n - 1) / 2.
//
// Confidence intervals: AVAR * edf / chi2 is chi-square with edf degrees of freedom (Boost.Math
// quantiles), with Howe's simple edf approximations for overlapping AVAR (NIST SP 1065, table 5)
// for white, flicker or random-walk FM, or chosen per point from the local slope of the curve.
//
// Fits (noise terms in the IMU sense; units of y times sqrt(s), y, y / sqrt(s)):
//   random walk (ARW / VRW) N: slope -1/2 line, N = adev at tau = 1 s      (AVAR = N^2 / tau)
//   bias instability B:        flat minimum of adev / 0.664 (flicker floor, sqrt(2 ln 2 / pi) B)
//   rate random walk K:        slope +1/2 line, K = adev at tau = 3 s      (AVAR = K^2 tau / 3)
//   white + first-order Gauss-Markov (N, sigma, T_c) [+ K]: weighted least squares of the exact
//     AVAR_GM(T) = (q T_c^2 / T) [1 - (T_c / 2T)(3 - 4 e^{-T/T_c} + e^{-2T/T_c})], q = 2 sigma^2 / T_c.
#pragma once

#include <cstddef>
#include <span>
#include <vector>

namespace analysis {

// The noise type assumed for the equivalent degrees of freedom of each point.
enum class EdfModel { WhiteFm, FlickerFm, RandomWalkFm, Auto };

struct AllanOptions {
  int points_per_decade = 10;
  double confidence = 0.683;  // two-sided probability of the interval [adev_lo, adev_hi]
  EdfModel edf_model = EdfModel::WhiteFm;
};

struct AllanPoint {
  std::size_t m = 0;   // cluster size [samples]
  double tau = 0.0;    // [s]
  double adev = 0.0;
  double adev_lo = 0.0, adev_hi = 0.0;  // confidence interval
  double edf = 0.0;
};

struct AllanDeviation {
  double dt = 0.0;
  std::size_t n = 0;  // number of rate samples
  std::vector<AllanPoint> points;
};

// Throws std::runtime_error if dt <= 0 or fewer than 3 samples.
AllanDeviation overlappingAllan(std::span<const double> rate, double dt, const AllanOptions& options = {});

// Overlapping AVAR at one cluster size m, from the integrated series x (size n + 1, x[0] = 0).
double overlappingAvar(std::span<const double> x, std::size_t m, double dt);

// Howe's edf for overlapping AVAR with n_phase phase points at cluster size m.
double edfOverlapping(std::size_t n_phase, std::size_t m, EdfModel model);

// Closed-form AVAR of the noise terms.
double avarWhite(double N, double tau);
double avarRateRandomWalk(double K, double tau);
double avarGaussMarkov(double sigma, double tau_c, double tau);

struct SlopeFit {
  bool valid = false;
  double value = 0.0;                 // N (slope -1/2) or K (slope +1/2)
  double tau_min = 0.0, tau_max = 0.0;  // range used
  std::size_t points = 0;
};

// Fixed-slope line through the points with tau in [tau_min, tau_max], weighted by edf. With
// tau_max <= 0 the range is chosen automatically: the longest run of points whose local log-log
// slope is within 0.1 of the target.
SlopeFit fitRandomWalk(const AllanDeviation& a, double tau_min = 0.0, double tau_max = 0.0);
SlopeFit fitRateRandomWalk(const AllanDeviation& a, double tau_min = 0.0, double tau_max = 0.0);

struct BiasInstability {
  bool valid = false;
  double value = 0.0;  // B = adev_min / 0.664
  double tau = 0.0;    // where the minimum is
  double adev_min = 0.0;
};
BiasInstability fitBiasInstability(const AllanDeviation& a);

struct GaussMarkovFitOptions {
  double tau_min = 0.0, tau_max = 0.0;  // points used (tau_max <= 0: all)
  bool include_rrw = false;             // fit a rate-random-walk term as well
};

struct GaussMarkovFit {
  bool valid = false;
  double white = 0.0;  // N
  double sigma = 0.0;  // GM steady-state sigma
  double tau_c = 0.0;  // GM correlation time [s]
  double rrw = 0.0;    // K (0 unless include_rrw)
  double cost = 0.0;   // weighted sum of squared relative residuals at the solution
  std::size_t points = 0;
  // Standard deviations of ln N, ln sigma, ln K, ln T_c from the Gauss-Newton covariance of the
  // fit (jointCovariance in allan.cpp); 0 where a term sits on its bound (zero) or the
  // information matrix is singular, i.e. where no such interval is available.
  double sd_ln_white = 0.0, sd_ln_sigma = 0.0, sd_ln_rrw = 0.0, sd_ln_tau_c = 0.0;
};

// Weighted least squares on the relative AVAR residuals (weight edf / 2, the inverse variance of
// AVAR_hat / AVAR): linear non-negative least squares in (N^2, sigma^2, K^2) for each T_c, with T_c
// found by a grid search refined by Brent's method; the denominators are re-taken from the model
// (two passes) so the estimate is not pulled down by noisy low points.
// Parameter uncertainty (sd_ln_*), linearised at the solution (Gauss-Newton): delta theta =
// (J^T W J)^-1 J^T W u in (N^2, sigma^2, K^2, ln T_c), J the Jacobian of the relative model AVAR,
// W = edf / 2, u_i = AVAR_hat_i / model_i - 1 with sd(u_i) = sqrt(2 / edf_i). Overlapping-ADEV
// points are correlated (at long tau they share the same few slow clusters), so the usual
// (J^T W J)^-1 is too small (on the test's records by 2.3x in sd for K, even after counting one
// independent point per octave). Instead each sd is Minkowski's bound sd(sum g_i u_i) <=
// sum |g_i| sd(u_i), which holds whatever the correlations are (conservative; exact for fully
// correlated points), scaled by the reduced chi-square where that exceeds 1 (misfit).
GaussMarkovFit fitWhiteGaussMarkov(const AllanDeviation& a, const GaussMarkovFitOptions& options = {});

// ---- The noise terms of one sensor axis, each with its confidence interval ----
//
// Confidence of a read-off term: the term is a deviation read at one cluster size, so it carries
// that ADEV estimate's chi-square interval, value * sqrt(edf / chi2_{(1+p)/2}) .. value *
// sqrt(edf / chi2_{(1-p)/2}), with the edf of Howe's formula (edfOverlapping) for the noise type
// the term stands for: white FM at the -1/2 line, flicker FM at the floor and at the GM peak,
// random-walk FM at the +1/2 line. The lines go through the points where their term makes most of
// the jointly fitted AVAR (>= 97 % for -1/2, >= 90 % for +1/2; see allan.cpp), and a line's
// interval is that of its point nearest the IEEE reading tau (1 s, 3 s): for the -1/2 line the
// 1 s point or the end of its run, for the +1/2 line the first (best-determined) point of its run.
// The single-point interval does not see the trade-off between the GM tail and the rate random
// walk in the joint fit, nor that a line averages correlated points, some far noisier than the
// reading point: on 200 synthetic 8 h records (tests/analysis/test_allan_cmd.cpp's terms, seeds
// 1000-1199) at 1 - 0.01/30 it held N always but missed the +1/2 line's K 16 times, the joint K
// 2 times and sigma 16 times in 1200 axes (29 of 200 records with a miss), against the 0.4
// misses per check the nominal level predicts. Hence:
//  - a line (an edf-weighted mean of ln adev over its correlated points, weights w_i) has at least
//    edf (sum w_i)^2 / (sum w_i / sqrt(edf_i))^2 by Minkowski's inequality, whatever the
//    correlations; its interval uses the smaller of that and the reading point's edf;
//  - K (the line's and the joint fit's) and the GM sigma also get the joint fit's interval
//    value * exp(+-z sd_ln) (z the normal quantile of the confidence; fitWhiteGaussMarkov) and
//    report the wider of the two on each side.
// Both are bounds, not exact: linearisation, and the log-normal / chi-square shapes. Measured with
// them on the same 1200 axes: 0 misses on every check (0 of 200 records); the empirical sd of
// ln(estimate / truth) against the mean sd the intervals imply: joint K 0.174 vs 0.229, line K
// 0.237 vs 0.277, sigma 0.040 vs 0.071, i.e. conservative, most for sigma.

// value * [sqrt(edf / chi2_hi), sqrt(edf / chi2_lo)] for a two-sided probability `confidence`.
struct Interval {
  double lo = 0.0, hi = 0.0;
};
Interval deviationInterval(double value, double edf, double confidence);

struct NoiseTerm {
  bool valid = false;
  double value = 0.0;               // units of y sqrt(s) (N), y (B, sigma), y / sqrt(s) (K)
  Interval interval;                // at AxisFitOptions::confidence
  double tau = 0.0;                 // cluster time whose edf sets the interval [s]
  double edf = 0.0;                 // of the chi-square interval (a line's may be below its point's)
  double tau_min = 0.0, tau_max = 0.0;  // points the term was read from [s]
  double sd_ln = 0.0;  // sd of ln(value) from the joint fit's covariance, if it widened the interval
};

struct AxisFitOptions {
  double confidence = 0.683;  // two-sided probability of every NoiseTerm::interval
};

struct AxisNoiseFit {
  NoiseTerm random_walk;        // N (ARW / VRW): slope -1/2 line at tau = 1 s (IEEE Std 952)
  NoiseTerm bias_floor;         // B: minimum adev / 0.664 (IEEE Std 952 flicker floor)
  NoiseTerm rate_random_walk;   // K: slope +1/2 line at tau = 3 s (IEEE Std 952)
  // White + first-order Gauss-Markov + rate random walk fitted jointly (fitWhiteGaussMarkov):
  // the sensor model of sim/imu_model.hpp and of the filter, hence the source of a profile.
  GaussMarkovFit joint;
  // The joint fit's K with the interval of the +1/2 line's point widened by the joint covariance.
  NoiseTerm joint_rrw;
  // The joint fit's GM sigma with the interval of the ADEV at the GM peak (T = 1.89 tau_c, where
  // adev_GM = 0.6174 sigma and sigma shows itself most).
  NoiseTerm gm_sigma;
};

// Every fit above for one axis. Throws std::runtime_error if the curve has no points.
AxisNoiseFit fitNoiseTerms(const AllanDeviation& a, const AxisFitOptions& options = {});

// T / tau_c at which the Allan deviation of a first-order Gauss-Markov process peaks (1.8926).
double gaussMarkovPeakRatio();

}  // namespace analysis
