// A short history of the filter's nominal solution, so that a GPS fix can be compared with the
// solution at its time of validity rather than at its (later) arrival.
//
// A receiver time-tags its fix at the measurement epoch, but the fix reaches the filter tens to
// hundreds of milliseconds later (computation and the serial link: 100-200 ms for u-blox NEO-6
// class receivers at 1 Hz). At 30 m/s, 200 ms is 6 m of position. The filter keeps the last K IMU
// epochs of the nominal state (position, velocity, attitude) with the compensated rate and specific
// force of the sample that ended there; Ekf::updateGps interpolates it at fix.t, forms the
// innovation there and refers the measurement matrix to the current time through the transition
// matrix (gps_update.cpp). Corrections fed back into the current state are carried into the
// history too, so that a later fix older than an update sees the corrected solution.
//
// Frames and units as nav_state.hpp: lat, lon [rad], h [m], v_l ENU [m/s], q_lb body -> l,
// omega_ib_b [rad/s] and f_ib_b [m/s^2] in the body frame, f_ib_l in l.
// Flight code: a fixed-size ring, no heap; K = 64 samples hold 1.28 s at 50 Hz (10 KiB).
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "nav/nav_state.hpp"

namespace nav {

struct HistorySample {
  NavState state;                                    // nominal solution at state.t
  Eigen::Vector3d omega_ib_b = Eigen::Vector3d::Zero();  // compensated rate of the sample ending at t [rad/s]
  Eigen::Vector3d f_ib_b = Eigen::Vector3d::Zero();      // compensated specific force, body [m/s^2]
  Eigen::Vector3d f_ib_l = Eigen::Vector3d::Zero();      // the same in l [m/s^2]
};

enum class HistoryLookup {
  kOk,
  kTooOld,    // before the oldest sample the ring still holds
  kInFuture,  // after the newest sample (the caller has not propagated up to it)
};

template <int K>
class StateHistory {
 public:
  static_assert(K >= 2, "interpolation needs two samples");
  static constexpr int kCapacity = K;

  void clear() { size_ = 0; head_ = 0; }
  int size() const { return size_; }
  // i = 0 is the newest sample, size() - 1 the oldest.
  const HistorySample& fromNewest(int i) const { return ring_[index(i)]; }
  HistorySample& fromNewest(int i) { return ring_[index(i)]; }
  const HistorySample& newest() const { return fromNewest(0); }

  void push(const HistorySample& s) {
    head_ = (head_ + 1) % K;
    ring_[head_] = s;
    if (size_ < K) ++size_;
  }

  // The solution at time t, interpolated between the two samples around it: linearly in position
  // and velocity, by slerp in attitude; rate and forces are those of the sample that contains t (a
  // sample's rate is its mean over the interval ending at its time). t within tol of a sample is
  // that sample. Returns kTooOld or kInFuture (out unchanged) when t is outside the ring.
  HistoryLookup at(double t, double tol, HistorySample& out) const {
    if (size_ == 0) return HistoryLookup::kInFuture;
    const HistorySample& newest_s = newest();
    if (t > newest_s.state.t + tol) return HistoryLookup::kInFuture;
    if (t >= newest_s.state.t - tol) {
      out = newest_s;
      return HistoryLookup::kOk;
    }
    for (int i = 1; i < size_; ++i) {
      const HistorySample& a = fromNewest(i);      // older
      const HistorySample& b = fromNewest(i - 1);  // newer
      if (t >= a.state.t - tol) {
        if (t <= a.state.t + tol) {
          out = a;
          out.omega_ib_b = b.omega_ib_b;  // the interval (a, b] is the one after a
          out.f_ib_b = b.f_ib_b;
          out.f_ib_l = b.f_ib_l;
          return HistoryLookup::kOk;
        }
        const double u = (t - a.state.t) / (b.state.t - a.state.t);
        out = b;
        out.state.t = t;
        out.state.lat = a.state.lat + u * (b.state.lat - a.state.lat);
        out.state.lon = a.state.lon + u * std::remainder(b.state.lon - a.state.lon, 2.0 * std::numbers::pi);
        out.state.h = a.state.h + u * (b.state.h - a.state.h);
        out.state.v_l = a.state.v_l + u * (b.state.v_l - a.state.v_l);
        out.state.q_lb = a.state.q_lb.slerp(u, b.state.q_lb).normalized();
        return HistoryLookup::kOk;
      }
    }
    return HistoryLookup::kTooOld;
  }

  // The integral over (t, newest] of the specific force in l [m/s], each sample's interval (the
  // one ending at it) at that sample's value: the velocity error at t is the newest's carried
  // back through the dominant terms of F, dv + I_f x eps - (newest - t) R_lb db_a (the feedback
  // moves the history so, ekf.cpp, and the odometer's window mean takes it, odometer.cpp).
  Eigen::Vector3d carryIntegral(double t, double tol) const {
    Eigen::Vector3d I_f = Eigen::Vector3d::Zero();
    for (int j = 0; j + 1 < size_; ++j) {
      const HistorySample& s = fromNewest(j);
      if (s.state.t <= t + tol) break;
      I_f += s.f_ib_l * (s.state.t - std::max(t, fromNewest(j + 1).state.t));
    }
    return I_f;
  }

  // Mean compensated specific force (l and b) and rate over the samples after time t (by more
  // than tol, so that a t one rounding before a sample does not take that sample's interval in),
  // for the transition matrix from t to the newest sample. Falls back to the newest sample's values.
  void meanInputsSince(double t, double tol, Eigen::Vector3d& f_l, Eigen::Vector3d& omega_b, Eigen::Vector3d& f_b) const {
    f_l.setZero();
    omega_b.setZero();
    f_b.setZero();
    int n = 0;
    for (int i = 0; i < size_ && fromNewest(i).state.t > t + tol; ++i, ++n) {
      f_l += fromNewest(i).f_ib_l;
      omega_b += fromNewest(i).omega_ib_b;
      f_b += fromNewest(i).f_ib_b;
    }
    if (n == 0) {
      f_l = newest().f_ib_l;
      omega_b = newest().omega_ib_b;
      f_b = newest().f_ib_b;
      return;
    }
    f_l /= n;
    omega_b /= n;
    f_b /= n;
  }

 private:
  int index(int i) const { return ((head_ - i) % K + K) % K; }

  std::array<HistorySample, K> ring_{};
  int head_ = 0;
  int size_ = 0;
};

}  // namespace nav
