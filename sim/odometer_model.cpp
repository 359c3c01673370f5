#include "sim/odometer_model.hpp"

#include <cmath>
#include <stdexcept>

#include "nav/filter_config.hpp"
#include "sim/random.hpp"

namespace sim {

OdometerSynthesizer::OdometerSynthesizer(const OdometerSensor& o, const Trajectory& truth, std::uint64_t seed,
                                         std::uint32_t trial, const std::string& source) {
  if (!o.present || truth.size() < 2) return;
  const double dt = truth.dt();
  const double ratio = 1.0 / (o.rate_hz * dt);
  const long every = std::lround(ratio);
  if (every < 1 || std::abs(ratio - static_cast<double>(every)) > 1e-9 * ratio)
    throw std::runtime_error(source + ": odometer rate_hz " + std::to_string(o.rate_hz) +
                             " Hz does not divide the IMU rate " + std::to_string(1.0 / dt) + " Hz");
  RandomStream scale_rng(seed, trial, NoiseSource::OdometerScale);
  RandomStream slip_rng(seed, trial, NoiseSource::OdometerSlip);
  RandomStream phase_rng(seed, trial, NoiseSource::OdometerPhase);
  RandomStream drop_rng(seed, trial, NoiseSource::OdometerDropout);
  scale_ = o.scale_sigma * scale_rng.normal();
  const double q = o.quantum();
  const double T = static_cast<double>(every) * dt;
  // The counter's state: the distance it has seen [m] from a random phase of one pulse, and
  // the count at the last delivered reading.
  double seen = q * phase_rng.uniform();
  const auto count = [&](double d) { return q > 0.0 ? std::floor(d / q) : d; };
  double delivered_count = count(seen);
  double delivered_t = truth[0].state.t;
  double s_prev = truth.velocityVehicle(0).y();
  double rolled_interval = 0.0;
  readings_.reserve(truth.size() / static_cast<std::size_t>(every) + 1);
  for (std::size_t k = 1; k < truth.size(); ++k) {
    const double s = truth.velocityVehicle(k).y();
    rolled_interval += 0.5 * (s + s_prev) * dt;
    s_prev = s;
    if (k % static_cast<std::size_t>(every) != 0) continue;
    const double fade = nav::slipFade(s, kSlipFadeSpeed);
    seen += (1.0 + scale_) * rolled_interval + o.speed_noise * T * fade * slip_rng.normal();
    rolled_interval = 0.0;
    // Every reading draws its dropout, delivered or not, so the streams do not depend on it.
    if (drop_rng.uniform() <= o.dropout) {
      ++dropouts_;
      continue;
    }
    const double n = count(seen);
    nav::OdometerMeasurement m;
    m.t0 = delivered_t;
    m.t1 = truth[k].state.t;
    m.distance = q > 0.0 ? (n - delivered_count) * q : n - delivered_count;
    readings_.push_back(m);
    delivered_count = n;
    delivered_t = m.t1;
  }
}

bool OdometerSynthesizer::next(nav::OdometerMeasurement& m) {
  if (next_ >= readings_.size()) return false;
  m = readings_[next_++];
  return true;
}

}  // namespace sim
