// Wheel odometer synthesis: the readings of a wheel-pulse counter on the truth's car.
//
// Model (scenario odometer: block, sim/scenario.hpp OdometerSensor): the wheel rolls the distance
// the car's reference point travels forward, D(t) = integral of the truth's vehicle-frame forward
// velocity (trapezoidal over the IMU samples; a car that slides sideways does not roll that way).
// The counter sees it through the tyre's effective radius, (1 + k) D with k ~ N(0, scale_sigma)
// per trial, plus tyre slip: a random walk of the rolled distance whose increment over one reading
// interval T has sigma speed_noise T fade(s) (nav::slipFade at kSlipFadeSpeed, the vehicle
// model's: a car at rest does not slip). It counts whole pulses of quantum = 2 pi r / ppr from a
// random phase, so reading j reports the distance (n_j - n_{j-1}) quantum over (t_{j-1}, t_j],
// t_j = j / rate_hz. A lost reading (probability dropout each) is not delivered; the counter is
// cumulative, so the next reading covers the interval since the last delivered one.
// Streams per trial: OdometerScale, OdometerSlip, OdometerPhase, OdometerDropout (sim/random.hpp).
// Units SI.
#pragma once

#include <cstdint>
#include <vector>

#include "nav/odometer.hpp"
#include "sim/scenario.hpp"
#include "sim/truth.hpp"
#include "sim/vehicle_motion.hpp"

namespace sim {

class OdometerSynthesizer {
 public:
  // Readings for the whole trajectory (which need not outlive this). Throws std::runtime_error
  // naming `source` when the rate does not divide the IMU rate.
  OdometerSynthesizer(const OdometerSensor& o, const Trajectory& truth, std::uint64_t seed, std::uint32_t trial,
                      const std::string& source = "odometer");
  // The next reading in time order; false when there are no more.
  bool next(nav::OdometerMeasurement& m);
  double scaleFactor() const { return scale_; }  // this trial's k [-]
  std::uint64_t dropouts() const { return dropouts_; }  // readings lost over the whole drive
  const std::vector<nav::OdometerMeasurement>& readings() const { return readings_; }

 private:
  std::vector<nav::OdometerMeasurement> readings_;
  std::size_t next_ = 0;
  double scale_ = 0.0;
  std::uint64_t dropouts_ = 0;
};

}  // namespace sim
