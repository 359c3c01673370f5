// The land-vehicle aids' schedule, shared by the Monte Carlo trial and the replay: after every IMU
// sample the stop detector takes the sample and, for a window it calls stationary, the zero-velocity
// and zero-rate update runs (zupt.hpp); every nhc.every_samples samples the non-holonomic constraint
// (nhc.hpp), except while the last window's ZUPT holds the velocity; the wheel odometer's readings
// summed over odometer.window and applied as one update, the reading after each window left out
// (odometer.hpp, "Windows"). At rest each aid's updates are spaced by the rocking's correlation
// (IdleMotionConfig::restSpacing, filter_config.hpp). Which of them run is the
// filter's configuration (nhc.on, zupt.on, odometer.on). What they did is counted, so none is silent,
// and the last of each is kept for the caller's statistics and solution rows.
// Flight code: fixed sizes, no heap, no exceptions.
#pragma once

#include <cmath>
#include <cstdint>

#include "nav/ekf.hpp"
#include "nav/nhc.hpp"
#include "nav/odometer.hpp"
#include "nav/zupt.hpp"

namespace nav {

struct LandAidCounts {
  std::uint64_t nhc_updates = 0, nhc_rejections = 0;    // rejected: gated out or refused
  std::uint64_t windows = 0, stationary_windows = 0;    // the stop detector's verdicts
  std::uint64_t zupt_refusals = 0;                      // stationary windows without an update
  // NHC updates left to the ZUPT: due while the last window was stationary and its update applied
  // (the ZUPT measures the same lateral and vertical velocity, and a stopped car's rocking is one
  // error: both updates would count it twice).
  std::uint64_t nhc_at_stops = 0;
  // Due NHC updates left out at rest to space them by the rocking's correlation (nhcRestEvery).
  std::uint64_t nhc_rest_spaced = 0;
  // Stationary windows whose update had the zero-rate rows only (zupt.hpp, zuptVelocityEvery).
  std::uint64_t zupt_rate_only = 0;
  std::uint64_t odometer_updates = 0, odometer_rejections = 0;
  // Readings between windows (the schedule's, one per window) and readings of a window the
  // counter's record broke off (not contiguous with it: a log's gap), which no update used.
  std::uint64_t odometer_gap_readings = 0, odometer_broken_readings = 0;
  // Windows left out at rest to space them by the rocking's correlation (odometerRestEvery).
  std::uint64_t odometer_rest_spaced = 0;
};

template <int N>
class LandVehicleAids {
 public:
  // After each whole IMU sample's predict (a caller that splits a sample calls this once, after its
  // last part).
  void afterImuSample(Ekf<N>& ekf) {
    const NhcConfig& c = ekf.config().nhc;
    const ZuptConfig& z = ekf.config().zupt;
    if (z.on && stops_.add(ekf)) {
      ++counts_.windows;
      stop_verdict_ = stops_.stationary() ? 1 : 0;
      zupt_holds_ = false;
      if (stops_.stationary()) {
        ++counts_.stationary_windows;
        // The velocity rows every zuptVelocityEvery windows of the stop, from its first (zupt.hpp).
        const int every = zuptVelocityEvery(ekf.config().idle, stops_.duration());
        const bool velocity = stop_windows_ % every == 0;
        ++stop_windows_;
        if (updateZupt(ekf, stops_, velocity, every * stops_.duration()).status != Status::kOk) {
          ++counts_.zupt_refusals;
          stop_windows_ = 0;  // the next stationary window starts again with the velocity rows
        } else {
          zupt_holds_ = true;
          if (!velocity) ++counts_.zupt_rate_only;
        }
      } else {
        stop_windows_ = 0;
      }
    }
    if (c.on && ++nhc_count_ >= c.every_samples) {
      nhc_count_ = 0;
      if (zupt_holds_) {
        ++counts_.nhc_at_stops;
        return;
      }
      // At rest, the due updates spaced by the rocking's correlation (nhc.hpp, nhcRestEvery).
      const int every = nhcRestEvery(ekf, c);
      if (every <= 1) {
        nhc_rest_ = 0;
      } else if (nhc_rest_++ % every != 0) {
        ++counts_.nhc_rest_spaced;
        return;
      }
      last_nhc_ = updateNhc(ekf, c, every);
      if (last_nhc_.status == Status::kOk) ++counts_.nhc_updates;
      else ++counts_.nhc_rejections;
      nhc_new_ = last_nhc_.status == Status::kOk || last_nhc_.status == Status::kRejectedByGate;
    }
  }
  // A reading of the counter over (m.t0, m.t1]. With odometer.window > 0 the readings are summed
  // until they span the window, then applied as one mean speed; the next reading contiguous with
  // an applied window is left out, so that no two updates share a counted end: each window's
  // rounding is then its own, q (u1 - u0), independent of the others, and the white R of its
  // update is exact (odometer.hpp). A reading that does not continue the open window starts a new
  // one; the broken window's readings are counted.
  void odometer(Ekf<N>& ekf, const OdometerMeasurement& m) {
    const OdometerConfig& c = ekf.config().odometer;
    if (!c.on) return;
    if (!(c.window > 0.0)) {
      apply(ekf, m);
      return;
    }
    const double tol = 1e-6 * c.nominal_interval;
    if (skip_next_) {
      skip_next_ = false;
      if (std::abs(m.t0 - applied_t1_) <= tol) {
        ++counts_.odometer_gap_readings;
        return;
      }
    }
    if (window_readings_ > 0 && !(std::abs(m.t0 - window_.t1) <= tol)) {
      counts_.odometer_broken_readings += window_readings_;
      window_readings_ = 0;
    }
    if (window_readings_ == 0) {
      window_ = m;
    } else {
      window_.t1 = m.t1;
      window_.distance += m.distance;
    }
    ++window_readings_;
    if (window_.t1 - window_.t0 >= c.window - tol) {
      apply(ekf, window_);
      window_readings_ = 0;
      skip_next_ = true;
      applied_t1_ = window_.t1;
    }
  }
  // The last NHC / odometer update with an NIS (applied or gated out) since the last take: false
  // when there was none; then cleared.
  bool takeNhc(NhcUpdateReport& r) {
    const bool had = nhc_new_;
    if (had) r = last_nhc_;
    nhc_new_ = false;
    return had;
  }
  bool takeOdometer(OdometerUpdateReport& r) {
    const bool had = odo_new_;
    if (had) r = last_odo_;
    odo_new_ = false;
    return had;
  }
  const NhcUpdateReport& lastNhc() const { return last_nhc_; }
  // The stop detector's last verdict: 1 stationary, 0 moving, -1 none yet or no detector.
  int stopVerdict() const { return stop_verdict_; }
  const LandAidCounts& counts() const { return counts_; }

 private:
  void apply(Ekf<N>& ekf, const OdometerMeasurement& m) {
    // At rest, the windows spaced by the rocking's correlation (odometer.hpp, odometerRestEvery).
    const OdometerConfig& c = ekf.config().odometer;
    const double dt_u = (m.t1 - m.t0) + (c.window > 0.0 ? c.nominal_interval : 0.0);
    const int every = odometerRestEvery(ekf.config().idle, ekf.state().v_l.norm(), dt_u);
    if (every <= 1) {
      odo_rest_ = 0;
    } else if (odo_rest_++ % every != 0) {
      ++counts_.odometer_rest_spaced;
      return;
    }
    last_odo_ = updateOdometer(ekf, c, m, every * dt_u);
    if (last_odo_.status == Status::kOk) ++counts_.odometer_updates;
    else ++counts_.odometer_rejections;
    odo_new_ = last_odo_.status == Status::kOk || last_odo_.status == Status::kRejectedByGate;
  }

  StopDetector stops_;
  int nhc_count_ = 0;
  int stop_verdict_ = -1;
  bool zupt_holds_ = false;  // the last window was stationary and its ZUPT applied
  int stop_windows_ = 0;     // stationary windows since the stop began (or an update was refused)
  int nhc_rest_ = 0;         // due NHC updates since the car came to rest (nhcRestEvery)
  int odo_rest_ = 0;         // odometer windows since the car came to rest (odometerRestEvery)
  NhcUpdateReport last_nhc_;
  OdometerUpdateReport last_odo_;
  bool nhc_new_ = false, odo_new_ = false;
  OdometerMeasurement window_;  // the open window's span and summed distance
  int window_readings_ = 0;
  bool skip_next_ = false;
  double applied_t1_ = 0.0;     // the end of the last applied window [s]
  LandAidCounts counts_;
};

}  // namespace nav
