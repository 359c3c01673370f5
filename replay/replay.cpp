#include "replay/replay.hpp"

#include <algorithm>
#include <limits>
#include <charconv>
#include <chrono>
#include <ctime>
#include <cmath>
#include <memory>
#include <numbers>
#include <stdexcept>

#include "nav/nav.hpp"
#include "sim/filter_setup.hpp"
#include "sim/imu_model.hpp"
#include "sim/scenario_io.hpp"

namespace replay {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
constexpr double kRadToDeg = 180.0 / std::numbers::pi;
constexpr double kDph = kRadToDeg * 3600.0;  // rad/s -> deg/h
constexpr double kMg = 1e3 / 9.80665;        // m/s^2 -> mg
// A fix closer than this to an IMU sample boundary is applied at the boundary: splitting off a
// microsecond of increment would only add rounding. On either side: a fix stamped up to this much
// after an IMU epoch belongs to that epoch (applied there, before its row and before the next
// sample), so the rounding of its time stamp cannot move it to the next epoch (RTKLIB's calendar
// time, read as seconds since 1970, resolves 0.24 us).
constexpr double kMinSplit = 1e-6;  // [s]

// CSV rows built with std::to_chars into one large buffer, handed to the sink in chunks.
class CsvBuffer {
 public:
  explicit CsvBuffer(const std::function<void(std::string_view)>& sink) : sink_(sink) { buf_.resize(kSize); }
  ~CsvBuffer() = default;
  void fixed(double v, int precision) {
    if (!std::isfinite(v)) {
      text(std::isnan(v) ? "nan" : (v > 0 ? "inf" : "-inf"));
    } else {
      const auto r = std::to_chars(buf_.data() + n_, buf_.data() + buf_.size(), v, std::chars_format::fixed, precision);
      n_ = static_cast<std::size_t>(r.ptr - buf_.data());
    }
    buf_[n_++] = ',';
  }
  void integer(long v) {
    const auto r = std::to_chars(buf_.data() + n_, buf_.data() + buf_.size(), v);
    n_ = static_cast<std::size_t>(r.ptr - buf_.data());
    buf_[n_++] = ',';
  }
  void text(std::string_view s) {
    std::copy(s.begin(), s.end(), buf_.data() + n_);
    n_ += s.size();
  }
  void endRow() {
    if (n_ > 0 && buf_[n_ - 1] == ',') --n_;
    buf_[n_++] = '\n';
    if (n_ > kSize - kRowMax) flush();
  }
  void flush() {
    if (n_ > 0 && sink_) sink_(std::string_view(buf_.data(), n_));
    n_ = 0;
  }

 private:
  static constexpr std::size_t kSize = 1 << 20;
  static constexpr std::size_t kRowMax = 4096;  // a row with ~30 fields of <= 40 characters
  const std::function<void(std::string_view)>& sink_;
  std::vector<char> buf_;
  std::size_t n_ = 0;
};

bool inWindow(const std::vector<sim::OutageWindow>& w, double t_rel) {
  for (const auto& o : w)
    if (t_rel >= o.start && t_rel < o.start + o.duration) return true;
  return false;
}

// The error statistics of one class of reference epochs, streamed: sums for the RMS and a
// QuantileSketch for the horizontal percentiles (within 0.25 % of the exact type-7 value,
// analysis/consistency.hpp), so the memory does not grow with the log. A non-finite error is
// counted in `count` and in ReplayResult::nonfinite_reference_epochs, and left out of the rest.
struct ErrorAccumulator {
  std::int64_t count = 0;
  std::int64_t n_h = 0, n_v = 0, n_vel = 0, n_att = 0;
  double ss_h = 0.0, ss_v = 0.0, ss_vel = 0.0, ss_att = 0.0;
  double max_h = -1.0, max_v = -1.0;
  analysis::QuantileSketch h;

  void add(double hh, double vv, double ve, double a) {
    ++count;
    if (std::isfinite(hh)) {
      ++n_h;
      ss_h += hh * hh;
      max_h = std::max(max_h, hh);
      h.add(hh);
    }
    if (std::isfinite(vv)) {
      ++n_v;
      ss_v += vv * vv;
      max_v = std::max(max_v, std::abs(vv));
    }
    if (std::isfinite(ve)) {
      ++n_vel;
      ss_vel += ve * ve;
    }
    if (std::isfinite(a)) {
      ++n_att;
      ss_att += a * a;
    }
  }

  ErrorStats result() const {
    const auto rms = [](double ss, std::int64_t n) { return n ? std::sqrt(ss / static_cast<double>(n)) : analysis::kNaN; };
    ErrorStats s;
    s.count = count;
    if (count == 0) return s;
    s.h_rms = rms(ss_h, n_h);
    s.h_p50 = h.percentile(0.5);
    s.h_p95 = h.percentile(0.95);
    s.h_max = n_h ? max_h : analysis::kNaN;
    s.v_rms = rms(ss_v, n_v);
    s.v_max = n_v ? max_v : analysis::kNaN;
    s.vel_rms = rms(ss_vel, n_vel);
    s.att_rms_deg = rms(ss_att, n_att);
    return s;
  }
};

// Linear interpolation of two navigation states (positions, velocity; attitude by slerp).
nav::NavState interpolate(const nav::NavState& a, const nav::NavState& b, double t) {
  const double span = b.t - a.t;
  const double w = span > 0.0 ? std::clamp((t - a.t) / span, 0.0, 1.0) : 1.0;
  nav::NavState s;
  s.t = t;
  s.lat = a.lat + w * (b.lat - a.lat);
  s.lon = a.lon + w * nav::wrapPi(b.lon - a.lon);
  s.h = a.h + w * (b.h - a.h);
  s.v_l = a.v_l + w * (b.v_l - a.v_l);
  s.q_lb = a.q_lb.slerp(w, b.q_lb);
  return s;
}

template <int N>
class Engine {
 public:
  Engine(const ReplayConfig& c, const ReplayOptions& o, const std::function<void(std::string_view)>& sink)
      : c_(c), o_(o), csv_(sink) {}

  ReplayResult run();

 private:
  using Ekf = nav::Ekf<N>;

  bool nextGnss();
  // A fix's time of validity is its stamp minus this [s]: filter.gps_latency_s when set, else
  // gnss_log.latency_s (stamps that are arrival times), else 0.
  double latency() const { return c_.filter.gps_latency.value_or(c_.gnss_format.latency_s); }
  bool nextReference();
  void startFilter(const GnssRecord& g, double t_now);
  // The part [ts, te] of the IMU sample inc; ends_sample: te is the sample's end, where the
  // land-vehicle aids run (once per sample, before a fix at that epoch, as the Monte Carlo trial).
  void predictPart(const nav::ImuIncrement& inc, double ts, double te, bool ends_sample);
  void compareReferences(double t_upto);
  void writeRow(double t);
  void writeHeader();
  void checkLevelling();
  std::string neverStartedReason() const;

  const ReplayConfig& c_;
  const ReplayOptions& o_;
  CsvBuffer csv_;
  ReplayResult res_;
  nav::FilterConfig cfg_;
  sim::DriveMotion motion_;  // the log's own motion, for the filter-noise rule
  Ekf ekf_;
  Eigen::Matrix3d R_bs_ = Eigen::Matrix3d::Identity();
  std::unique_ptr<GnssLogReader> gnss_;
  std::unique_ptr<ReferenceLogReader> ref_;
  // The wheel odometer's log (ekf16_odo*): its next interval, applied once the IMU reaches its end.
  std::unique_ptr<OdometerLogReader> odo_;
  nav::OdometerMeasurement om_;
  bool have_om_ = false;
  GnssRecord g_;
  bool have_g_ = false;
  ReferenceRecord r_;
  std::optional<ReferenceRecord> pushback_;
  bool have_r_ = false;
  double t0_ = 0.0;  // first IMU record

  // Alignment (nav::Aligner, shared with the Monte Carlo) and why it has not started yet.
  nav::Aligner aligner_;
  nav::AlignWait last_wait_ = nav::AlignWait::kLevelling;
  std::size_t fixes_offered_ = 0;
  double gnss_t_min_ = std::numeric_limits<double>::infinity(), gnss_t_max_ = -std::numeric_limits<double>::infinity();
  double t_last_rec_ = 0.0;  // the last IMU record read

  // Reference comparison: the state at the start of the current propagation step.
  nav::NavState step_start_;
  std::optional<analysis::EpochStatistics> epoch_stats_;
  std::optional<analysis::OutageStatistics> outage_stats_;
  analysis::EpochGrid grid_;
  // The statistics grid: every stats_stride_-th epoch of the comparison grid (EpochStatistics holds
  // 1,104 bytes per epoch, so a 100 Hz reference would cost 110 kB per second of log).
  analysis::EpochGrid stats_grid_;
  std::int64_t stats_stride_ = 1;
  ErrorAccumulator all_, gps_, out_;
  std::vector<OutageDrift> drift_;  // running per outage window

  int accepted_since_row_ = 0;
  nav::LandVehicleAids<N> aids_;
  std::uint64_t nhc_at_row_ = 0;  // aids_' NHC updates and rejections at the previous row
  double next_row_t_ = 0.0;
  double interval_ = 0.0;
};

template <int N>
bool Engine<N>::nextGnss() {
  while (gnss_->next(g_)) {
    ++res_.gnss_fixes;
    gnss_t_min_ = std::min(gnss_t_min_, g_.fix.t);
    gnss_t_max_ = std::max(gnss_t_max_, g_.fix.t);
    if (!c_.gnss_noise.apply(g_)) {
      ++res_.gnss_dropped;
      continue;
    }
    return have_g_ = true;
  }
  return have_g_ = false;
}

template <int N>
bool Engine<N>::nextReference() {
  if (pushback_) {
    r_ = *pushback_;
    pushback_.reset();
    return have_r_ = true;
  }
  while (ref_ && ref_->next(r_)) {
    // Only epochs on the comparison grid (t0 + k dt).
    const double k = (r_.t - grid_.t0) / grid_.dt;
    if (std::abs(k - std::round(k)) > 1e-3 || k < -0.5) continue;
    return have_r_ = true;
  }
  return have_r_ = false;
}

template <int N>
void Engine<N>::startFilter(const GnssRecord& g, double t_now) {
  ++fixes_offered_;
  nav::AlignedStart st;
  nav::GpsFix valid = g.fix;  // at its time of validity, which the alignment carries it from
  valid.t -= latency();
  last_wait_ = aligner_.tryStart(valid, t_now, c_.azimuth, st);
  if (last_wait_ != nav::AlignWait::kNone) return;
  if (ekf_.initialise(cfg_, st.state, st.gyro_drift0_b, Eigen::Vector3d::Zero(), nav::startCovariance<N>(cfg_, st)) !=
      nav::Status::kOk)
    throw std::runtime_error(c_.source_path + ": the filter rejected its configuration");
  res_.started = true;
  res_.t_start = t_now;
  res_.azimuth_sigma = st.azimuth_sigma;
  res_.start_attitude = nav::eulerFromRotationLb(st.state.q_lb.toRotationMatrix());
  step_start_ = ekf_.state();
  next_row_t_ = t_now;
}

// Gravity against the mounting: a level vehicle whose levelled attitude is far from level has the
// IMU's axes mapped wrongly into the body (the commonest case: forward-right-down data read as
// right-forward-up, which levels upside down).
template <int N>
void Engine<N>::checkLevelling() {
  res_.level_duration = aligner_.leveller().duration();
  if (!(c_.level_s > 0.0)) return;
  const nav::EulerAngles& a = aligner_.tilt();
  constexpr double kLimit = 45.0 * kDeg;
  if (std::abs(a.roll) <= kLimit && std::abs(a.pitch) <= kLimit) return;
  const Eigen::Vector3d f_s = R_bs_.transpose() * aligner_.leveller().meanSpecificForceB();
  int axis = 0;
  f_s.cwiseAbs().maxCoeff(&axis);
  const char* names[] = {"x", "y", "z"};
  char msg[640];
  std::snprintf(msg, sizeof msg,
                "%s: key 'imu.mounting_rpy_deg': the levelled attitude is roll %.1f deg, pitch %.1f deg: at rest the "
                "IMU's own %s axis carries the reaction to gravity (%+.2f m/s^2), so it points %s, and the mounting "
                "[%.1f, %.1f, %.1f] deg does not map it to the body's up. Set mounting_rpy_deg to the IMU's axes "
                "relative to body right-forward-up; for forward-right-down data (i2Nav, KF-GINS): [180, 0, -90]",
                c_.source_path.c_str(), a.roll * kRadToDeg, a.pitch * kRadToDeg, names[axis], f_s(axis),
                f_s(axis) > 0.0 ? "up" : "down", c_.imu.mounting_rpy.x() * kRadToDeg, c_.imu.mounting_rpy.y() * kRadToDeg,
                c_.imu.mounting_rpy.z() * kRadToDeg);
  throw std::runtime_error(msg);
}

// Why the filter never started, in words a user can act on.
template <int N>
std::string Engine<N>::neverStartedReason() const {
  char msg[768];
  if (res_.gnss_fixes == 0) {
    std::snprintf(msg, sizeof msg, "%s: the filter never started: %s holds no usable fix", c_.source_path.c_str(),
                  c_.gnss_file.c_str());
  } else if (gnss_t_max_ < t0_ || gnss_t_min_ > t_last_rec_) {
    std::snprintf(msg, sizeof msg,
                  "%s: the filter never started: the GNSS fixes (t = %.3f .. %.3f s) do not overlap the IMU log "
                  "(t = %.3f .. %.3f s): the two logs are on different time bases (see gnss_log.time_offset_s, "
                  "leap_seconds and the logs' time units)",
                  c_.source_path.c_str(), gnss_t_min_, gnss_t_max_, t0_, t_last_rec_);
  } else if (fixes_offered_ == 0) {
    std::snprintf(msg, sizeof msg,
                  "%s: the filter never started: no fix outside the outages arrived after the alignment ended "
                  "(%zu fixes read, %zu in outages)",
                  c_.source_path.c_str(), res_.gnss_fixes, res_.gnss_in_outage);
  } else {
    std::snprintf(msg, sizeof msg, "%s: the filter never started: %zu fixes offered after the alignment, the last: %s%s",
                  c_.source_path.c_str(), fixes_offered_, nav::toString(last_wait_),
                  last_wait_ == nav::AlignWait::kTooSlow ? " (filter.alignment_speed_mps, or filter.azimuth: given)"
                  : last_wait_ == nav::AlignWait::kNoVelocity
                      ? " (a position-only GNSS log: set alignment.start_velocity_mps, or filter.azimuth: given)"
                      : "");
  }
  return msg;
}

template <int N>
void Engine<N>::predictPart(const nav::ImuIncrement& inc, double ts, double te, bool ends_sample) {
  const double scale = (te - ts) / inc.dt;
  nav::ImuIncrement part;
  part.t = te;
  part.dt = te - ts;
  part.dtheta_b = inc.dtheta_b * scale;
  part.dvel_b = inc.dvel_b * scale;
  const nav::Status st = ekf_.predict(part);
  if (st != nav::Status::kOk)
    res_.issues.add(c_.imu_file, 0, "filter", std::string("predict at t = ") + std::to_string(te) + ": " + nav::toString(st));
  if (ends_sample) aids_.afterImuSample(ekf_);
  compareReferences(te);
  step_start_ = ekf_.state();
}

template <int N>
void Engine<N>::compareReferences(double t_upto) {
  while (have_r_ && r_.t <= t_upto) {
    const ReferenceRecord& r = r_;
    if (r.t >= step_start_.t) {
      const nav::NavState s = interpolate(step_start_, ekf_.state(), r.t);
      // The point the reference describes: the antenna (RTK solutions) or the IMU.
      double lat = s.lat, lon = s.lon, h = s.h;
      if (c_.reference_format.at_antenna) {
        const nav::earth::Radii rr = nav::earth::radii(s.lat);
        const Eigen::Vector3d d = nav::earth::enuToGeodeticDelta(s.lat, s.h, rr, s.q_lb * cfg_.lever_arm_b);
        lat += d(0);
        lon += d(1);
        h += d(2);
      }
      const Eigen::Vector3d e_enu = nav::earth::enuOffset(r.lat, r.lon, r.h, lat, lon, h);
      const auto P = ekf_.standardCovariance();
      const nav::earth::Radii rr = nav::earth::radii(s.lat);
      const double mN = rr.M + s.h, mE = (rr.N + s.h) * std::cos(s.lat);
      analysis::EpochRecord rec;
      rec.trial = 0;
      rec.t = r.t;
      const double t_rel = r.t - t0_;
      rec.in_outage = inWindow(res_.outages, t_rel);
      for (int i = 0; i < 3; ++i) rec.pos_err_enu_m[static_cast<std::size_t>(i)] = e_enu(i);
      rec.pos_sigma_enu_m = {std::sqrt(P(1, 1)) * mE, std::sqrt(P(0, 0)) * mN, std::sqrt(P(2, 2))};
      const Eigen::Matrix<double, 3, 1> e_pos(e_enu.y() / mN, e_enu.x() / mE, e_enu.z());
      rec.nees[analysis::index(analysis::NeesGroup::kPosition)] = {analysis::nees(e_pos, P.template block<3, 3>(0, 0)).value, 3};
      double vel_err = analysis::kNaN, att_err = analysis::kNaN;
      if (r.has_velocity) {
        const Eigen::Vector3d ev = s.v_l - r.v_l;
        for (int i = 0; i < 3; ++i) rec.vel_err_enu_mps[static_cast<std::size_t>(i)] = ev(i);
        rec.nees[analysis::index(analysis::NeesGroup::kVelocity)] = {analysis::nees(ev, P.template block<3, 3>(3, 3)).value, 3};
        vel_err = ev.norm();
      }
      for (int i = 0; i < 3; ++i) rec.vel_sigma_enu_mps[static_cast<std::size_t>(i)] = std::sqrt(P(3 + i, 3 + i));
      for (int i = 0; i < 3; ++i) rec.att_sigma_enu_deg[static_cast<std::size_t>(i)] = std::sqrt(P(6 + i, 6 + i)) * kRadToDeg;
      if (r.has_attitude) {
        const Eigen::Vector3d ea = nav::attitudeErrorL(s.q_lb, nav::quatLbFromEuler(r.attitude));
        for (int i = 0; i < 3; ++i) rec.att_err_enu_deg[static_cast<std::size_t>(i)] = ea(i) * kRadToDeg;
        rec.nees[analysis::index(analysis::NeesGroup::kAttitude)] = {analysis::nees(ea, P.template block<3, 3>(6, 6)).value, 3};
        att_err = ea.norm() * kRadToDeg;
      }
      const double he = std::hypot(e_enu.x(), e_enu.y());
      if (!std::isfinite(he) || !std::isfinite(e_enu.z())) ++res_.nonfinite_reference_epochs;
      all_.add(he, e_enu.z(), vel_err, att_err);
      (rec.in_outage ? out_ : gps_).add(he, e_enu.z(), vel_err, att_err);
      for (std::size_t w = 0; w < res_.outages.size(); ++w) {
        const auto& o = res_.outages[w];
        if (t_rel >= o.start && t_rel < o.start + o.duration) {
          OutageDrift& d = drift_[w];
          ++d.reference_epochs;
          d.end_h_err_m = he;
          d.end_v_err_m = e_enu.z();
          if (std::isfinite(he) && !(he <= d.max_h_err_m)) d.max_h_err_m = he;
          // The filter's own horizontal covariance there (east, north) [m^2].
          Eigen::Matrix2d P_h;
          P_h << P(1, 1) * mE * mE, P(0, 1) * mE * mN, P(0, 1) * mE * mN, P(0, 0) * mN * mN;
          d.end_sigma_h_m = std::sqrt(P_h.trace());
          d.end_nees_h = analysis::nees(Eigen::Vector2d(e_enu.x(), e_enu.y()), P_h).value;
        }
      }
      const double k = (r.t - stats_grid_.t0) / stats_grid_.dt;
      if (std::abs(k - std::round(k)) < 1e-3 / static_cast<double>(stats_stride_)) {
        epoch_stats_->add(rec);
        outage_stats_->add(rec);
      }
    }
    nextReference();
  }
}

template <int N>
void Engine<N>::writeHeader() {
  if (!o_.write_solution) return;
  const auto cols = solutionCsvColumns(N, cfg_.nhc.on, cfg_.zupt.on);
  for (std::size_t i = 0; i < cols.size(); ++i) {
    csv_.text(cols[i]);
    csv_.text(i + 1 < cols.size() ? "," : "");
  }
  csv_.endRow();
}

template <int N>
void Engine<N>::writeRow(double t) {
  const nav::NavState& s = ekf_.state();
  if (!std::isfinite(s.lat) || !std::isfinite(s.lon) || !std::isfinite(s.h) || !s.v_l.allFinite() ||
      !s.q_lb.coeffs().allFinite() || !ekf_.covariance().allFinite())
    ++res_.nonfinite_rows;
  // As of the last propagation: logging must not cost a covariance propagation per row.
  const auto P = ekf_.standardCovariance();
  const nav::earth::Radii rr = nav::earth::radii(s.lat);
  const double mN = rr.M + s.h, mE = (rr.N + s.h) * std::cos(s.lat);
  const nav::EulerAngles e = nav::eulerFromRotationLb(s.q_lb.toRotationMatrix());
  csv_.fixed(t, 4);
  csv_.fixed(s.lat * kRadToDeg, 9);
  csv_.fixed(s.lon * kRadToDeg, 9);
  csv_.fixed(s.h, 4);
  for (int i = 0; i < 3; ++i) csv_.fixed(s.v_l(i), 4);
  csv_.fixed(e.pitch * kRadToDeg, 4);
  csv_.fixed(e.roll * kRadToDeg, 4);
  csv_.fixed(e.azimuth * kRadToDeg, 4);
  csv_.fixed(std::sqrt(P(1, 1)) * mE, 4);
  csv_.fixed(std::sqrt(P(0, 0)) * mN, 4);
  csv_.fixed(std::sqrt(P(2, 2)), 4);
  for (int i = 3; i < 6; ++i) csv_.fixed(std::sqrt(P(i, i)), 4);
  for (int i = 6; i < 9; ++i) csv_.fixed(std::sqrt(P(i, i)) * kRadToDeg, 4);
  for (int i = 0; i < 3; ++i) csv_.fixed(ekf_.gyroDrift()(i) * kDph, 3);
  for (int i = 0; i < 3; ++i) csv_.fixed(ekf_.accelBias()(i) * kMg, 3);
  using L = nav::StateLayout<N>;
  if constexpr (L::kHasGpsError)
    for (int i = 0; i < 3; ++i) csv_.fixed(ekf_.gpsError()(i), 4);
  if constexpr (L::kHasScale) {
    for (int i = 0; i < 3; ++i) csv_.fixed(ekf_.gyroScale()(i) * 1e6, 1);
    for (int i = 0; i < 3; ++i) csv_.fixed(ekf_.accelScale()(i) * 1e6, 1);
  }
  if constexpr (L::kHasGSens)
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) csv_.fixed(ekf_.gyroGSensitivity()(i, j) * kDph * 9.80665, 2);
  if constexpr (L::kHasOdoScale) csv_.fixed(ekf_.odometerScale() * 1e6, 1);
  if constexpr (L::kHasSlip)
    for (int i = 0; i < 2; ++i) csv_.fixed(ekf_.slipVelocity()(i), 4);
  csv_.integer(accepted_since_row_);
  csv_.integer(inWindow(res_.outages, t - t0_) ? 1 : 0);
  if (cfg_.zupt.on) csv_.integer(aids_.stopVerdict());
  if (cfg_.nhc.on) {
    const nav::LandAidCounts& n = aids_.counts();
    const nav::NhcUpdateReport& r = aids_.lastNhc();
    csv_.integer(static_cast<long>(n.nhc_updates + n.nhc_rejections - nhc_at_row_));
    nhc_at_row_ = n.nhc_updates + n.nhc_rejections;
    csv_.fixed(r.innovation.x(), 4);
    csv_.fixed(r.innovation.y(), 4);
    csv_.fixed(r.nis, 3);
  }
  csv_.endRow();
  accepted_since_row_ = 0;
  ++res_.rows;
}

template <int N>
ReplayResult Engine<N>::run() {
  const auto wall0 = std::chrono::steady_clock::now();
  const std::clock_t cpu0 = std::clock();
  const sim::Scenario view = scenarioView(c_);
  const std::string& est = c_.filter.estimators.front();
  R_bs_ = sim::mountingRotation(c_.imu.mounting_rpy);
  interval_ = o_.output_interval.value_or(c_.output_interval);


  // What the sensor can report bounds every sample: the configured sensor's full scale unless the
  // log format sets its own limits (replay/imu_log.hpp).
  ImuLogFormat imu_fmt = c_.imu_format;
  const sim::ImuErrors& ie = c_.imu.errors;
  if (imu_fmt.max_rate == 0.0 && ie.gyro_full_scale > 0.0 && imu_fmt.max_specific_force == 0.0 && ie.accel_full_scale > 0.0) {
    imu_fmt.max_rate = ie.gyro_full_scale;
    imu_fmt.max_specific_force = ie.accel_full_scale;
    imu_fmt.limits_are_full_scale = true;
  }
  // The filter-noise rule needs the drive's motion (sim/effective_error.hpp): a log has no truth,
  // but its own rates and specific forces are the motion, to the sensor's errors. One pass over
  // the replayed part of the log before the replay (its problems are reported by the replay's).
  {
    LogIssues scratch;
    ImuLogReader pre(c_.imu_file, imu_fmt, scratch);
    sim::MotionStatistics ms;
    ImuRecord pr;
    double t_first = 0.0;
    bool first = true;
    while (pre.next(pr)) {
      if (first) t_first = pr.t, first = false;
      const double t_rel = pr.t - t_first;
      if (t_rel > c_.end_s + kMinSplit) break;
      if (t_rel < c_.start_s - kMinSplit || pr.dt <= 0.0) continue;
      ms.add(R_bs_ * pr.omega_ib_s(), R_bs_ * pr.f_ib_s(), pr.dt);
    }
    motion_ = ms.result();
  }
  cfg_ = sim::filterConfigOf(view, sim::estimatorModel(est), motion_,
                             c_.gyro_bias_from_static && c_.level_s > 0.0 ? c_.level_s : 0.0, N);
  sim::applyEstimatorOptions(est, cfg_);
  res_.filter = cfg_;
  if (aligner_.configure(alignmentSettingsOf(c_), cfg_) != nav::Status::kOk)
    throw std::runtime_error(c_.source_path + ": the alignment rejected its settings");
  ImuLogReader imu(c_.imu_file, imu_fmt, res_.issues);
  gnss_ = std::make_unique<GnssLogReader>(c_.gnss_file, c_.gnss_format, res_.issues);
  nextGnss();

  ImuRecord rec;
  if (!imu.next(rec)) throw std::runtime_error(c_.imu_file + ": no IMU records");
  ++res_.imu_records;
  t0_ = rec.t;
  res_.t_first = t0_;
  // The outage windows count from the first IMU record kept (the time base of output.start_s);
  // --outage-at gives them in the logs' own time.
  res_.outages = c_.outages;
  for (const auto& w : o_.extra_outages) res_.outages.push_back(w);
  for (const auto& w : o_.extra_outages_at) res_.outages.push_back({w.start - t0_, w.duration});
  std::sort(res_.outages.begin(), res_.outages.end(), [](const auto& a, const auto& b) { return a.start < b.start; });
  for (std::size_t i = 1; i < res_.outages.size(); ++i)
    if (res_.outages[i].start < res_.outages[i - 1].start + res_.outages[i - 1].duration)
      throw std::runtime_error("outage windows overlap (at " + std::to_string(res_.outages[i].start) + " s)");
  for (const auto& w : res_.outages) {
    OutageDrift d;
    d.start = w.start;
    d.duration = w.duration;
    drift_.push_back(d);
  }

  if (c_.odometer_file) {
    odo_ = std::make_unique<OdometerLogReader>(LineReader(*c_.odometer_file), c_.odometer_format, res_.issues);
    have_om_ = odo_->next(om_);
  }
  if (c_.reference_file) {
    ref_ = std::make_unique<ReferenceLogReader>(*c_.reference_file, c_.reference_format, res_.issues);
    // The comparison grid: the first reference epoch at or after the replay start, and the
    // configured interval or the reference's own.
    ReferenceRecord a, b;
    bool ok = false;
    while (ref_->next(a))
      if (a.t >= t0_ + c_.start_s) {
        ok = true;
        break;
      }
    if (ok) {
      double dt = c_.reference_format.interval_s;
      if (!(dt > 0.0)) {
        if (!ref_->next(b)) throw std::runtime_error(*c_.reference_file + ": needs two records to set its interval");
        dt = b.t - a.t;
      }
      grid_ = {a.t, dt};
      r_ = a;
      have_r_ = true;
      if (b.t > a.t) pushback_ = b;  // the record that set the interval is on the grid too
      res_.has_reference = true;
      // Consistency statistics on the Monte Carlo engine's 1 Hz epochs (or the reference's own
      // interval if it is longer): the error statistics above see every reference epoch.
      stats_stride_ = std::max<std::int64_t>(1, std::llround(kStatisticsInterval / dt));
      stats_grid_ = {a.t, dt * static_cast<double>(stats_stride_)};
      res_.statistics_interval = stats_grid_.dt;
      epoch_stats_.emplace(stats_grid_, 0.95);
      std::vector<analysis::OutageSpan> spans;
      for (const auto& w : res_.outages) spans.push_back({t0_ + w.start, w.duration});
      outage_stats_.emplace(spans, stats_grid_);
    } else {
      ref_.reset();
    }
  }

  writeHeader();
  const auto fixBy = [this](double t) { return have_g_ && g_.fix.t <= t + kMinSplit; };  // due at IMU epoch t
  do {
    const double t = rec.t;
    const double t_rel = t - t0_;
    t_last_rec_ = t;
    if (t_rel > c_.end_s + kMinSplit) break;
    if (t_rel < c_.start_s - kMinSplit || rec.dt <= 0.0) {
      while (fixBy(t)) nextGnss();
      continue;
    }
    const nav::ImuIncrement inc = toIncrement(rec, R_bs_);
    const double ts = t - rec.dt;
    if (!res_.started) {
      const bool was_levelled = aligner_.levelled();
      aligner_.addImu(inc);
      if (aligner_.levellingFailed())
        throw std::runtime_error(c_.source_path + ": static levelling failed over the first " + std::to_string(c_.level_s) +
                                 " s (mean specific force not near 1 g: the log does not start at rest, or the "
                                 "accelerometer unit is wrong)");
      if (!was_levelled && aligner_.levelled()) checkLevelling();
      while (fixBy(t)) {
        if (!res_.started && aligner_.levelled() && g_.fix.t > ts - rec.dt && !inWindow(res_.outages, g_.fix.t - t0_))
          startFilter(g_, t);
        nextGnss();
      }
      if (res_.started) {
        ++res_.imu_epochs;
        if (o_.write_solution) writeRow(t);
        next_row_t_ = t + interval_;
      }
      continue;
    }

    // Running: GNSS at its exact time inside [ts, t].
    double tc = ts;
    while (fixBy(t)) {
      const double tg = g_.fix.t;
      if (tg > tc) {
        if (tg - tc >= kMinSplit && t - tg >= kMinSplit) {
          predictPart(inc, tc, tg, false);
          tc = tg;
        } else if (tg - tc >= kMinSplit) {
          predictPart(inc, tc, t, true);
          tc = t;
        }
      }
      if (inWindow(res_.outages, tg - t0_)) {
        ++res_.gnss_in_outage;
      } else if (tg >= ts - kMinSplit) {
        compareReferences(std::max(tc, tg));  // references at the fix time see the solution before it
        // At its stamp, with its time of validity the latency earlier (nav::Ekf's state history);
        // without a latency the epoch it was placed at (kMinSplit).
        nav::GpsFix fix = g_.fix;
        fix.t = latency() > 0.0 ? tg - latency() : ekf_.state().t;
        const nav::GpsUpdateReport rep = ekf_.updateGps(fix);
        if (rep.status == nav::Status::kOk) {
          ++res_.gnss_accepted;
          ++accepted_since_row_;
        } else if (rep.status == nav::Status::kRejectedByGate || rep.status == nav::Status::kResetToFix) {
          ++res_.gnss_rejected;
          if (rep.status == nav::Status::kResetToFix) ++res_.gnss_resets;
        } else {
          ++res_.gnss_failed;
          res_.issues.add(c_.gnss_file, g_.line, "filter", std::string("update: ") + nav::toString(rep.status));
        }
        step_start_ = ekf_.state();
      } else {
        ++res_.gnss_dropped;  // older than the current interval (a log gap or overlap)
      }
      nextGnss();
    }
    if (tc < t) predictPart(inc, tc, t, true);
    // Odometer intervals that ended by now, after the epoch's fix as in the Monte Carlo trial; those
    // that began before the filter started have nothing to compare with (counted).
    while (have_om_ && om_.t1 <= t + kMinSplit) {
      if (om_.t0 >= res_.t_start - kMinSplit) aids_.odometer(ekf_, om_);
      else ++res_.odometer_before_start;
      have_om_ = odo_->next(om_);
    }
    ++res_.imu_epochs;
    res_.t_last = t;
    if (o_.write_solution && (interval_ <= 0.0 || t >= next_row_t_ - 1e-9)) {
      writeRow(t);
      if (interval_ > 0.0) next_row_t_ += interval_ * std::max(1.0, std::floor((t - next_row_t_) / interval_ + 1.0));
    }
  } while (imu.next(rec) && ++res_.imu_records);
  csv_.flush();

  if (!aligner_.levelled()) throw std::runtime_error(c_.source_path + ": the IMU log ended before the levelling period");
  if (!res_.started) throw std::runtime_error(neverStartedReason());

  res_.all = all_.result();
  res_.gps_available = gps_.result();
  res_.in_outage = out_.result();
  double sum_sq = 0.0;
  std::size_t n_drift = 0;
  for (const OutageDrift& d : drift_) {
    if (d.reference_epochs > 0 && std::isfinite(d.max_h_err_m)) {
      sum_sq += d.max_h_err_m * d.max_h_err_m;
      ++n_drift;
    }
    res_.drifts.push_back(d);
  }
  if (n_drift) res_.rms_max_drift_m = std::sqrt(sum_sq / static_cast<double>(n_drift));
  if (epoch_stats_) {
    res_.epochs = epoch_stats_->summary();
    res_.outage_summary = outage_stats_->summary(*epoch_stats_);
  }
  res_.covariance = ekf_.covarianceHealth();
  res_.aids = aids_.counts();
  res_.yaw_bank = ekf_.config().yaw_bank.models > 0;
  if (res_.yaw_bank) {
    res_.yaw_bank_resolved = ekf_.yawBank().state() == nav::YawBank::State::kResolved;
    res_.yaw_bank_t = ekf_.yawBank().state() == nav::YawBank::State::kRunning ? analysis::kNaN : ekf_.yawBank().resolvedTime();
    res_.yaw_bank_reset = ekf_.yawBankReset();
    res_.yaw_bank_disagreement = ekf_.yawBankDisagreement();
  }
  res_.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  res_.cpu_s = static_cast<double>(std::clock() - cpu0) / CLOCKS_PER_SEC;
  return std::move(res_);
}

}  // namespace

std::vector<std::string> solutionCsvColumns(int states, bool nhc, bool zupt) {
  std::vector<std::string> cols = {
      "t_s",          "lat_deg",        "lon_deg",        "h_m",
      "vE_mps",       "vN_mps",         "vU_mps",         "pitch_deg",
      "roll_deg",     "azimuth_deg",    "sd_e_m",         "sd_n_m",
      "sd_u_m",       "sd_vE_mps",      "sd_vN_mps",      "sd_vU_mps",
      "sd_att_e_deg", "sd_att_n_deg",   "sd_att_u_deg",   "gyro_drift_x_dph",
      "gyro_drift_y_dph", "gyro_drift_z_dph", "accel_bias_x_mg", "accel_bias_y_mg",
      "accel_bias_z_mg"};
  const nav::LayoutBlocks b = nav::layoutBlocks(states);
  if (b.gps_error.dof) cols.insert(cols.end(), {"gps_err_e_m", "gps_err_n_m", "gps_err_u_m"});
  if (b.gyro_scale.dof)
    cols.insert(cols.end(), {"gyro_sf_x_ppm", "gyro_sf_y_ppm", "gyro_sf_z_ppm", "accel_sf_x_ppm", "accel_sf_y_ppm",
                             "accel_sf_z_ppm"});
  if (b.gyro_g_sensitivity.dof)
    for (const char* ij : {"xx", "xy", "xz", "yx", "yy", "yz", "zx", "zy", "zz"})
      cols.push_back(std::string("gyro_gs_") + ij + "_dphpg");
  if (b.odometer_scale.dof) cols.push_back("odometer_scale_ppm");
  if (b.slip.dof) cols.insert(cols.end(), {"slip_lateral_mps", "slip_vertical_mps"});
  cols.insert(cols.end(), {"gnss_updates", "in_outage"});
  if (zupt) cols.push_back("stationary");
  if (nhc) cols.insert(cols.end(), {"nhc_updates", "nhc_lateral_mps", "nhc_vertical_mps", "nhc_nis"});
  return cols;
}

ReplayResult runReplay(const ReplayConfig& config, const ReplayOptions& options,
                       const std::function<void(std::string_view)>& sink) {
  switch (sim::estimatorLayout(config.filter.estimators.front())) {
    case nav::state::kNav: return Engine<nav::state::kNav>(config, options, sink).run();
    case nav::state::kGps: return Engine<nav::state::kGps>(config, options, sink).run();
    case nav::state::kScale: return Engine<nav::state::kScale>(config, options, sink).run();
    case nav::state::kAll: return Engine<nav::state::kAll>(config, options, sink).run();
    case nav::state::kGpsGSens: return Engine<nav::state::kGpsGSens>(config, options, sink).run();
    case nav::state::kEvery: return Engine<nav::state::kEvery>(config, options, sink).run();
    case nav::state::kSlip: return Engine<nav::state::kSlip>(config, options, sink).run();
    case nav::state::kSlip2: return Engine<nav::state::kSlip2>(config, options, sink).run();
    case nav::state::kOdo: return Engine<nav::state::kOdo>(config, options, sink).run();
    case nav::state::kFull: return Engine<nav::state::kFull>(config, options, sink).run();
    default: throw std::logic_error(config.source_path + ": no replay engine for the layout of " + config.filter.estimators.front());
  }
}

}  // namespace replay
