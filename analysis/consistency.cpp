#include "analysis/consistency.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <limits>
#include <iterator>
#include <map>
#include <numbers>
#include <source_location>
#include <stdexcept>
#include <string>
#include <utility>

#include <boost/math/distributions/chi_squared.hpp>

#include "nav/earth.hpp"
#include "nav/error_state.hpp"

namespace analysis {
namespace {

[[noreturn]] void fail(const std::string& msg, std::source_location loc = std::source_location::current()) {
  throw std::runtime_error(std::string(loc.file_name()) + ":" + std::to_string(loc.line()) + ": " + msg);
}

// Below this reciprocal condition number of the correlation matrix the solve keeps fewer than
// about 4 of the 16 significant digits: the NEES would be noise.
constexpr double kMinRcond = 1e-12;

// Grid points are matched to within this fraction of dt (times accumulated from 50 Hz steps
// carry rounding far below it; a record off the grid is an engine bug).
constexpr double kGridTolerance = 1e-3;
constexpr std::int64_t kMaxEpochs = 100'000'000;

constexpr double kRadToDeg = 180.0 / std::numbers::pi;

static_assert(sizeof(MomentSums) == 3 * 8 && sizeof(ChiSquareSums) == 4 * 8,
              "the sums must be padding-free so that their bytes are their value");
static_assert(sizeof(EpochSums) == 2 * 8 + 2 * kChannels * sizeof(MomentSums) + (kNeesGroups + 3) * sizeof(ChiSquareSums),
              "EpochSums must be padding-free; update the memory figure in consistency.hpp if it changes");
static_assert(sizeof(EpochSums) == 2288, "the memory figure in consistency.hpp's file comment says 2,288 bytes");
static_assert(sizeof(QuantileSketch) + (QuantileSketch::kBins + 2) * sizeof(std::int64_t) == 40'704,
              "the memory figure in consistency.hpp's file comment says 40,704 bytes per QuantileSketch");

void checkConfidence(double confidence) {
  if (!(confidence > 0.0 && confidence < 1.0))
    fail("confidence must be in (0, 1), got " + std::to_string(confidence));
}

void checkGrid(const EpochGrid& grid) {
  if (!std::isfinite(grid.t0)) fail("EpochGrid.t0 must be finite");
  if (!(grid.dt > 0.0 && std::isfinite(grid.dt))) fail("EpochGrid.dt must be > 0, got " + std::to_string(grid.dt));
}

std::int64_t gridIndex(const EpochGrid& grid, double t, const char* who) {
  if (!std::isfinite(t)) fail(std::string(who) + ": EpochRecord.t is not finite");
  const double x = (t - grid.t0) / grid.dt;
  if (!(x > -0.5 && x < static_cast<double>(kMaxEpochs)))
    fail(std::string(who) + ": EpochRecord.t = " + std::to_string(t) + " s is outside the epoch grid (t0 = " +
         std::to_string(grid.t0) + " s, at most " + std::to_string(kMaxEpochs) + " epochs)");
  const double k = std::round(x);
  if (std::abs(x - k) > kGridTolerance)
    fail(std::string(who) + ": EpochRecord.t = " + std::to_string(t) + " s is not on the epoch grid t0 + k dt (t0 = " +
         std::to_string(grid.t0) + " s, dt = " + std::to_string(grid.dt) + " s)");
  return static_cast<std::int64_t>(k);
}

double epochTime(const EpochGrid& grid, std::int64_t k) { return grid.t0 + static_cast<double>(k) * grid.dt; }

void addMoment(MomentSums& m, double x) {
  if (!std::isfinite(x)) return;
  ++m.n;
  m.sum += x;
  m.sum_sq += x * x;
}

void addChiSquare(ChiSquareSums& s, const ChiSquareValue& v) {
  if (v.dof <= 0) return;  // absent
  if (std::isfinite(v.value) && v.value >= 0.0) {
    ++s.n;
    s.dof += v.dof;
    s.sum += v.value;
  } else {
    ++s.failed;
  }
}

// Quantiles are the expensive part of a summary; most epochs share (dof, runs).
class BoundsCache {
 public:
  explicit BoundsCache(double confidence) : confidence_(confidence) {}
  ChiSquareInterval get(std::int64_t dof, std::int64_t runs) {
    const auto key = std::make_pair(dof, runs);
    auto it = cache_.find(key);
    if (it == cache_.end())
      it = cache_.emplace(key, chiSquareBoundsTotalDof(static_cast<double>(dof), runs, confidence_)).first;
    return it->second;
  }

 private:
  double confidence_;
  std::map<std::pair<std::int64_t, std::int64_t>, ChiSquareInterval> cache_;
};

ChiSquareStats chiSquareStats(const ChiSquareSums& s, BoundsCache& cache) {
  ChiSquareStats out;
  out.count = s.n;
  out.dof = s.dof;
  out.failed = s.failed;
  if (s.n > 0 && s.dof > 0) {
    out.average = s.sum / static_cast<double>(s.n);
    const ChiSquareInterval b = cache.get(s.dof, s.n);
    out.lower = b.lower;
    out.upper = b.upper;
  }
  return out;
}

void tally(InsideFraction& f, const ChiSquareStats& s) {
  if (!s.present()) return;
  ++f.epochs;
  if (s.inside()) ++f.inside;
}

void tally(InsideFractions& f, const ChiSquareStats& s, const EpochSummary& e) {
  tally(f.all, s);
  if (e.inOutage()) tally(f.in_outage, s);
  if (e.gpsAvailable()) tally(f.gps_available, s);
}

void finish(InsideFraction& f) {
  if (f.epochs > 0) f.fraction = static_cast<double>(f.inside) / static_cast<double>(f.epochs);
}

void finish(InsideFractions& f) {
  finish(f.all);
  finish(f.in_outage);
  finish(f.gps_available);
}

PercentileStats percentileStats(const QuantileSketch& x) {
  PercentileStats out;
  out.count = x.count();
  if (out.count == 0) return out;
  out.p50 = x.percentile(0.50);
  out.p95 = x.percentile(0.95);
  out.max = x.max();
  return out;
}

// The regular bin edges e_0 .. e_kBins, computed once. Binning by search in this table (rather than
// by a logarithm) puts every value in the bin whose stored edges bracket it, so the resolution
// bound holds exactly and the bin of a value is the same on every thread and rank.
const std::vector<double>& sketchEdges() {
  static const std::vector<double> edges = [] {
    constexpr std::size_t kB = QuantileSketch::kBins;
    std::vector<double> e(kB + 1);
    for (std::size_t b = 0; b <= kB; ++b)
      e[b] = QuantileSketch::kLow * std::pow(QuantileSketch::kRatio, static_cast<double>(b));
    if (!(e[kB - 1] < QuantileSketch::kHigh && e[kB] >= QuantileSketch::kHigh))
      fail("QuantileSketch: kBins does not match kLow, kHigh and kRatio");
    return e;
  }();
  return edges;
}

using A3 = std::array<double, 3>;
std::array<double, kChannels> channels(const A3& p, const A3& v, const A3& a, const A3& g, const A3& f, const A3& e,
                                       const A3& sg, const A3& sa, const std::array<double, 9>& gs) {
  return {p[0], p[1], p[2], std::hypot(p[0], p[1]),           //
          v[0], v[1], v[2], std::hypot(v[0], v[1], v[2]),     //
          a[0], a[1], a[2], std::hypot(a[0], a[1], a[2]),     //
          g[0], g[1], g[2], f[0], f[1], f[2],                 //
          e[0], e[1], e[2], sg[0], sg[1], sg[2], sa[0], sa[1], sa[2],  //
          gs[0], gs[1], gs[2], gs[3], gs[4], gs[5], gs[6], gs[7], gs[8]};
}

// The layout of an error state of size n; sizes that name no layout are read as 15 states (the
// core and the biases, as far as n goes).
nav::LayoutBlocks blocksOfSize(int n) {
  const nav::LayoutBlocks b = nav::layoutBlocks(n);
  if (b.gyro_drift.dof > 0 || n == nav::state::kNav) return b;
  return n >= nav::state::kFull ? nav::layoutBlocks(nav::state::kFull) : nav::layoutBlocks(nav::state::kNav);
}

constexpr double kPpm = 1e6;
constexpr double kRadPerSecPerMps2ToDphPerG = 180.0 / std::numbers::pi * 3600.0 * 9.80665;

constexpr double kRadPerSecToDegPerHour = 180.0 / std::numbers::pi * 3600.0;
constexpr double kMpsToMg = 1e3 / 9.80665;

}  // namespace

// ---------------------------------------------------------------------------------------------

ChiSquareInterval chiSquareBoundsTotalDof(double total_dof, std::int64_t runs, double confidence) {
  if (!(total_dof > 0.0 && std::isfinite(total_dof))) fail("chi-square bounds need dof > 0, got " + std::to_string(total_dof));
  if (runs < 1) fail("chi-square bounds need runs >= 1, got " + std::to_string(runs));
  checkConfidence(confidence);
  const boost::math::chi_squared_distribution<double> d(total_dof);
  const double n = static_cast<double>(runs);
  return {boost::math::quantile(d, 0.5 * (1.0 - confidence)) / n, boost::math::quantile(d, 0.5 * (1.0 + confidence)) / n};
}

ChiSquareInterval chiSquareBounds(double dof_per_run, int runs, double confidence) {
  if (!(dof_per_run > 0.0 && std::isfinite(dof_per_run)))
    fail("chiSquareBounds: dof_per_run must be > 0, got " + std::to_string(dof_per_run));
  if (runs < 1) fail("chiSquareBounds: runs must be >= 1, got " + std::to_string(runs));
  return chiSquareBoundsTotalDof(dof_per_run * static_cast<double>(runs), runs, confidence);
}

const char* toString(NeesStatus s) {
  switch (s) {
    case NeesStatus::kOk: return "ok";
    case NeesStatus::kBadInput: return "bad input";
    case NeesStatus::kNotPositiveDefinite: return "covariance not positive definite";
    case NeesStatus::kIllConditioned: return "covariance ill-conditioned";
  }
  return "unknown";
}

NeesResult nees(const Eigen::Ref<const Eigen::VectorXd>& e, const Eigen::Ref<const Eigen::MatrixXd>& P) {
  const Eigen::Index n = e.size();
  if (n == 0 || P.rows() != n || P.cols() != n)
    fail("nees: error vector of size " + std::to_string(n) + " with a " + std::to_string(P.rows()) + "x" +
         std::to_string(P.cols()) + " covariance");
  if (!e.allFinite() || !P.allFinite()) return {NeesStatus::kBadInput, kNaN};
  if ((P.diagonal().array() <= 0.0).any()) return {NeesStatus::kBadInput, kNaN};

  // Equilibrate: z = D e, C = D P D with D = diag(P)^-1/2 (C has a unit diagonal).
  const Eigen::VectorXd d = P.diagonal().cwiseSqrt().cwiseInverse();
  const Eigen::VectorXd z = d.cwiseProduct(e);
  const Eigen::MatrixXd C = d.asDiagonal() * P * d.asDiagonal();

  const Eigen::LDLT<Eigen::MatrixXd> ldlt(C);
  if (ldlt.info() != Eigen::Success || !(ldlt.vectorD().minCoeff() > 0.0))
    return {NeesStatus::kNotPositiveDefinite, kNaN};
  if (!(ldlt.rcond() >= kMinRcond)) return {NeesStatus::kIllConditioned, kNaN};
  const double value = z.dot(ldlt.solve(z));
  if (!std::isfinite(value) || value < 0.0) return {NeesStatus::kIllConditioned, kNaN};
  return {NeesStatus::kOk, value};
}

Eigen::VectorXd errorStateToMetresScale(int n, double lat, double h) {
  if (n < 3) fail("errorStateToMetresScale: the error state needs at least the 3 position entries, got " + std::to_string(n));
  const nav::earth::Radii r = nav::earth::radii(lat);
  Eigen::VectorXd s = Eigen::VectorXd::Ones(n);
  s(0) = r.M + h;                  // dlat [rad] -> north [m]
  s(1) = (r.N + h) * std::cos(lat);  // dlon [rad] -> east [m]
  return s;
}

// ---------------------------------------------------------------------------------------------

const char* toString(NeesGroup g) {
  switch (g) {
    case NeesGroup::kState: return "state";
    case NeesGroup::kPosition: return "position";
    case NeesGroup::kVelocity: return "velocity";
    case NeesGroup::kAttitude: return "attitude";
    case NeesGroup::kGyro: return "gyro";
    case NeesGroup::kAccel: return "accel";
    case NeesGroup::kGpsError: return "gps_error";
    case NeesGroup::kGyroScale: return "gyro_scale";
    case NeesGroup::kAccelScale: return "accel_scale";
    case NeesGroup::kGyroGSens: return "gyro_gsens";
    case NeesGroup::kHeading: return "heading";
    case NeesGroup::kGyroMisalign: return "gyro_misalign";
    case NeesGroup::kAccelMisalign: return "accel_misalign";
    case NeesGroup::kGyroWander: return "gyro_wander";
  }
  return "unknown";
}

const char* toString(Channel c) {
  static constexpr const char* kNames[kChannels] = {
      "pos_e_m",   "pos_n_m",   "pos_u_m",   "pos_horizontal_m",  //
      "vel_e_mps", "vel_n_mps", "vel_u_mps", "vel_norm_mps",      //
      "att_e_deg", "att_n_deg", "att_u_deg", "att_norm_deg",      //
      "gyro_x_dph", "gyro_y_dph", "gyro_z_dph", "accel_x_mg", "accel_y_mg", "accel_z_mg",  //
      "gps_err_e_m", "gps_err_n_m", "gps_err_u_m", "gyro_sf_x_ppm", "gyro_sf_y_ppm", "gyro_sf_z_ppm",
      "accel_sf_x_ppm", "accel_sf_y_ppm", "accel_sf_z_ppm",  //
      "gyro_gs_xx_dphpg", "gyro_gs_xy_dphpg", "gyro_gs_xz_dphpg", "gyro_gs_yx_dphpg", "gyro_gs_yy_dphpg",
      "gyro_gs_yz_dphpg", "gyro_gs_zx_dphpg", "gyro_gs_zy_dphpg", "gyro_gs_zz_dphpg"};
  const std::size_t i = index(c);
  return i < kChannels ? kNames[i] : "unknown";
}

double EpochRecord::horizontalError() const { return std::hypot(pos_err_enu_m[0], pos_err_enu_m[1]); }

std::array<double, kChannels> EpochRecord::channelErrors() const {
  return channels(pos_err_enu_m, vel_err_enu_mps, att_err_enu_deg, gyro_err_b_dph, accel_err_b_mg, gps_err_enu_m,
                  gyro_scale_err_ppm, accel_scale_err_ppm, gyro_gsens_err_dphpg);
}

std::array<double, kChannels> EpochRecord::channelSigmas() const {
  return channels(pos_sigma_enu_m, vel_sigma_enu_mps, att_sigma_enu_deg, gyro_sigma_b_dph, accel_sigma_b_mg,
                  gps_sigma_enu_m, gyro_scale_sigma_ppm, accel_scale_sigma_ppm, gyro_gsens_sigma_dphpg);
}

void setErrorsFromState(EpochRecord& r, const Eigen::Ref<const Eigen::VectorXd>& e, double lat, double h) {
  if (e.size() < nav::state::kNav)
    fail("setErrorsFromState: the error state needs at least " + std::to_string(nav::state::kNav) + " entries, got " +
         std::to_string(e.size()));
  const Eigen::VectorXd s = errorStateToMetresScale(static_cast<int>(e.size()), lat, h);
  const int p = nav::state::kPos.index, v = nav::state::kVel.index, a = nav::state::kAtt.index;
  r.pos_err_enu_m = {s(p + 1) * e(p + 1), s(p) * e(p), e(p + 2)};  // state order is lat, lon, h
  r.vel_err_enu_mps = {e(v), e(v + 1), e(v + 2)};
  r.att_err_enu_deg = {kRadToDeg * e(a), kRadToDeg * e(a + 1), kRadToDeg * e(a + 2)};
  const nav::LayoutBlocks L = blocksOfSize(static_cast<int>(e.size()));
  // The filter's sensor states are residuals (true minus estimate): the record holds estimate
  // minus truth like every other channel. The GPS error state is already estimate minus truth.
  for (int i = 0; i < 3; ++i) {
    if (L.gyro_drift.dof) r.gyro_err_b_dph[i] = -kRadPerSecToDegPerHour * e(L.gyro_drift.index + i);
    if (L.accel_bias.dof) r.accel_err_b_mg[i] = -kMpsToMg * e(L.accel_bias.index + i);
    if (L.gps_error.dof) r.gps_err_enu_m[i] = e(L.gps_error.index + i);
    if (L.gyro_scale.dof) r.gyro_scale_err_ppm[i] = -kPpm * e(L.gyro_scale.index + i);
    if (L.accel_scale.dof) r.accel_scale_err_ppm[i] = -kPpm * e(L.accel_scale.index + i);
  }
  for (int k = 0; k < L.gyro_g_sensitivity.dof; ++k)
    r.gyro_gsens_err_dphpg[k] = -kRadPerSecPerMps2ToDphPerG * e(L.gyro_g_sensitivity.index + k);
}

void setErrorsFromState(EpochRecord& r, const Eigen::Ref<const Eigen::VectorXd>& e,
                        const Eigen::Ref<const Eigen::MatrixXd>& P, double lat, double h) {
  if (P.rows() != e.size() || P.cols() != e.size())
    fail("setErrorsFromState: error state of size " + std::to_string(e.size()) + " with a " + std::to_string(P.rows()) +
         "x" + std::to_string(P.cols()) + " covariance");
  setErrorsFromState(r, e, lat, h);
  const Eigen::VectorXd s = errorStateToMetresScale(static_cast<int>(e.size()), lat, h);
  const auto sigma = [&](int i) { return s(i) * std::sqrt(P(i, i)); };  // NaN for a negative variance
  const int p = nav::state::kPos.index, v = nav::state::kVel.index, a = nav::state::kAtt.index;
  r.pos_sigma_enu_m = {sigma(p + 1), sigma(p), sigma(p + 2)};
  r.vel_sigma_enu_mps = {sigma(v), sigma(v + 1), sigma(v + 2)};
  r.att_sigma_enu_deg = {kRadToDeg * sigma(a), kRadToDeg * sigma(a + 1), kRadToDeg * sigma(a + 2)};
  const nav::LayoutBlocks L = blocksOfSize(static_cast<int>(e.size()));
  for (int i = 0; i < 3; ++i) {
    if (L.gyro_drift.dof) r.gyro_sigma_b_dph[i] = kRadPerSecToDegPerHour * sigma(L.gyro_drift.index + i);
    if (L.accel_bias.dof) r.accel_sigma_b_mg[i] = kMpsToMg * sigma(L.accel_bias.index + i);
    if (L.gps_error.dof) r.gps_sigma_enu_m[i] = sigma(L.gps_error.index + i);
    if (L.gyro_scale.dof) r.gyro_scale_sigma_ppm[i] = kPpm * sigma(L.gyro_scale.index + i);
    if (L.accel_scale.dof) r.accel_scale_sigma_ppm[i] = kPpm * sigma(L.accel_scale.index + i);
  }
  for (int k = 0; k < L.gyro_g_sensitivity.dof; ++k)
    r.gyro_gsens_sigma_dphpg[k] = kRadPerSecPerMps2ToDphPerG * sigma(L.gyro_g_sensitivity.index + k);

  const auto value = [](const NeesResult& res, int dof) { return ChiSquareValue{res.ok() ? res.value : kNaN, dof}; };
  const int n = static_cast<int>(e.size());
  // A sensor state given zero sigma (a scenario without that error: an optional block, or the
  // 48-state layout's drift when the truth has neither turn-on constant nor rate random walk) is a
  // known constant: zero variance, and for a filter that is right, zero error. Such states carry
  // no degree of freedom and leave the whole-state NEES (its dof too); a zero-variance state with
  // a non-zero error makes it +inf (the filter claims to know a value it has wrong). The
  // navigation states are not treated so: a zero variance there is a failed solve, as before.
  Eigen::Index kept = 0;
  bool deterministic_wrong = false;
  Eigen::VectorXi idx(n);
  for (int i = 0; i < n; ++i) {
    if (i >= nav::state::kNav && P(i, i) == 0.0) {
      deterministic_wrong = deterministic_wrong || e(i) != 0.0;
      continue;
    }
    idx(kept++) = i;
  }
  if (kept == n) {
    r.nees[index(NeesGroup::kState)] = value(nees(e, P), n);
  } else if (deterministic_wrong) {
    r.nees[index(NeesGroup::kState)] = {std::numeric_limits<double>::infinity(), static_cast<int>(kept)};
  } else {
    Eigen::VectorXd e_k(kept);
    Eigen::MatrixXd P_k(kept, kept);
    for (Eigen::Index a = 0; a < kept; ++a) {
      e_k(a) = e(idx(a));
      for (Eigen::Index b = 0; b < kept; ++b) P_k(a, b) = P(idx(a), idx(b));
    }
    r.nees[index(NeesGroup::kState)] = value(nees(e_k, P_k), static_cast<int>(kept));
  }
  const std::pair<NeesGroup, nav::StateBlock> blocks[] = {
      {NeesGroup::kPosition, nav::state::kPos},   {NeesGroup::kVelocity, nav::state::kVel},
      {NeesGroup::kAttitude, nav::state::kAtt},   {NeesGroup::kGyro, L.gyro_drift},
      {NeesGroup::kAccel, L.accel_bias},          {NeesGroup::kGpsError, L.gps_error},
      {NeesGroup::kGyroScale, L.gyro_scale},      {NeesGroup::kAccelScale, L.accel_scale},
      {NeesGroup::kGyroGSens, L.gyro_g_sensitivity},
      {NeesGroup::kHeading, nav::StateBlock{nav::state::kAtt.index + 2, 1}},
      {NeesGroup::kGyroMisalign, L.gyro_misalign}, {NeesGroup::kAccelMisalign, L.accel_misalign},
      {NeesGroup::kGyroWander, L.gyro_wander}};
  for (const auto& [g, b] : blocks) {
    if (b.dof == 0 || b.index + b.dof > n) continue;
    // An optional block at zero sigma throughout is not estimated: its group stays absent.
    if (b.index >= nav::state::kNav && (P.diagonal().segment(b.index, b.dof).array() == 0.0).all() &&
        (e.segment(b.index, b.dof).array() == 0.0).all())
      continue;
    r.nees[index(g)] = value(nees(e.segment(b.index, b.dof), P.block(b.index, b.index, b.dof, b.dof)), b.dof);
  }
}

// ---------------------------------------------------------------------------------------------

void TrialOrder::check(std::int64_t trial, std::int64_t epoch, const char* who) {
  if (trial < 0) fail(std::string(who) + ": EpochRecord.trial must be >= 0, got " + std::to_string(trial));
  if (trial < trial_)
    fail(std::string(who) + ": record of trial " + std::to_string(trial) + " after trial " + std::to_string(trial_) +
         ": trials must be added in increasing index, each trial's records together");
  if (trial == trial_ && epoch <= epoch_)
    fail(std::string(who) + ": trial " + std::to_string(trial) + ": epoch " + std::to_string(epoch) + " after epoch " +
         std::to_string(epoch_) + ": a trial's records must be added in increasing time, each epoch once");
  if (trial > trial_) {
    trial_ = trial;
    ++trials_;
  }
  epoch_ = epoch;
}

EpochStatistics::EpochStatistics(EpochGrid grid, double confidence, std::size_t expected_epochs)
    : grid_(grid), confidence_(confidence) {
  checkGrid(grid_);
  checkConfidence(confidence_);
  sums_.reserve(expected_epochs);
}

std::int64_t EpochStatistics::epochIndex(double t) const { return gridIndex(grid_, t, "EpochStatistics"); }

void EpochStatistics::add(const EpochRecord& r) {
  const std::int64_t k = epochIndex(r.t);
  order_.check(r.trial, k, "EpochStatistics::add");
  if (static_cast<std::size_t>(k) >= sums_.size()) sums_.resize(static_cast<std::size_t>(k) + 1);
  EpochSums& s = sums_[static_cast<std::size_t>(k)];
  ++s.records;
  if (r.in_outage) ++s.records_in_outage;
  const std::array<double, kChannels> err = r.channelErrors();
  const std::array<double, kChannels> sig = r.channelSigmas();
  for (std::size_t c = 0; c < kChannels; ++c) {
    addMoment(s.error[c], err[c]);
    if (sig[c] >= 0.0) addMoment(s.sigma[c], sig[c]);
  }
  for (std::size_t g = 0; g < kNeesGroups; ++g) addChiSquare(s.nees[g], r.nees[g]);
  addChiSquare(s.nis, r.nis);
  addChiSquare(s.nhc_nis, r.nhc_nis);
  addChiSquare(s.odo_nis, r.odo_nis);
}

EpochStatisticsSummary EpochStatistics::summary() const {
  EpochStatisticsSummary out;
  out.t0 = grid_.t0;
  out.dt = grid_.dt;
  out.confidence = confidence_;
  out.trials = order_.trials();
  out.epochs.resize(sums_.size());
  BoundsCache cache(confidence_);
  for (std::size_t k = 0; k < sums_.size(); ++k) {
    const EpochSums& s = sums_[k];
    EpochSummary& e = out.epochs[k];
    e.index = static_cast<std::int64_t>(k);
    e.t = epochTime(grid_, e.index);
    e.records = s.records;
    e.records_in_outage = s.records_in_outage;
    for (std::size_t c = 0; c < kChannels; ++c) {
      ChannelStats& cs = e.channels[c];
      cs.count = s.error[c].n;
      if (cs.count > 0) {
        const double n = static_cast<double>(cs.count);
        cs.mean = s.error[c].sum / n;
        cs.rms = std::sqrt(s.error[c].sum_sq / n);
      }
      cs.sigma_count = s.sigma[c].n;
      if (cs.sigma_count > 0) {
        const double n = static_cast<double>(cs.sigma_count);
        cs.sigma_mean = s.sigma[c].sum / n;
        cs.sigma_rms = std::sqrt(s.sigma[c].sum_sq / n);
      }
    }
    for (std::size_t g = 0; g < kNeesGroups; ++g) {
      e.nees[g] = chiSquareStats(s.nees[g], cache);
      tally(out.anees[g], e.nees[g], e);
    }
    e.nis = chiSquareStats(s.nis, cache);
    tally(out.anis, e.nis, e);
    e.nhc_nis = chiSquareStats(s.nhc_nis, cache);
    tally(out.anis_nhc, e.nhc_nis, e);
    e.odo_nis = chiSquareStats(s.odo_nis, cache);
    tally(out.anis_odo, e.odo_nis, e);
  }
  for (InsideFractions& f : out.anees) finish(f);
  finish(out.anis);
  finish(out.anis_nhc);
  finish(out.anis_odo);
  return out;
}

// ---------------------------------------------------------------------------------------------

double percentile(std::span<const double> values, double p) {
  if (!(p >= 0.0 && p <= 1.0)) fail("percentile: p must be in [0, 1], got " + std::to_string(p));
  std::vector<double> x;
  x.reserve(values.size());
  for (double v : values)
    if (std::isfinite(v)) x.push_back(v);
  if (x.empty()) return kNaN;
  std::sort(x.begin(), x.end());
  const double h = static_cast<double>(x.size() - 1) * p;
  const double lo = std::floor(h);
  const std::size_t i = static_cast<std::size_t>(lo);
  if (i + 1 >= x.size()) return x.back();
  return x[i] + (h - lo) * (x[i + 1] - x[i]);
}

QuantileSketch::QuantileSketch()
    : min_(std::numeric_limits<double>::infinity()),
      max_(-std::numeric_limits<double>::infinity()),
      counts_(kBins + 2, 0) {}

double QuantileSketch::lowerEdge(std::size_t i) {
  if (i > kBins + 1) fail("QuantileSketch::lowerEdge: index " + std::to_string(i) + " > " + std::to_string(kBins + 1));
  return i == 0 ? 0.0 : sketchEdges()[i - 1];
}

void QuantileSketch::add(double x) {
  if (!(std::isfinite(x) && x >= 0.0)) fail("QuantileSketch::add: value must be finite and >= 0, got " + std::to_string(x));
  const std::vector<double>& e = sketchEdges();
  // Entries below e_0 go to 0 (underflow), [e_b, e_b+1) to b + 1, at or above e_kBins to kBins + 1.
  const auto i = static_cast<std::size_t>(std::upper_bound(e.begin(), e.end(), x) - e.begin());
  ++counts_[i];
  ++n_;
  min_ = std::min(min_, x);
  max_ = std::max(max_, x);
  sum_ += x;
}

void QuantileSketch::merge(const QuantileSketch& other) {
  for (std::size_t i = 0; i < counts_.size(); ++i) counts_[i] += other.counts_[i];
  n_ += other.n_;
  min_ = std::min(min_, other.min_);
  max_ = std::max(max_, other.max_);
  sum_ += other.sum_;
}

double QuantileSketch::min() const { return n_ > 0 ? min_ : kNaN; }
double QuantileSketch::max() const { return n_ > 0 ? max_ : kNaN; }

double QuantileSketch::percentile(double p) const {
  if (!(p >= 0.0 && p <= 1.0)) fail("QuantileSketch::percentile: p must be in [0, 1], got " + std::to_string(p));
  if (n_ == 0) return kNaN;
  const std::vector<double>& e = sketchEdges();
  const auto representative = [&](std::size_t i) {
    double v;
    if (i == 0)
      v = 0.5 * (min_ + kLow);
    else if (i == kBins + 1)
      v = std::sqrt(e[kBins] * max_);
    else
      v = std::sqrt(e[i - 1] * e[i]);
    return std::clamp(v, min_, max_);
  };
  // Estimate of the order statistic of rank k (0-based): the extremes are exact.
  const auto orderStatistic = [&](std::int64_t k) {
    if (k <= 0) return min_;
    if (k >= n_ - 1) return max_;
    std::int64_t below = 0;
    for (std::size_t i = 0; i < counts_.size(); ++i) {
      below += counts_[i];
      if (below > k) return representative(i);
    }
    return max_;  // not reached: the counts sum to n_
  };
  const double h = static_cast<double>(n_ - 1) * p;
  const double lo = std::floor(h);
  const auto k = static_cast<std::int64_t>(lo);
  const double x0 = orderStatistic(k);
  if (k + 1 >= n_) return x0;
  return x0 + (h - lo) * (orderStatistic(k + 1) - x0);
}

std::vector<std::int64_t> OutageStatistics::curveEpochs(std::int64_t first_epoch, std::int64_t end_epoch,
                                                        std::span<const std::int64_t> checkpoint_epochs) {
  if (end_epoch <= first_epoch) return {};
  for (std::int64_t k : checkpoint_epochs)
    if (k < first_epoch || k >= end_epoch)
      fail("OutageStatistics::curveEpochs: checkpoint epoch " + std::to_string(k) + " is outside [" +
           std::to_string(first_epoch) + ", " + std::to_string(end_epoch) + ")");
  const std::int64_t n = end_epoch - first_epoch, last = end_epoch - 1;
  const auto K = static_cast<std::int64_t>(kMaxCurvePoints);
  std::vector<std::int64_t> out;
  if (n <= K) {
    out.reserve(static_cast<std::size_t>(n));
    for (std::int64_t k = first_epoch; k < end_epoch; ++k) out.push_back(k);
    return out;
  }
  // The checkpoints other than the last epoch take a point each; m more are spread evenly over the
  // window's other epochs (the sequence S of first_epoch .. last without those checkpoints, in
  // which the j-th point is S[round(j (|S| - 1) / (m - 1))]: S[0] and the last epoch among them).
  std::vector<std::int64_t> fixed(checkpoint_epochs.begin(), checkpoint_epochs.end());
  std::sort(fixed.begin(), fixed.end());
  fixed.erase(std::unique(fixed.begin(), fixed.end()), fixed.end());
  std::erase(fixed, last);
  const auto e = static_cast<std::int64_t>(fixed.size());
  const std::int64_t s_size = n - e;  // >= 1: the last epoch is in S
  const std::int64_t m = std::min(s_size, std::max<std::int64_t>(2, K - e));
  out.reserve(static_cast<std::size_t>(m + e));
  std::size_t next_fixed = 0;  // the fixed epochs below the current point are already out
  std::int64_t skipped = 0;    // fixed epochs at or below the current point
  for (std::int64_t j = 0; j < m; ++j) {
    // Round half up of j (s_size - 1) / (m - 1) in integers (m == 1 only if s_size == 1).
    const std::int64_t i = m > 1 ? (2 * j * (s_size - 1) + (m - 1)) / (2 * (m - 1)) : 0;
    std::int64_t k = first_epoch + i + skipped;  // S[i]: skip the fixed epochs at or below it
    while (next_fixed < fixed.size() && fixed[next_fixed] <= k) {
      out.push_back(fixed[next_fixed++]);
      ++skipped;
      ++k;
    }
    out.push_back(k);
  }
  while (next_fixed < fixed.size()) out.push_back(fixed[next_fixed++]);  // not reached: the last epoch is above them
  return out;
}

OutageStatistics::OutageStatistics(std::vector<OutageSpan> windows, EpochGrid grid, std::vector<double> checkpoint_offsets)
    : grid_(grid) {
  checkGrid(grid_);
  for (std::size_t j = 0; j < checkpoint_offsets.size(); ++j)
    if (!(checkpoint_offsets[j] > 0.0 && std::isfinite(checkpoint_offsets[j])))
      fail("OutageStatistics: checkpoint offset [" + std::to_string(j) + "] must be > 0, got " +
           std::to_string(checkpoint_offsets[j]));
  constexpr double kEps = 1e-6;  // in epochs: start and end times that sit on the grid are on it
  for (std::size_t i = 0; i < windows.size(); ++i) {
    const OutageSpan& w = windows[i];
    const std::string name = "OutageStatistics: outages[" + std::to_string(i) + "]";
    if (!std::isfinite(w.start)) fail(name + ".start must be finite");
    if (!(w.duration >= 0.0 && std::isfinite(w.duration))) fail(name + ".duration must be >= 0");
    if (i > 0 && w.start < windows[i - 1].start + windows[i - 1].duration)
      fail(name + ".start = " + std::to_string(w.start) + " s: outages must be in time order and not overlap");

    Window win;
    win.span = w;
    const auto firstAtOrAfter = [&](double t) {
      return std::max<std::int64_t>(0, static_cast<std::int64_t>(std::ceil((t - grid_.t0) / grid_.dt - kEps)));
    };
    win.first_epoch = firstAtOrAfter(w.start);
    win.end_epoch = std::max(win.first_epoch, firstAtOrAfter(w.start + w.duration));
    if (win.end_epoch > win.first_epoch) {
      for (double offset : checkpoint_offsets) {
        if (offset > w.duration + kEps * grid_.dt) continue;  // the outage is not that long
        std::int64_t k = static_cast<std::int64_t>(std::floor((w.start + offset - grid_.t0) / grid_.dt + kEps));
        k = std::min(k, win.end_epoch - 1);
        if (k < win.first_epoch) continue;
        win.checkpoints.push_back({offset, k, {}, {}});
      }
      win.checkpoints.push_back({kNaN, win.end_epoch - 1, {}, {}});
      std::vector<std::int64_t> checkpoint_epochs;
      for (const Checkpoint& c : win.checkpoints) checkpoint_epochs.push_back(c.epoch);
      win.curve_epochs = curveEpochs(win.first_epoch, win.end_epoch, checkpoint_epochs);
      win.curve.resize(win.curve_epochs.size());
    }
    windows_.push_back(std::move(win));
  }
  for (std::size_t w = 0; w < windows_.size(); ++w)
    for (std::size_t c = 0; c < windows_[w].checkpoints.size(); ++c) slots_.push_back({windows_[w].checkpoints[c].epoch, w, c});
  std::stable_sort(slots_.begin(), slots_.end(), [](const Slot& a, const Slot& b) { return a.epoch < b.epoch; });
}

void OutageStatistics::add(const EpochRecord& r) {
  const std::int64_t k = gridIndex(grid_, r.t, "OutageStatistics::add");
  order_.check(r.trial, k, "OutageStatistics::add");
  const double horizontal = r.horizontalError();
  const double vertical = std::abs(r.verticalError());
  // The windows are sorted and disjoint: only the last one starting at or before k can hold it.
  const auto after = std::upper_bound(windows_.begin(), windows_.end(), k,
                                      [](std::int64_t kk, const Window& w) { return kk < w.first_epoch; });
  if (after != windows_.begin()) {
    Window& w = *std::prev(after);
    if (k < w.end_epoch && std::isfinite(horizontal)) {
      const auto it = std::lower_bound(w.curve_epochs.begin(), w.curve_epochs.end(), k);
      if (it != w.curve_epochs.end() && *it == k) w.curve[static_cast<std::size_t>(it - w.curve_epochs.begin())].add(horizontal);
    }
  }
  const auto [lo, hi] = std::equal_range(slots_.begin(), slots_.end(), Slot{k, 0, 0},
                                         [](const Slot& a, const Slot& b) { return a.epoch < b.epoch; });
  if (lo == hi) return;
  for (auto it = lo; it != hi; ++it) {
    Checkpoint& c = windows_[it->window].checkpoints[it->checkpoint];
    if (std::isfinite(horizontal)) c.horizontal.add(horizontal);
    if (std::isfinite(vertical)) c.vertical.add(vertical);
  }
}

std::size_t OutageStatistics::storageBytes() const {
  std::size_t bytes = sizeof(*this) + windows_.capacity() * sizeof(Window) + slots_.capacity() * sizeof(Slot);
  for (const Window& w : windows_) {
    bytes += w.checkpoints.capacity() * sizeof(Checkpoint);
    for (const Checkpoint& c : w.checkpoints)
      bytes += c.horizontal.storageBytes() + c.vertical.storageBytes() - 2 * sizeof(QuantileSketch);  // inline part counted above
    bytes += w.curve_epochs.capacity() * sizeof(std::int64_t);
    bytes += (w.curve.capacity() - w.curve.size()) * sizeof(QuantileSketch);
    for (const QuantileSketch& q : w.curve) bytes += q.storageBytes();
  }
  return bytes;
}

OutageSummary OutageStatistics::summary(const EpochStatistics& epochs, int hold_epochs) const {
  if (epochs.grid().t0 != grid_.t0 || epochs.grid().dt != grid_.dt)
    fail("OutageStatistics::summary: the EpochStatistics use a different epoch grid");
  if (hold_epochs < 1) fail("OutageStatistics::summary: hold_epochs must be >= 1, got " + std::to_string(hold_epochs));
  const std::span<const EpochSums> sums = epochs.sums();
  const auto n_epochs = static_cast<std::int64_t>(sums.size());
  BoundsCache cache(epochs.confidence());
  const auto inside = [&](std::int64_t k, std::size_t g) {
    return chiSquareStats(sums[static_cast<std::size_t>(k)].nees[g], cache).inside();
  };

  OutageSummary out;
  out.hold_epochs = hold_epochs;
  for (std::size_t w = 0; w < windows_.size(); ++w) {
    const Window& win = windows_[w];
    OutageWindowSummary ws;
    ws.start = win.span.start;
    ws.duration = win.span.duration;
    ws.first_epoch = win.first_epoch;
    ws.end_epoch = win.end_epoch;
    for (const Checkpoint& c : win.checkpoints) {
      CheckpointSummary cs;
      cs.nominal_offset = c.nominal_offset;
      cs.epoch = c.epoch;
      cs.offset = epochTime(grid_, c.epoch) - win.span.start;
      cs.horizontal = percentileStats(c.horizontal);
      cs.vertical = percentileStats(c.vertical);
      ws.checkpoints.push_back(cs);
    }
    for (std::size_t i = 0; i < win.curve.size(); ++i) {
      CurvePoint p;
      p.epoch = win.curve_epochs[i];
      p.offset = epochTime(grid_, p.epoch) - win.span.start;
      p.horizontal = percentileStats(win.curve[i]);
      ws.curve.push_back(p);
    }

    const std::int64_t in_end = std::min(win.end_epoch, n_epochs);
    const std::int64_t search_end = w + 1 < windows_.size() ? std::min(windows_[w + 1].first_epoch, n_epochs) : n_epochs;
    const double t_return = win.span.start + win.span.duration;
    for (std::size_t g = 0; g < kNeesGroups; ++g) {
      std::int64_t n = 0, dof = 0;
      double sum = 0.0;
      for (std::int64_t k = win.first_epoch; k < in_end; ++k) {
        const ChiSquareSums& s = sums[static_cast<std::size_t>(k)].nees[g];
        n += s.n;
        dof += s.dof;
        sum += s.sum;
      }
      MeanNees& m = ws.mean_nees[g];
      m.count = n;
      if (n > 0) {
        m.mean = sum / static_cast<double>(n);
        m.mean_dof = static_cast<double>(dof) / static_cast<double>(n);
      }

      std::int64_t run = 0;
      for (std::int64_t k = win.end_epoch; k < search_end; ++k) {
        run = inside(k, g) ? run + 1 : 0;
        if (run == hold_epochs) {
          const std::int64_t k0 = k - hold_epochs + 1;
          ws.recovery[g] = {std::max(0.0, epochTime(grid_, k0) - t_return), k0};
          break;
        }
      }
    }
    out.windows.push_back(std::move(ws));
  }
  return out;
}

}  // namespace analysis
