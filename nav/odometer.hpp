// Wheel odometer: the forward speed of a land vehicle from the distance its wheel-pulse counter
// rolled over an interval. The counter reads the distance the wheel rolled times (1 + k), k the
// scale factor (a tyre's effective radius against the nominal one the pulses are converted with:
// pressure, load, wear; 0.2-1 %), in whole pulses. The forward speed it gives is the mean over the
// interval, which a fast-turning or braking car is not at either end of it.
//
// Frames and point: those of the NHC (nhc.hpp): v = vehicle (right, forward, up), R_vb its
// mounting from the IMU's body frame, the constrained point (rear axle) at lever arm l_b; the
// odometer's speed is v_v.y there. Units SI.
//
// Measurement: z = distance / (T (1 + k_est)), T = t1 - t0; predicted: the trapezoidal mean over
// the filter's state history (state_history.hpp) of the point's forward speed from t0 to t1, so a
// braking car's mean speed is compared with a mean, not with the speed at t1 (2 m/s^2 over a
// 0.1 s interval: 0.1 m/s). Innovation nu = predicted - z = H dx + noise:
//   H_nav = the forward row of nhc.hpp's H (velocity, attitude, rate blocks), averaged with the
//           same trapezoid weights: the feedback moves every history sample by the same velocity
//           and attitude correction, so the mean's derivative is the mean of the rows;
//   H_k   = -predicted   (dk = k - k_est, error_state.hpp: z = (1 + dk) v + noise).
// The noise: filter_config.hpp, OdometerConfig.
// Flight code: fixed sizes, no heap, no exceptions; a failure is a Status.
#pragma once

#include "nav/ekf.hpp"

namespace nav {

// One interval of the counter: the distance it rolled over (t0, t1] (pulses times the nominal
// distance per pulse, signed with the direction of travel) [s, m].
struct OdometerMeasurement {
  double t0 = 0.0;
  double t1 = 0.0;
  double distance = 0.0;
};

struct OdometerUpdateReport {
  Status status = Status::kNotInitialised;
  double innovation = 0.0;  // predicted minus measured mean forward speed [m/s]
  double S = 0.0;           // its variance [m^2/s^2]
  double nis = 0.0;
  bool accepted = false;
};

// The predicted mean forward speed over (t0, t1] from the state history and H at t1 (standard
// coordinates). kFixTooOld / kFixInFuture when the history does not cover the interval.
template <int N>
Status odometerMeasurement(const Ekf<N>& ekf, const OdometerMeasurement& m, double& predicted, Eigen::Matrix<double, 1, N>& H);

// The variance [m^2] of the counter's rounding of a rolled distance d ~ N(mean, sigma^2) [m] in
// pulses of quantum q [m] from a uniform phase. Given d, with r = d mod q, the count is off by -r
// with probability 1 - r / q and by q - r with probability r / q: variance r (q - r), zero for a
// wheel that did not turn and q^2 / 6 on average over r. The update takes its expectation under
// the filter's own distribution of the distance (the state-dependent noise's E[R(x)]):
//   sigma < q / 2: the Gaussian moments of r (q - r) over each period within 8 sigma of the mean;
//   otherwise its Fourier series q^2 / 6 - (q^2 / pi^2) sum_k cos(2 pi k mean / q)
//     exp(-2 (pi k sigma / q)^2) / k^2, whose terms beyond the first few are below 1e-17.
// A stopped car's window then carries no rounding noise, as it does not; at speed it is q^2 / 6.
double roundingVariance(double q, double mean, double sigma);

// At rest, where a stopped car's rocking (IdleMotionConfig) has more than half its variance at the
// filter's speed, the wheel creeps by millimetres against pulses of centimetres: a count of zero
// then says the wheel rolled less than a pulse, and the reading's error is the creep itself, the
// rocking's mean over the window, correlated from one window to the next. The update takes that as
// its R (a nonzero count at rest, an edge crossed, one pulse's worth, (q / T)^2) and the windows
// are spaced as the NHC's and ZUPT's updates at rest (nhc.hpp): one in every returned number,
// ceil(2 tau / dt_u) with dt_u [s] between windows. 1 in motion and without rocking in the model.
int odometerRestEvery(const IdleMotionConfig& idle, double speed, double dt_u);

// One odometer update at the filter's current epoch (t1 at or before it, t0 within its history):
// P brought up to date, the chi-square gate at c.gate_chi2, the Joseph update and the feedback.
// Refused intervals (non-finite, outside [min_interval, max_interval]) are kBadInput; rejected or
// failed updates change nothing.
// interval [s]: at rest, the time since the last applied window the rocking is weighted for.
template <int N>
OdometerUpdateReport updateOdometer(Ekf<N>& ekf, const OdometerConfig& c, const OdometerMeasurement& m,
                                    double interval = 0.0);

}  // namespace nav
