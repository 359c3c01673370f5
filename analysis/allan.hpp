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
};

// Weighted least squares on the relative AVAR residuals (weight edf / 2, the inverse variance of
// AVAR_hat / AVAR): linear non-negative least squares in (N^2, sigma^2, K^2) for each T_c, with T_c
// found by a grid search refined by Brent's method; the denominators are re-taken from the model
// (two passes) so the estimate is not pulled down by noisy low points.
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
// What these intervals do not cover: another term leaking into a line's range, and the trade-off
// between the GM tail and the rate random walk in the joint fit. On 80 synthetic 8 h records
// (tests/analysis/test_allan_cmd.cpp's terms) at 1 - 0.01/30 they held N always, but missed K
// 5 times and sigma 2 times in 480 axes, against the 0.16 misses the nominal level predicts.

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
  double edf = 0.0;
  double tau_min = 0.0, tau_max = 0.0;  // points the term was read from [s]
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
  // The joint fit's GM sigma with the interval of the ADEV at the GM peak (T = 1.89 tau_c, where
  // adev_GM = 0.6174 sigma and sigma shows itself most).
  NoiseTerm gm_sigma;
};

// Every fit above for one axis. Throws std::runtime_error if the curve has no points.
AxisNoiseFit fitNoiseTerms(const AllanDeviation& a, const AxisFitOptions& options = {});

// T / tau_c at which the Allan deviation of a first-order Gauss-Markov process peaks (1.8926).
double gaussMarkovPeakRatio();

}  // namespace analysis
