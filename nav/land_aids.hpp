// The land-vehicle aids' schedule, shared by the Monte Carlo trial and the replay: after every IMU
// sample the stop detector takes the sample and, for a window it calls stationary, the zero-velocity
// and zero-rate update runs (zupt.hpp); every nhc.every_samples samples the non-holonomic constraint
// (nhc.hpp); each wheel-odometer reading when it arrives (odometer.hpp). Which of them run is the
// filter's configuration (nhc.on, zupt.on, odometer.on). What they did is counted, so none is silent,
// and the last of each is kept for the caller's statistics and solution rows.
// Flight code: fixed sizes, no heap, no exceptions.
#pragma once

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
  std::uint64_t odometer_updates = 0, odometer_rejections = 0;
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
      if (stops_.stationary()) {
        ++counts_.stationary_windows;
        if (updateZupt(ekf, stops_).status != Status::kOk) ++counts_.zupt_refusals;
      }
    }
    if (c.on && ++nhc_count_ >= c.every_samples) {
      nhc_count_ = 0;
      last_nhc_ = updateNhc(ekf, c);
      if (last_nhc_.status == Status::kOk) ++counts_.nhc_updates;
      else ++counts_.nhc_rejections;
      nhc_new_ = last_nhc_.status == Status::kOk || last_nhc_.status == Status::kRejectedByGate;
    }
  }
  void odometer(Ekf<N>& ekf, const OdometerMeasurement& m) {
    if (!ekf.config().odometer.on) return;
    last_odo_ = updateOdometer(ekf, ekf.config().odometer, m);
    if (last_odo_.status == Status::kOk) ++counts_.odometer_updates;
    else ++counts_.odometer_rejections;
    odo_new_ = last_odo_.status == Status::kOk || last_odo_.status == Status::kRejectedByGate;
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
  StopDetector stops_;
  int nhc_count_ = 0;
  int stop_verdict_ = -1;
  NhcUpdateReport last_nhc_;
  OdometerUpdateReport last_odo_;
  bool nhc_new_ = false, odo_new_ = false;
  LandAidCounts counts_;
};

}  // namespace nav
