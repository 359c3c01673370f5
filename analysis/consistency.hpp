// Streaming Monte Carlo statistics of navigation errors and filter consistency (NEES / NIS).
//
// Model: N seeded trials of one scenario; in each trial every estimator produces one EpochRecord per
// output epoch (a fixed time grid t_k = t0 + k dt, 1 Hz in the engine). Errors are "estimate minus
// truth" (nav/error_state.hpp), resolved in l = east, north, up; position and velocity errors in
// m and m/s, attitude errors (the misalignment eps of error_state.hpp) in degrees, because these
// records are what the report shows.
//
// Consistency (Bar-Shalom, Li, Kirubarajan 2001, sec. 5.4; ../shared/references.md): for a
// consistent filter NEES = e' P^-1 e of one run is chi-square with n dof, so N * ANEES over N
// independent runs is chi-square with N n dof. When the runs at an epoch carry different dof (a
// NIS of a 6-row and of a 3-row GPS update), the sum of the NIS is chi-square with the summed dof,
// and that sum is what the bounds here use.
//
// Determinism and memory: one accumulator per estimator. Records must be added trial by trial in
// increasing trial index and, within a trial, in increasing time (the engine runs a block of
// trials in parallel and folds their records in trial order); add() enforces that order, so the
// floating-point sums, and every result, are bit-identical for any thread count. EpochStatistics
// holds a fixed-size block of sums per epoch (sizeof(EpochSums) = 2,288 bytes; 3600 epochs = 8.2 MB)
// and nothing per trial. OutageStatistics keeps no per-trial values either: each checkpoint holds
// two fixed-size QuantileSketch histograms (horizontal, vertical) of 5081 int64 bin counts plus
// the exact count, min, max and sum (40,704 bytes each), 81,424 bytes per checkpoint with its
// bookkeeping, whatever the number of trials (10 windows x 4 checkpoints = 3.3 MB); percentiles
// are resolved to 0.25 % (see QuantileSketch). The drift curve of each window (the horizontal
// error's percentiles through the outage, for the report's drift figure) adds one more
// QuantileSketch (40,704 bytes) per curve point, and a window has at most
// OutageStatistics::kMaxCurvePoints = 256 points whatever its length and the grid rate: every
// grid epoch of an outage of up to 256 epochs (a 60 s outage at 1 Hz: 60 points, 2.4 MB), and
// for a longer outage 256 of its epochs, every checkpoint's among them and the others evenly
// spaced (OutageStatistics::curveEpochs), so at most 10.4 MB per window and estimator for a
// 7,000 s outage at 1 Hz or a 60 s one at 100 Hz alike. The storage (storageBytes()) is thus a
// fixed function of the windows and their checkpoints (of a window's length only below 256
// epochs), independent of the trials, of the outage lengths beyond that and of the grid rate.
//
// The result views (EpochStatisticsSummary, OutageSummary) are plain structs of 8-byte fields and
// std::vectors, with name helpers, for a JSON writer; nothing here depends on a JSON library.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <span>
#include <vector>

namespace analysis {

inline constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// ---------------------------------------------------------------------------------------------
// Chi-square bounds and NEES.

struct ChiSquareInterval {
  double lower = kNaN;
  double upper = kNaN;
  bool contains(double x) const { return lower <= x && x <= upper; }
};

// Two-sided `confidence` interval for the average of `runs` independent chi-square(dof_per_run)
// variables: [chi2inv((1 - c) / 2, runs dof), chi2inv((1 + c) / 2, runs dof)] / runs
// (Bar-Shalom et al. 2001, sec. 5.4). Throws std::runtime_error unless dof_per_run > 0, runs >= 1
// and 0 < confidence < 1.
ChiSquareInterval chiSquareBounds(double dof_per_run, int runs, double confidence = 0.95);

// The same for runs whose dof differ: the sum of the runs' dof is total_dof.
ChiSquareInterval chiSquareBoundsTotalDof(double total_dof, std::int64_t runs, double confidence = 0.95);

enum class NeesStatus {
  kOk,
  kBadInput,             // a non-finite entry, or a diagonal entry of the covariance <= 0
  kNotPositiveDefinite,  // the LDLT factor has a non-positive pivot
  kIllConditioned,       // reciprocal condition number of the equilibrated covariance < 1e-12
};
const char* toString(NeesStatus s);

struct NeesResult {
  NeesStatus status = NeesStatus::kBadInput;
  double value = kNaN;  // NaN unless status == kOk
  bool ok() const { return status == NeesStatus::kOk; }
};

// e' P^-1 e by a pivoted LDLT. Units: any consistent diagonal units work, including the filter's
// native mix of rad (lat, lon), m, m/s, rad, rad/s, m/s^2. NEES is invariant to a diagonal rescaling
// e -> D e, P -> D P D, and the solve uses exactly such a rescaling internally: P is equilibrated to
// its correlation matrix (D = diag(P)^-1/2) before factorising. That is the best diagonal scaling
// within a factor sqrt(n) (van der Sluis) and subsumes converting lat/lon to metres, so the caller
// does not have to (errorStateToMetresScale below gives that conversion for the record fields).
// The condition check is made on the equilibrated matrix, so it reflects correlation, not units.
// Throws std::runtime_error if the sizes do not match (a programming error); numerical trouble is
// reported in the status, never as a garbage value.
NeesResult nees(const Eigen::Ref<const Eigen::VectorXd>& e, const Eigen::Ref<const Eigen::MatrixXd>& P);

// Diagonal D (size n, n >= 3) that converts the error state of nav/error_state.hpp to metres in
// its position block at geodetic latitude lat [rad] and height h [m]: D = [M + h, (N + h) cos(lat),
// 1, ...], i.e. dlat -> north [m], dlon -> east [m]; every other entry is 1.
Eigen::VectorXd errorStateToMetresScale(int n, double lat, double h);

// ---------------------------------------------------------------------------------------------
// Per-epoch records.

// The NEES groups: the whole error state and its blocks (nav/error_state.hpp); the gyro-drift and
// accelerometer-bias blocks exist only for the 15-state filters.
// The blocks after kAccel exist only in the layouts that carry them (nav/error_state.hpp).
// kHeading is the up component of the attitude error alone (1 dof): for a land vehicle near level,
// minus its azimuth error, the state a straight drive at constant speed does not observe.
enum class NeesGroup : int {
  kState = 0, kPosition, kVelocity, kAttitude, kGyro, kAccel, kGpsError, kGyroScale, kAccelScale, kGyroGSens, kHeading,
  kGyroMisalign, kAccelMisalign, kGyroWander
};
inline constexpr std::size_t kNeesGroups = 14;
// "state", "position", "velocity", "attitude", "gyro", "accel", "gps_error", "gyro_scale", "accel_scale",
// "gyro_gsens" (9 dof), "heading" (1 dof), "gyro_misalign", "accel_misalign" (6 dof each), "gyro_wander"
// (summary.json; epochs.csv has the ANEES columns of the groups up to heading)
const char* toString(NeesGroup g);

// A chi-square statistic of one run; dof == 0 means absent (no covariance, no update).
struct ChiSquareValue {
  double value = kNaN;
  int dof = 0;
  bool present() const { return dof > 0; }
};

// Scalar error channels. PosU is the vertical error (signed); the norms are Euclidean.
enum class Channel : int {
  kPosE = 0, kPosN, kPosU, kPosHorizontal,
  kVelE, kVelN, kVelU, kVelNorm,
  kAttE, kAttN, kAttU, kAttNorm,
  kGyroX, kGyroY, kGyroZ,     // gyro drift estimate minus truth, body axes [deg/h]
  kAccelX, kAccelY, kAccelZ,  // accelerometer bias estimate minus truth, body axes [mg]
  kGpsErrE, kGpsErrN, kGpsErrU,           // GPS Gauss-Markov error estimate minus truth, E, N, U [m]
  kGyroScaleX, kGyroScaleY, kGyroScaleZ,  // gyro scale factor estimate minus truth, body axes [ppm]
  kAccelScaleX, kAccelScaleY, kAccelScaleZ,  // accelerometer scale factor [ppm]
  kGyroGSensFirst,  // 9 channels: gyro g-sensitivity G_ij estimate minus truth, row by row [deg/h per g]
};
inline constexpr std::size_t kChannels = 36;
const char* toString(Channel c);  // JSON-friendly, with the unit: "pos_e_m", ..., "att_norm_deg"
constexpr std::size_t index(Channel c) { return static_cast<std::size_t>(c); }
constexpr std::size_t index(NeesGroup g) { return static_cast<std::size_t>(g); }

// One trial, one estimator, one output epoch. Fields an estimator cannot provide stay NaN (errors,
// sigmas) or absent (dof 0): ins_only and gps_only have no covariance, gps_only has no attitude.
struct EpochRecord {
  std::int64_t trial = 0;  // Monte Carlo trial index (the order key, see the file comment)
  double t = kNaN;         // output epoch [s], on the accumulator's grid
  bool in_outage = false;  // the epoch is inside a GPS outage window

  // Estimate minus truth, l-frame components E, N, U.
  std::array<double, 3> pos_err_enu_m{kNaN, kNaN, kNaN};
  std::array<double, 3> vel_err_enu_mps{kNaN, kNaN, kNaN};
  std::array<double, 3> att_err_enu_deg{kNaN, kNaN, kNaN};
  // The filter's 1-sigma for the same components (square roots of the covariance diagonal).
  std::array<double, 3> pos_sigma_enu_m{kNaN, kNaN, kNaN};
  std::array<double, 3> vel_sigma_enu_mps{kNaN, kNaN, kNaN};
  std::array<double, 3> att_sigma_enu_deg{kNaN, kNaN, kNaN};
  // Sensor-error states (ekf15 only): estimate minus truth in body axes, and the filter's sigma.
  std::array<double, 3> gyro_err_b_dph{kNaN, kNaN, kNaN};
  std::array<double, 3> accel_err_b_mg{kNaN, kNaN, kNaN};
  std::array<double, 3> gyro_sigma_b_dph{kNaN, kNaN, kNaN};
  std::array<double, 3> accel_sigma_b_mg{kNaN, kNaN, kNaN};
  // The optional layout blocks (18, 21, 24 states), the same way: GPS error E, N, U [m], scale
  // factors per body axis [ppm].
  std::array<double, 3> gps_err_enu_m{kNaN, kNaN, kNaN};
  std::array<double, 3> gps_sigma_enu_m{kNaN, kNaN, kNaN};
  std::array<double, 3> gyro_scale_err_ppm{kNaN, kNaN, kNaN};
  std::array<double, 3> gyro_scale_sigma_ppm{kNaN, kNaN, kNaN};
  std::array<double, 3> accel_scale_err_ppm{kNaN, kNaN, kNaN};
  std::array<double, 3> accel_scale_sigma_ppm{kNaN, kNaN, kNaN};
  // Gyro g-sensitivity G_ij (27, 33 states), row by row [deg/h per g].
  std::array<double, 9> gyro_gsens_err_dphpg{kNaN, kNaN, kNaN, kNaN, kNaN, kNaN, kNaN, kNaN, kNaN};
  std::array<double, 9> gyro_gsens_sigma_dphpg{kNaN, kNaN, kNaN, kNaN, kNaN, kNaN, kNaN, kNaN, kNaN};

  // NEES of the whole error state (dof 9 or 15) and of the position, velocity, attitude, gyro and
  // accel blocks (dof 3 each; the last two only with 15 states), indexed by NeesGroup. A failed
  // solve: dof > 0 with value NaN (counted as failed).
  std::array<ChiSquareValue, kNeesGroups> nees{};
  // NIS of the GPS update at this epoch, if one was attempted (dof 6 or 3). Include gated-out
  // innovations too: leaving them out would bias the ANIS low.
  ChiSquareValue nis{};
  // NIS of the non-holonomic constraint's last update before this epoch (nav/nhc.hpp; dof 2).
  ChiSquareValue nhc_nis{};
  // NIS of the wheel odometer's last update before this epoch (nav/odometer.hpp; dof 1).
  ChiSquareValue odo_nis{};

  double horizontalError() const;  // hypot(E, N) [m]
  double verticalError() const { return pos_err_enu_m[2]; }
  // All channels, errors and sigmas. The sigma of a norm is the root of the summed variances
  // (the RMS a consistent filter predicts for that norm).
  std::array<double, kChannels> channelErrors() const;
  std::array<double, kChannels> channelSigmas() const;
};

// Fills the error fields of r from the error state e (nav/error_state.hpp conventions, in the
// order of the layout its size names: 9, 15, 18, 21 or 24; another size >= 9 is read as the
// 15-state order as far as it goes) at geodetic lat [rad], h [m]. Sigmas and NEES are left absent.
void setErrorsFromState(EpochRecord& r, const Eigen::Ref<const Eigen::VectorXd>& e, double lat, double h);
// The same, plus sigmas from diag(P) and the NEES of the whole state and of each 3-block it has.
void setErrorsFromState(EpochRecord& r, const Eigen::Ref<const Eigen::VectorXd>& e,
                        const Eigen::Ref<const Eigen::MatrixXd>& P, double lat, double h);

// ---------------------------------------------------------------------------------------------
// Accumulators.

// The output time grid t_k = t0 + k dt. A record's time must lie within 1e-3 dt of a grid point
// with k >= 0 (k < 1e8).
struct EpochGrid {
  double t0 = 0.0;  // [s]
  double dt = 1.0;  // [s]
};

// Sums of a scalar over the records of one epoch that had a finite value.
struct MomentSums {
  std::int64_t n = 0;
  double sum = 0.0;
  double sum_sq = 0.0;
};

struct ChiSquareSums {
  std::int64_t n = 0;       // runs with a valid value
  std::int64_t dof = 0;     // their summed dof
  std::int64_t failed = 0;  // runs with dof > 0 but no valid value (failed solve)
  double sum = 0.0;
};

// The whole state kept for one epoch: 8-byte fields only, no padding (memcmp-able).
struct EpochSums {
  std::int64_t records = 0;
  std::int64_t records_in_outage = 0;
  std::array<MomentSums, kChannels> error{};
  std::array<MomentSums, kChannels> sigma{};
  std::array<ChiSquareSums, kNeesGroups> nees{};
  ChiSquareSums nis{};
  ChiSquareSums nhc_nis{};
  ChiSquareSums odo_nis{};
};

// Enforces the add() order contract: trials in increasing index, each trial's records contiguous
// and in increasing epoch index.
class TrialOrder {
 public:
  // Throws std::runtime_error if (trial, epoch) does not come after the previous record.
  void check(std::int64_t trial, std::int64_t epoch, const char* who);
  std::int64_t trials() const { return trials_; }

 private:
  std::int64_t trial_ = -1;
  std::int64_t epoch_ = -1;
  std::int64_t trials_ = 0;
};

// Result view of EpochStatistics.
struct ChannelStats {
  std::int64_t count = 0;  // records with a finite error
  double mean = kNaN;
  double rms = kNaN;
  std::int64_t sigma_count = 0;  // records with a finite sigma
  double sigma_mean = kNaN;      // mean of the filter's sigma
  double sigma_rms = kNaN;       // root of the mean filter variance: compare with rms
};

struct ChiSquareStats {
  std::int64_t count = 0;   // runs that contributed
  std::int64_t dof = 0;     // their summed dof
  std::int64_t failed = 0;  // runs whose NEES solve failed (excluded)
  double average = kNaN;    // ANEES / ANIS
  double lower = kNaN;      // chiSquareBoundsTotalDof(dof, count, confidence)
  double upper = kNaN;
  bool present() const { return count > 0; }
  bool inside() const { return count > 0 && lower <= average && average <= upper; }
};

struct EpochSummary {
  std::int64_t index = 0;
  double t = kNaN;  // [s]
  std::int64_t records = 0;
  std::int64_t records_in_outage = 0;
  std::array<ChannelStats, kChannels> channels{};
  std::array<ChiSquareStats, kNeesGroups> nees{};
  ChiSquareStats nis{};
  ChiSquareStats nhc_nis{};
  ChiSquareStats odo_nis{};
  // An epoch is "in outage" only if every record there says so, "GPS available" only if none
  // does; epochs with mixed flags (randomised outages) count in neither subset.
  bool inOutage() const { return records > 0 && records_in_outage == records; }
  bool gpsAvailable() const { return records > 0 && records_in_outage == 0; }
};

// Epochs whose ANEES (ANIS) is present, and how many of them lie inside the bounds.
struct InsideFraction {
  std::int64_t epochs = 0;
  std::int64_t inside = 0;
  double fraction = kNaN;
};

struct InsideFractions {
  InsideFraction all, in_outage, gps_available;
};

struct EpochStatisticsSummary {
  double t0 = 0.0, dt = 1.0, confidence = 0.95;
  std::int64_t trials = 0;
  std::vector<EpochSummary> epochs;  // index 0 .. last epoch seen
  std::array<InsideFractions, kNeesGroups> anees{};
  InsideFractions anis{};
  InsideFractions anis_nhc{};  // of the non-holonomic constraint's NIS (epochs with its updates)
  InsideFractions anis_odo{};  // of the wheel odometer's NIS (epochs with its updates)
};

class EpochStatistics {
 public:
  // expected_epochs only reserves storage. Throws unless dt > 0, 0 < confidence < 1.
  explicit EpochStatistics(EpochGrid grid = {}, double confidence = 0.95, std::size_t expected_epochs = 0);

  // One record; see the order contract in the file comment. Throws std::runtime_error on an
  // off-grid or non-finite time or an out-of-order record.
  void add(const EpochRecord& r);

  EpochStatisticsSummary summary() const;

  // Grid index of time t (throws if off the grid).
  std::int64_t epochIndex(double t) const;

  const EpochGrid& grid() const { return grid_; }
  double confidence() const { return confidence_; }
  std::int64_t trials() const { return order_.trials(); }
  std::span<const EpochSums> sums() const { return sums_; }
  // Bytes held: the object plus its per-epoch storage (independent of the number of trials).
  std::size_t storageBytes() const { return sizeof(*this) + sums_.capacity() * sizeof(EpochSums); }

 private:
  EpochGrid grid_;
  double confidence_;
  TrialOrder order_;
  std::vector<EpochSums> sums_;
};

// ---------------------------------------------------------------------------------------------
// Outages.

// GPS is absent on [start, start + duration) [s], in the time base of EpochRecord::t.
struct OutageSpan {
  double start = 0.0;
  double duration = 0.0;
};

// Type-7 percentile (linear interpolation between order statistics; R's default, numpy's
// "linear"): with the n values sorted x_0 <= ... <= x_{n-1} and h = (n - 1) p,
// P(p) = x_floor(h) + (h - floor(h)) (x_floor(h)+1 - x_floor(h)). p in [0, 1]; NaN for no values.
double percentile(std::span<const double> values, double p);

// Fixed-size, deterministic quantile sketch of non-negative magnitudes [m]: a histogram of integer
// counts over logarithmically spaced bins, bin b covering [e_b, e_b+1) with e_b = kLow kRatio^b,
// from kLow = 1e-4 m up to e_kBins >= kHigh = 1e7 m, plus an underflow bin [0, kLow) (zeros land
// there) and an overflow bin [e_kBins, inf); the exact count, min, max and sum are kept alongside.
// Why: the Monte Carlo engine must hold memory independent of the number of trials.
//
// percentile(p) follows the type-7 convention of analysis::percentile(): with h = (n - 1) p it
// interpolates linearly between order statistics floor(h) and floor(h) + 1, each estimated by a
// value of the bin holding that rank: the geometric centre sqrt(e_b e_b+1) of a regular bin, the
// midpoint of [min, kLow] for the underflow bin and sqrt(e_kBins max) for the overflow bin, all
// clamped to [min, max]; rank 0 is min and rank n - 1 is max exactly. Resolution: each estimated
// order statistic, and so their convex combination P(p), is within a factor sqrt(kRatio) of the
// exact type-7 value (relative error <= sqrt(1.005) - 1 = 0.25 %) when the two order statistics
// lie in [kLow, e_kBins); in the underflow bin the error is <= kLow / 2 absolute; in the overflow
// bin the estimate only lies in [e_kBins, max]. max() and min() are exact.
//
// Determinism: the counts are integers, so they (and min, max, percentiles) do not depend on the
// order of add() or merge(); sum is a floating-point sum and is bit-identical only for the same
// order (OutageStatistics keeps the trial-order contract, so it is).
class QuantileSketch {
 public:
  static constexpr double kLow = 1e-4;     // [m] lower edge of the first regular bin
  static constexpr double kHigh = 1e7;     // [m] the regular bins reach at least this far
  static constexpr double kRatio = 1.005;  // e_b+1 / e_b: relative bin width 0.5 %
  static constexpr std::size_t kBins = 5079;  // the smallest B with kLow kRatio^B >= kHigh

  QuantileSketch();  // allocates all kBins + 2 counts once

  // Throws std::runtime_error unless x is finite and >= 0.
  void add(double x);
  // Adds another sketch's counts (e.g. another MPI rank's); the counts, min, max and percentiles
  // are the same as if its values had been added here.
  void merge(const QuantileSketch& other);

  std::int64_t count() const { return n_; }
  double min() const;  // NaN when empty
  double max() const;  // NaN when empty
  double sum() const { return sum_; }
  double percentile(double p) const;  // p in [0, 1] (throws otherwise); NaN when empty

  // Lower edge of counts() entry i: 0 for the underflow bin, e_(i-1) for the others.
  static double lowerEdge(std::size_t i);
  // Index 0: underflow, 1 .. kBins: regular bins, kBins + 1: overflow.
  const std::vector<std::int64_t>& counts() const { return counts_; }
  std::size_t storageBytes() const { return sizeof(*this) + counts_.capacity() * sizeof(std::int64_t); }

  bool operator==(const QuantileSketch&) const = default;

 private:
  std::int64_t n_ = 0;
  double min_, max_;  // +inf / -inf while empty
  double sum_ = 0.0;
  std::vector<std::int64_t> counts_;
};

struct PercentileStats {
  std::int64_t count = 0;  // trials with a value
  double p50 = kNaN, p95 = kNaN, max = kNaN;
};

struct CheckpointSummary {
  double nominal_offset = kNaN;  // requested offset into the outage [s]; NaN for the end
  double offset = kNaN;          // offset of the epoch actually used, t_k - start [s]
  std::int64_t epoch = -1;       // grid index of that epoch
  PercentileStats horizontal;    // hypot(E, N) [m]
  PercentileStats vertical;      // |U| [m]
};

struct RecoveryStats {
  // Seconds from GPS return (start + duration) to the first epoch that starts a run of
  // hold_epochs consecutive epochs whose ANEES is inside its bounds; NaN if that does not happen
  // before the next outage starts or the data end.
  double time = kNaN;
  std::int64_t epoch = -1;
};

struct MeanNees {
  std::int64_t count = 0;  // NEES values (trials x epochs) in the outage
  double mean = kNaN;      // their mean (pooled over epochs and trials)
  double mean_dof = kNaN;  // the mean dof: a consistent filter has mean ~ mean_dof
};

// One epoch of an outage's drift curve: percentiles across trials of the horizontal error there.
struct CurvePoint {
  double offset = kNaN;     // t_k - start [s]
  std::int64_t epoch = -1;  // grid index
  PercentileStats horizontal;  // hypot(E, N) [m]
};

struct OutageWindowSummary {
  double start = 0.0, duration = 0.0;
  std::int64_t first_epoch = 0;  // first grid epoch in the outage
  std::int64_t end_epoch = 0;    // first grid epoch at or after GPS returns (one past the outage)
  std::vector<CheckpointSummary> checkpoints;  // the requested offsets that fit, then the end
  // The drift curve, in increasing epoch order: every grid epoch first_epoch .. end_epoch - 1 of a
  // window of at most OutageStatistics::kMaxCurvePoints (256) epochs; of a longer one, exactly 256
  // of them (more only with over 254 checkpoints): every checkpoint's epoch and the others spread
  // evenly over the outage (OutageStatistics::curveEpochs). Each point is an exact grid epoch with
  // the statistics of every value added there; at a checkpoint's epoch it equals that checkpoint's
  // horizontal statistics (the same values go into both sketches). Find a point by its `epoch`,
  // not by its index, since a long outage is sampled.
  std::vector<CurvePoint> curve;
  std::array<MeanNees, kNeesGroups> mean_nees{};
  std::array<RecoveryStats, kNeesGroups> recovery{};
};

struct OutageSummary {
  std::int64_t hold_epochs = 1;
  std::vector<OutageWindowSummary> windows;
};

// Per outage window and trial, the horizontal and vertical error at each checkpoint: the epoch at
// `offset` seconds into the outage (the latest grid epoch at or before start + offset) for each
// requested offset <= duration, and the end (the last grid epoch before start + duration). Both
// are clipped to the last epoch inside the outage, so a 60 s checkpoint of a 60 s outage at 1 Hz is
// the epoch 59 s in, the last one without GPS: the epoch at start + duration already has the fix.
// The windows fix the checkpoint epochs; EpochRecord::in_outage is not consulted here.
// Beside the checkpoints, each window keeps the horizontal error's drift curve: at every grid epoch
// of an outage of up to kMaxCurvePoints epochs, and at kMaxCurvePoints sampled epochs of a longer
// one (curveEpochs), so that memory does not grow with the outage length or the grid rate.
class OutageStatistics {
 public:
  // Throws unless the windows are finite, duration >= 0, sorted and non-overlapping, and the
  // offsets positive.
  OutageStatistics(std::vector<OutageSpan> windows, EpochGrid grid,
                   std::vector<double> checkpoint_offsets = {10.0, 30.0, 60.0});

  void add(const EpochRecord& r);  // same order contract as EpochStatistics::add

  // Percentiles across trials (to the QuantileSketch resolution; max exact), plus the mean NEES and the recovery time read from `epochs`
  // (which must use the same grid). hold_epochs >= 1.
  OutageSummary summary(const EpochStatistics& epochs, int hold_epochs = 1) const;

  struct Checkpoint {
    double nominal_offset;  // NaN for the end
    std::int64_t epoch;
    QuantileSketch horizontal, vertical;  // the trials that had a finite value
  };
  struct Window {
    OutageSpan span;
    std::int64_t first_epoch, end_epoch;
    std::vector<Checkpoint> checkpoints;
    std::vector<std::int64_t> curve_epochs;  // the drift curve's grid epochs, increasing (curveEpochs)
    std::vector<QuantileSketch> curve;       // horizontal error at epoch curve_epochs[i]
  };
  const std::vector<Window>& windows() const { return windows_; }

  // The drift curve of a window holds at most this many points.
  static constexpr std::size_t kMaxCurvePoints = 256;
  // The grid epochs of the drift curve of the window first_epoch .. end_epoch - 1 whose checkpoints
  // sit at checkpoint_epochs (each inside the window; the last epoch is the end checkpoint). A
  // window of n <= kMaxCurvePoints epochs keeps every epoch. A longer one keeps exactly
  // min(n, max(kMaxCurvePoints, e + 2)) epochs, e the number of distinct checkpoint epochs other than the
  // last epoch: those e, plus m = max(2, kMaxCurvePoints - e) spread evenly over the other epochs.
  // With S the window's epochs that are not among the e, in increasing order, point j (0 .. m - 1)
  // is S[round(j (|S| - 1) / (m - 1))] (halves rounded up): S[0] (the first epoch unless it is a
  // checkpoint) and the last epoch among them, neighbours (|S| - 1) / (m - 1) epochs of S apart,
  // to within one epoch of rounding plus one per checkpoint between them. Increasing, no repeats.
  // Throws if a checkpoint epoch lies outside the window.
  static std::vector<std::int64_t> curveEpochs(std::int64_t first_epoch, std::int64_t end_epoch,
                                               std::span<const std::int64_t> checkpoint_epochs);
  // Bytes held: a fixed function of the windows and checkpoints, independent of the trials.
  std::size_t storageBytes() const;

 private:
  EpochGrid grid_;
  TrialOrder order_;
  std::vector<Window> windows_;
  // (epoch, window, checkpoint) sorted by epoch, for the lookup in add().
  struct Slot {
    std::int64_t epoch;
    std::size_t window, checkpoint;
  };
  std::vector<Slot> slots_;
};

}  // namespace analysis
