#include "mc/trial.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <numbers>
#include <stdexcept>
#include <variant>

#include "sim/filter_setup.hpp"
#include "sim/gps_model.hpp"
#include "sim/imu_model.hpp"
#include "sim/odometer_model.hpp"
#include "sim/random.hpp"
#include "sim/scenario_io.hpp"
#include "sim/vehicle_motion.hpp"

namespace mc {

int EstimatorSpec::states() const {
  switch (kind) {
    case EstimatorKind::kInsOnly:
    case EstimatorKind::kEkf15Full:
    case EstimatorKind::kEkf15Paper: return nav::state::kFull;
    case EstimatorKind::kEkf18Gps: return nav::state::kGps;
    case EstimatorKind::kEkf21Scale: return nav::state::kScale;
    case EstimatorKind::kEkf24: return nav::state::kAll;
    case EstimatorKind::kEkf27GSens: return nav::state::kGpsGSens;
    case EstimatorKind::kEkf33: return nav::state::kEvery;
    case EstimatorKind::kEkf48: return nav::state::kComplete;
    case EstimatorKind::kEkf16Odo: return nav::state::kOdo;
    case EstimatorKind::kEkf17Slip: return nav::state::kSlip;
    case EstimatorKind::kEkf19Slip: return nav::state::kSlip2;
    case EstimatorKind::kEkf9Paper:
    case EstimatorKind::kEkf9Full: return nav::state::kNav;
    case EstimatorKind::kGpsOnly: return 6;
  }
  return 0;
}

std::vector<EstimatorSpec> estimatorsOf(const sim::Scenario& sc) {
  std::vector<EstimatorSpec> out;
  for (const std::string& name : sc.filter.estimators) {
    const std::string n = sim::standardEstimator(name);
    EstimatorKind k;
    if (n == "ins_only") k = EstimatorKind::kInsOnly;
    else if (n == "gps_only") k = EstimatorKind::kGpsOnly;
    else if (n == "ekf15_full") k = EstimatorKind::kEkf15Full;
    else if (n == "ekf15_paper") k = EstimatorKind::kEkf15Paper;
    else if (n == "ekf9_paper") k = EstimatorKind::kEkf9Paper;
    else if (n == "ekf9_full") k = EstimatorKind::kEkf9Full;
    else if (n == "ekf18_gps") k = EstimatorKind::kEkf18Gps;
    else if (n == "ekf21_sf") k = EstimatorKind::kEkf21Scale;
    else if (n == "ekf24") k = EstimatorKind::kEkf24;
    else if (n == "ekf27_gs") k = EstimatorKind::kEkf27GSens;
    else if (n == "ekf33") k = EstimatorKind::kEkf33;
    else if (n == "ekf48") k = EstimatorKind::kEkf48;
    else if (n == "ekf16_odo") k = EstimatorKind::kEkf16Odo;
    else if (n == "ekf17") k = EstimatorKind::kEkf17Slip;
    else if (n == "ekf19") k = EstimatorKind::kEkf19Slip;
    else throw std::runtime_error(sc.source_path + ": unknown estimator '" + name + "'");
    out.push_back({name, k});
  }
  return out;
}

namespace {

constexpr double kOnGrid = 1e-6;  // [s] tolerance for "t is an output epoch"

bool inOutage(const sim::GpsConfig& g, double t) {
  for (const sim::OutageWindow& w : g.outages)
    if (t >= w.start && t < w.start + w.duration) return true;
  return false;
}

}  // namespace

namespace {

// The truth of the states beyond the navigation core at one epoch (nav/error_state.hpp).
struct SensorTruth {
  Eigen::Vector3d gyro_b, accel_b;                    // bias states of a layout without scale factors
  Eigen::Vector3d gyro_no_scale_b, accel_no_scale_b;  // bias states of a layout with them
  Eigen::Vector3d gyro_scale_b, accel_scale_b;        // the scale factors per body axis [-]
  Eigen::Vector3d gps_error_enu;                      // the receiver's Gauss-Markov error [m]
  Eigen::Vector3d gyro_no_g_b, gyro_no_scale_g_b;     // gyro bias states with g-sensitivity states
  Eigen::Matrix3d gyro_g_sensitivity_b;               // [rad/s per m/s^2]
  // The 48-state layout (sim::ImuErrorState): its bias states' truth, the misalignments and the
  // gyro's in-run drift.
  Eigen::Vector3d gyro_complete_b, accel_complete_b;
  Eigen::Matrix3d gyro_misalign_b, accel_misalign_b;
  Eigen::Vector3d gyro_wander_b;
  double odometer_scale = 0.0;                        // the wheel odometer's k [-]
  Eigen::Vector2d slip_v = Eigen::Vector2d::Zero();   // the car's random lateral, vertical velocity [m/s]
  Eigen::Vector2d slip_a = Eigen::Vector2d::Zero();   // its rate of change [m/s^2]
};

// One filter of one layout behind a common face, so the trial loop is written once.
class Filter {
 public:
  virtual ~Filter() = default;
  virtual void predict(const nav::ImuIncrement& inc) = 0;
  virtual nav::GpsUpdateReport update(const nav::GpsFix& fix) = 0;
  // Estimate, sensor estimates and truths, the error of every state beyond the navigation core
  // and P (the caller fills the navigation errors).
  virtual void fill(TrialEpoch& ep, const SensorTruth& truth) const = 0;
  virtual std::uint64_t repairs() const = 0;
  virtual YawBankOutcome yawBank(double start_t) const = 0;
  // The non-holonomic constraint's last update since the last call (nav/nhc.hpp): its NIS and dof
  // (2; 0 without one; a gated-out one counts, as for the GPS NIS), then cleared.
  virtual void takeNhc(double& nis, int& dof) = 0;
  // The stop detector's last verdict (nav/zupt.hpp): 1 stationary, 0 moving, -1 no detector.
  virtual int stopVerdict() const = 0;
  // Aid updates that did not apply (TrialRun::nhc_rejections, zupt_refusals).
  virtual std::uint64_t nhcRejections() const = 0;
  virtual std::uint64_t zuptRefusals() const = 0;
  // One odometer reading (nav/odometer.hpp), applied by the estimators that read it.
  virtual void odometer(const nav::OdometerMeasurement& m) = 0;
  // Its last update since the last call: NIS and dof (1; 0 without one), then cleared.
  virtual void takeOdometer(double& nis, int& dof) = 0;
  virtual std::uint64_t odometerRejections() const = 0;
};

template <int N>
class LayoutFilter final : public Filter {
 public:
  using L = nav::StateLayout<N>;
  // P0: nav::startCovariance (the alignment's, the added blocks', the start fix's correlation).
  LayoutFilter(const nav::FilterConfig& cfg, const nav::AlignedStart& st, const std::string& source) {
    if (ekf_.initialise(cfg, st.state, st.gyro_drift0_b, Eigen::Vector3d::Zero(), nav::startCovariance<N>(cfg, st)) !=
        nav::Status::kOk)
      throw std::runtime_error(source + ": the filter rejected its configuration");
  }
  void predict(const nav::ImuIncrement& inc) override {
    ekf_.predict(inc);
    aids_.afterImuSample(ekf_);
  }
  void odometer(const nav::OdometerMeasurement& m) override { aids_.odometer(ekf_, m); }
  void takeOdometer(double& nis, int& dof) override {
    nav::OdometerUpdateReport r;
    const bool had = aids_.takeOdometer(r);
    nis = had ? r.nis : 0.0;
    dof = had ? 1 : 0;
  }
  std::uint64_t odometerRejections() const override { return aids_.counts().odometer_rejections; }
  int stopVerdict() const override { return aids_.stopVerdict(); }
  std::uint64_t nhcRejections() const override { return aids_.counts().nhc_rejections; }
  std::uint64_t zuptRefusals() const override { return aids_.counts().zupt_refusals; }
  void takeNhc(double& nis, int& dof) override {
    nav::NhcUpdateReport r;
    const bool had = aids_.takeNhc(r);
    nis = had ? r.nis : 0.0;
    dof = had ? 2 : 0;
  }
  nav::GpsUpdateReport update(const nav::GpsFix& fix) override { return ekf_.updateGps(fix); }
  std::uint64_t repairs() const override { return ekf_.covarianceHealth().repairs(); }
  YawBankOutcome yawBank(double start_t) const override {
    const nav::YawBank& b = ekf_.yawBank();
    YawBankOutcome o;
    o.on = ekf_.config().yaw_bank.models > 0;
    if (!o.on) return o;
    o.resolved_s = b.state() == nav::YawBank::State::kResolved ? b.resolvedTime() - start_t : std::numeric_limits<double>::infinity();
    o.reset = ekf_.yawBankReset();
    return o;
  }
  void fill(TrialEpoch& ep, const SensorTruth& tr) const override {
    ep.estimate = ekf_.state();
    ep.gyro_drift_est = ekf_.gyroDrift();
    ep.accel_bias_est = ekf_.accelBias();
    ep.gyro_drift_true = L::kHasMisalign ? tr.gyro_complete_b
                         : L::kHasGSens ? (L::kHasScale ? tr.gyro_no_scale_g_b : tr.gyro_no_g_b)
                         : L::kHasScale ? tr.gyro_no_scale_b
                                        : tr.gyro_b;
    ep.accel_bias_true = L::kHasMisalign ? tr.accel_complete_b : L::kHasScale ? tr.accel_no_scale_b : tr.accel_b;
    ep.states = N;
    ep.P.template topLeftCorner<N, N>() = ekf_.currentCovariance();
    if constexpr (L::kHasBias) {
      ep.error.template segment<3>(L::kGyroDrift.index) = ep.gyro_drift_true - ep.gyro_drift_est;
      ep.error.template segment<3>(L::kAccelBias.index) = ep.accel_bias_true - ep.accel_bias_est;
    }
    if constexpr (L::kHasGpsError) ep.error.template segment<3>(L::kGpsError.index) = ekf_.gpsError() - tr.gps_error_enu;
    if constexpr (L::kHasScale) {
      ep.error.template segment<3>(L::kGyroScale.index) = tr.gyro_scale_b - ekf_.gyroScale();
      ep.error.template segment<3>(L::kAccelScale.index) = tr.accel_scale_b - ekf_.accelScale();
    }
    if constexpr (L::kHasGSens)
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j)
          ep.error(L::kGyroGSens.index + 3 * i + j) = tr.gyro_g_sensitivity_b(i, j) - ekf_.gyroGSensitivity()(i, j);
    if constexpr (L::kHasMisalign)
      for (int k = 0; k < 6; ++k) {
        const int i = nav::state::kMisalignRow[k], j = nav::state::kMisalignCol[k];
        ep.error(L::kGyroMisalign.index + k) = tr.gyro_misalign_b(i, j) - ekf_.gyroMisalignment()(i, j);
        ep.error(L::kAccelMisalign.index + k) = tr.accel_misalign_b(i, j) - ekf_.accelMisalignment()(i, j);
      }
    if constexpr (L::kHasGyroWander)
      ep.error.template segment<3>(L::kGyroWander.index) = tr.gyro_wander_b - ekf_.gyroWander();
    if constexpr (L::kHasOdoScale) ep.error(L::kOdoScale.index) = tr.odometer_scale - ekf_.odometerScale();
    if constexpr (L::kHasSlip) ep.error.template segment<2>(L::kSlip.index) = ekf_.slipVelocity() - tr.slip_v;
    if constexpr (L::kSlipOrder == 2) ep.error.template segment<2>(L::kSlip.index + 2) = ekf_.slipAcceleration() - tr.slip_a;
  }

 private:
  nav::Ekf<N> ekf_;
  nav::LandVehicleAids<N> aids_;
};

// One running estimator.
struct Runner {
  EstimatorSpec spec;
  std::unique_ptr<Filter> filter;  // null for gps_only and before the start
  bool updates = true;  // false for ins_only
  nav::GpsFix last_fix;  // gps_only: the last fix
  bool has_nis = false;
  nav::GpsUpdateReport last_report;
  std::uint64_t fix_time_rejections = 0;
};

}  // namespace

TrialRun runTrial(const sim::Scenario& sc, const sim::Trajectory& shared_truth, const std::vector<EstimatorSpec>& estimators,
                  std::uint32_t trial, const TrialOptions& opt, const std::function<void(const TrialEpoch&)>& sink) {
  // A car with random slip or roughness moves a little differently in every trial
  // (sim/vehicle_motion.hpp): the trial's own copy of the truth, for its sensors and its errors.
  const bool own = sim::hasRandomVehicleMotion(sc.vehicle);
  const sim::Trajectory own_truth = own ? sim::vehicleTruthOfTrial(shared_truth, sc.vehicle, sc.seed, trial) : sim::Trajectory();
  const sim::Trajectory& truth = own ? own_truth : shared_truth;
  const sim::RandomSlip random_slip(sc.vehicle, sc.seed, trial);
  sim::ImuSynthesizer imu(sc.imu, truth, sc.seed, trial);
  sim::GpsSynthesizer gps(sc.gps, truth, sc.seed, trial);
  sim::OdometerSynthesizer odometer(sc.odometer, truth, sc.seed, trial, sc.source_path);
  const Eigen::Matrix3d R_bs = imu.R_bs();

  const sim::DriveMotion motion = opt.motion ? *opt.motion : sim::driveMotion(truth);
  nav::FilterConfig cfg_full = sim::filterConfigOf(sc, nav::ErrorModel::kFull, motion);
  nav::FilterConfig cfg_paper = sim::filterConfigOf(sc, nav::ErrorModel::kPaper, motion);
  nav::FilterConfig cfg_scale = sim::filterConfigOf(sc, nav::ErrorModel::kFull, motion, 0.0, nav::state::kScale);
  nav::FilterConfig cfg_gsens = sim::filterConfigOf(sc, nav::ErrorModel::kFull, motion, 0.0, nav::state::kGpsGSens);
  nav::FilterConfig cfg_every = sim::filterConfigOf(sc, nav::ErrorModel::kFull, motion, 0.0, nav::state::kEvery);
  nav::FilterConfig cfg_complete = sim::filterConfigOf(sc, nav::ErrorModel::kFull, motion, 0.0, nav::state::kComplete);
  for (nav::FilterConfig* c : {&cfg_full, &cfg_paper, &cfg_scale, &cfg_gsens, &cfg_every, &cfg_complete}) {
    if (opt.covariance_decimation > 0) c->covariance_decimation = opt.covariance_decimation;
    c->q_scale_velocity *= opt.fault_q_scale;
    c->q_scale_attitude *= opt.fault_q_scale;
  }

  std::vector<Runner> runners(estimators.size());
  for (std::size_t i = 0; i < estimators.size(); ++i) {
    runners[i].spec = estimators[i];
    runners[i].updates = estimators[i].kind != EstimatorKind::kInsOnly;
  }

  TrialRun result;
  result.config_full = cfg_full;
  result.config_paper = cfg_paper;
  result.config_scale = cfg_scale;
  result.config_gsens = cfg_gsens;
  result.config_every = cfg_every;
  result.config_complete = cfg_complete;
  result.alignment = sim::alignmentSettingsOf(sc);
  // The layouts with scale-factor or g-sensitivity states have their own noise (the rule leaves
  // those terms out of the biases), so their own initial covariance too (the alignment's tilt and
  // bias sigmas follow the filter's bias sigmas), as their replay has it: one alignment per noise
  // variant on the same samples, which all start together (their waits do not depend on the noise).
  struct Variant {
    const nav::FilterConfig* cfg;
    bool used = false;
    nav::Aligner aligner;
    nav::AlignedStart st;
  };
  enum { kVarFull, kVarScale, kVarGSens, kVarEvery, kVarComplete, kVariants };
  Variant variants[kVariants] = {{&cfg_full, false, {}, {}},  {&cfg_scale, false, {}, {}},   {&cfg_gsens, false, {}, {}},
                                 {&cfg_every, false, {}, {}}, {&cfg_complete, false, {}, {}}};
  const auto variantOf = [](EstimatorKind kind) {
    switch (kind) {
      case EstimatorKind::kEkf21Scale:
      case EstimatorKind::kEkf24: return kVarScale;
      case EstimatorKind::kEkf27GSens: return kVarGSens;
      case EstimatorKind::kEkf33: return kVarEvery;
      case EstimatorKind::kEkf48: return kVarComplete;
      default: return kVarFull;
    }
  };
  variants[kVarFull].used = true;
  for (const Runner& r : runners) variants[variantOf(r.spec.kind)].used = true;
  for (Variant& v : variants)
    if (v.used && v.aligner.configure(result.alignment, *v.cfg) != nav::Status::kOk)
      throw std::runtime_error(sc.source_path + ": the alignment rejected its settings");
  nav::Aligner& aligner = variants[kVarFull].aligner;
  bool started = false;
  sim::RandomStream az_noise(sc.seed, trial, sim::NoiseSource::FilterInitialAttitude);

  auto start = [&](const nav::GpsFix& fix) {
    for (Runner& rn : runners) {
      if (rn.spec.kind == EstimatorKind::kGpsOnly) {
        rn.last_fix = fix;
        continue;
      }
      // The noise variant's alignment; the paper's error model shares the full model's noise.
      const Variant& v = variants[variantOf(rn.spec.kind)];
      const bool paper = rn.spec.kind == EstimatorKind::kEkf15Paper || rn.spec.kind == EstimatorKind::kEkf9Paper;
      nav::FilterConfig cfg = paper ? cfg_paper : *v.cfg;
      sim::applyEstimatorOptions(rn.spec.name, cfg);
      switch (rn.spec.states()) {
        case nav::state::kNav: rn.filter = std::make_unique<LayoutFilter<9>>(cfg, v.st, sc.source_path); break;
        case nav::state::kFull: rn.filter = std::make_unique<LayoutFilter<15>>(cfg, v.st, sc.source_path); break;
        case nav::state::kGps: rn.filter = std::make_unique<LayoutFilter<18>>(cfg, v.st, sc.source_path); break;
        case nav::state::kScale: rn.filter = std::make_unique<LayoutFilter<21>>(cfg, v.st, sc.source_path); break;
        case nav::state::kAll: rn.filter = std::make_unique<LayoutFilter<24>>(cfg, v.st, sc.source_path); break;
        case nav::state::kGpsGSens: rn.filter = std::make_unique<LayoutFilter<27>>(cfg, v.st, sc.source_path); break;
        case nav::state::kEvery: rn.filter = std::make_unique<LayoutFilter<33>>(cfg, v.st, sc.source_path); break;
        case nav::state::kComplete: rn.filter = std::make_unique<LayoutFilter<48>>(cfg, v.st, sc.source_path); break;
        case nav::state::kOdo: rn.filter = std::make_unique<LayoutFilter<16>>(cfg, v.st, sc.source_path); break;
        case nav::state::kSlip: rn.filter = std::make_unique<LayoutFilter<17>>(cfg, v.st, sc.source_path); break;
        case nav::state::kSlip2: rn.filter = std::make_unique<LayoutFilter<19>>(cfg, v.st, sc.source_path); break;
        default: throw std::logic_error("estimator " + rn.spec.name + ": no filter layout");
      }
    }
    started = true;
  };

  sim::GpsMeasurement gm;
  bool have_gm = gps.next(gm);
  nav::OdometerMeasurement om;
  bool have_om = odometer.next(om);
  std::size_t fixes_after_levelling = 0;
  double fastest_fix_mps = 0.0;  // horizontal speed of the fastest fix after levelling
  const double grid = opt.output_dt;
  std::size_t k = 1;
  for (; k < truth.size(); ++k) {
    nav::ImuIncrement inc = imu.next();
    inc.dtheta_b = R_bs * inc.dtheta_b;
    inc.dvel_b = R_bs * inc.dvel_b;
    const double t = truth[k].state.t;
    if (opt.on_imu) opt.on_imu(t, inc);

    if (started) {
      for (Runner& rn : runners)
        if (rn.filter) rn.filter->predict(inc);
    } else {
      for (Variant& v : variants)
        if (v.used) v.aligner.addImu(inc);
      if (aligner.levellingFailed())
        throw std::runtime_error(sc.source_path + ": levelling failed (the vehicle is not at rest at the end of the alignment)");
    }

    // GPS fixes delivered up to now: a fix reaches the filter at the first IMU epoch at or after
    // t_arrival and is applied there at its time of validity (the filter's state history covers the
    // latency), or, with filter.gps_latency_s = L, at the time the filter assumes, t - L.
    while (have_gm && gm.t_arrival <= t + kOnGrid) {
      if (opt.on_fix) opt.on_fix(gm, t);
      nav::GpsFix fix = gm.fix;
      if (sc.filter.gps_latency) fix.t = t - *sc.filter.gps_latency;
      if (started) {
        for (Runner& rn : runners) {
          if (rn.spec.kind == EstimatorKind::kGpsOnly) {
            rn.last_fix = gm.fix;
            continue;
          }
          if (!rn.updates) continue;
          rn.last_report = rn.filter->update(fix);
          if (rn.last_report.status == nav::Status::kFixTooOld || rn.last_report.status == nav::Status::kFixInFuture)
            ++rn.fix_time_rejections;
          // A reset fix was gated out first: its NIS counts like any other rejected one.
          rn.has_nis = rn.last_report.status == nav::Status::kOk || rn.last_report.status == nav::Status::kRejectedByGate ||
                       rn.last_report.status == nav::Status::kResetToFix;
        }
      } else if (aligner.levelled()) {
        ++fixes_after_levelling;
        if (gm.fix.has_velocity) fastest_fix_mps = std::max(fastest_fix_mps, std::hypot(gm.fix.v_l.x(), gm.fix.v_l.y()));
        // A given heading is the truth's at this epoch plus a draw of its stated error; an unknown
        // one is drawn uniformly in +-180 deg.
        const double true_azimuth = nav::eulerFromRotationLb(truth[k].state.q_lb.toRotationMatrix()).azimuth;
        const double given_azimuth =
            !sc.filter.azimuth_given   ? 0.0
            : sc.filter.azimuth_unknown ? nav::wrapTwoPi(true_azimuth + std::numbers::pi * (2.0 * az_noise.uniform() - 1.0))
                                        : true_azimuth + sc.filter.azimuth_sigma * az_noise.normal();
        const nav::AlignWait wait = aligner.tryStart(fix, t, given_azimuth, variants[kVarFull].st);
        for (int v = kVarFull + 1; v < kVariants; ++v)
          if (variants[v].used && variants[v].aligner.tryStart(fix, t, given_azimuth, variants[v].st) != wait)
            throw std::logic_error(sc.source_path + ": the layouts' alignments disagree on the start");
        if (wait == nav::AlignWait::kNone) {
          start(gm.fix);
          result.start_t = t;
          result.start_fix_t = fix.t;
          if (sc.filter.azimuth_given) result.given_azimuth = given_azimuth;
        }
      }
      have_gm = gps.next(gm);
    }

    // Odometer readings up to now (on IMU samples: the loader checks the rates). The filters take
    // those that began after they started (the one that straddles the start has no history to
    // compare with); the alignment does not read them.
    while (have_om && om.t1 <= t + kOnGrid) {
      if (opt.on_odometer) opt.on_odometer(om);
      if (started && om.t0 >= result.start_t - kOnGrid)
        for (Runner& rn : runners)
          if (rn.filter) rn.filter->odometer(om);
      have_om = odometer.next(om);
    }

    if (!started) continue;
    const bool on_grid = grid <= 0.0 || std::abs(t / grid - std::round(t / grid)) * grid < kOnGrid;
    if (!on_grid) continue;

    const sim::ImuErrorState es = imu.errorState();
    const nav::NavState& T = truth[k].state;
    const bool outage = inOutage(sc.gps, t);
    // The car's random slip and roughness before their fade at walking speed (sim::RandomSlip): the
    // truth of the slip states, which model it so (nav/nhc.hpp); the car's velocity carries it faded.
    Eigen::Vector2d slip_v = Eigen::Vector2d::Zero(), slip_a = Eigen::Vector2d::Zero();
    if (own) {
      slip_v = random_slip.velocity(t);
      slip_a = random_slip.rate(t);
    }
    const SensorTruth sensor_truth{es.gyro_error_b,  es.accel_error_b, es.gyro_error_without_scale_b,
                                   es.accel_error_without_scale_b, es.gyro_scale_b, es.accel_scale_b,
                                   gps.gaussMarkovErrorAt(t), es.gyro_error_without_g_b,
                                   es.gyro_error_without_scale_g_b, es.gyro_g_sensitivity_b,
                                   es.gyro_error_complete_b,       es.accel_error_complete_b,
                                   es.gyro_misalign_b,             es.accel_misalign_b,
                                   es.gyro_wander_b,               odometer.scaleFactor(),
                                   slip_v, slip_a};
    for (std::size_t i = 0; i < runners.size(); ++i) {
      Runner& rn = runners[i];
      TrialEpoch ep;
      ep.estimator = static_cast<int>(i);
      ep.t = t;
      ep.in_outage = outage;
      ep.truth = T;
      ep.gyro_drift_true = es.gyro_error_b;
      ep.accel_bias_true = es.accel_error_b;
      if (rn.spec.kind == EstimatorKind::kGpsOnly) {
        const nav::GpsFix& f = rn.last_fix;
        ep.estimate.t = t;
        ep.estimate.lat = f.lat;
        ep.estimate.lon = f.lon;
        ep.estimate.h = f.h;
        ep.estimate.v_l = f.v_l;
        ep.estimate.q_lb = T.q_lb;  // gps_only has no attitude
        ep.states = 6;
        ep.P.topLeftCorner<6, 6>().setZero();
        const nav::earth::Radii r = nav::earth::radii(T.lat);
        const double mN = r.M + T.h, mE = (r.N + T.h) * std::cos(T.lat);
        ep.P(0, 0) = std::pow(f.pos_std_enu.y() / mN, 2);
        ep.P(1, 1) = std::pow(f.pos_std_enu.x() / mE, 2);
        ep.P(2, 2) = std::pow(f.pos_std_enu.z(), 2);
        ep.P.block<3, 3>(3, 3) = f.vel_std_enu.cwiseProduct(f.vel_std_enu).asDiagonal();
      } else {
        rn.filter->fill(ep, sensor_truth);
        rn.filter->takeNhc(ep.nhc_nis, ep.nhc_dof);
        rn.filter->takeOdometer(ep.odo_nis, ep.odo_dof);
        ep.stop_verdict = rn.filter->stopVerdict();
        ep.truth_standing = shared_truth[k].state.v_l.norm() < 1e-3;
      }
      const nav::NavState& E = ep.estimate;
      ep.error(0) = E.lat - T.lat;
      ep.error(1) = nav::wrapPi(E.lon - T.lon);
      ep.error(2) = E.h - T.h;
      ep.error.segment<3>(3) = E.v_l - T.v_l;
      ep.error.segment<3>(6) = nav::attitudeErrorL(E.q_lb, T.q_lb);
      ep.has_nis = rn.has_nis;
      ep.gps = rn.last_report;
      rn.has_nis = false;
      sink(ep);
    }
  }
  result.imu_epochs = k - 1;
  result.odometer_dropouts = odometer.dropouts();
  result.started = started;
  for (const Runner& rn : runners) {
    result.covariance_repairs.push_back(rn.filter ? rn.filter->repairs() : 0);
    result.fix_time_rejections.push_back(rn.fix_time_rejections);
    result.nhc_rejections.push_back(rn.filter ? rn.filter->nhcRejections() : 0);
    result.zupt_refusals.push_back(rn.filter ? rn.filter->zuptRefusals() : 0);
    result.odometer_rejections.push_back(rn.filter ? rn.filter->odometerRejections() : 0);
    result.yaw_bank.push_back(rn.filter ? rn.filter->yawBank(result.start_t) : YawBankOutcome{});
  }
  if (!started) {
    char why[320];
    if (!aligner.levelled())
      std::snprintf(why, sizeof why, "the drive (%.6g s) ends before the alignment (alignment_s %.6g s) is over",
                    truth.duration(), sc.alignment_duration);
    else if (fixes_after_levelling == 0)
      std::snprintf(why, sizeof why, "no GPS fix arrived after the alignment ended at %.6g s (outages or the drive's end)",
                    aligner.levelTime());
    else
      std::snprintf(why, sizeof why,
                    "no GPS fix gave an azimuth: %zu fixes after the alignment, the fastest at %.3g m/s, below "
                    "filter.alignment_speed_mps = %.3g m/s (or set filter.azimuth: given)",
                    fixes_after_levelling, fastest_fix_mps, sc.filter.alignment_speed);
    result.not_started_reason = why;
  }
  return result;
}

}  // namespace mc
