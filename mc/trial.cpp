#include "mc/trial.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <stdexcept>
#include <variant>

#include "sim/filter_setup.hpp"
#include "sim/gps_model.hpp"
#include "sim/imu_model.hpp"
#include "sim/random.hpp"

namespace mc {

int EstimatorSpec::states() const {
  switch (kind) {
    case EstimatorKind::kInsOnly:
    case EstimatorKind::kEkf15Full:
    case EstimatorKind::kEkf15Paper:
    case EstimatorKind::kEkf18Gps: return 15;  // the core the harness scores
    case EstimatorKind::kEkf9Paper:
    case EstimatorKind::kEkf9Full: return 9;
    case EstimatorKind::kGpsOnly: return 6;
  }
  return 0;
}

std::vector<EstimatorSpec> estimatorsOf(const sim::Scenario& sc) {
  std::vector<EstimatorSpec> out;
  for (const std::string& n : sc.filter.estimators) {
    EstimatorKind k;
    if (n == "ins_only") k = EstimatorKind::kInsOnly;
    else if (n == "gps_only") k = EstimatorKind::kGpsOnly;
    else if (n == "ekf15_full") k = EstimatorKind::kEkf15Full;
    else if (n == "ekf15_paper") k = EstimatorKind::kEkf15Paper;
    else if (n == "ekf9_paper") k = EstimatorKind::kEkf9Paper;
    else if (n == "ekf9_full") k = EstimatorKind::kEkf9Full;
    else if (n == "ekf18_gps") k = EstimatorKind::kEkf18Gps;
    else throw std::runtime_error(sc.source_path + ": unknown estimator '" + n + "'");
    out.push_back({n, k});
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

// One running estimator.
struct Runner {
  EstimatorSpec spec;
  std::unique_ptr<nav::Ekf15> ekf15;
  std::unique_ptr<nav::Ekf9> ekf9;
  std::unique_ptr<nav::Ekf18> ekf18;
  bool updates = true;  // false for ins_only
  nav::GpsFix last_fix;  // gps_only: the last fix
  bool has_nis = false;
  nav::GpsUpdateReport last_report;
};

}  // namespace

TrialRun runTrial(const sim::Scenario& sc, const sim::Trajectory& truth, const std::vector<EstimatorSpec>& estimators,
                  std::uint32_t trial, const TrialOptions& opt, const std::function<void(const TrialEpoch&)>& sink) {
  sim::ImuSynthesizer imu(sc.imu, truth, sc.seed, trial);
  sim::GpsSynthesizer gps(sc.gps, truth, sc.seed, trial);
  const Eigen::Matrix3d R_bs = imu.R_bs();

  const sim::DriveMotion motion = opt.motion ? *opt.motion : sim::driveMotion(truth);
  nav::FilterConfig cfg_full = sim::filterConfigOf(sc, nav::ErrorModel::kFull, motion);
  nav::FilterConfig cfg_paper = sim::filterConfigOf(sc, nav::ErrorModel::kPaper, motion);
  for (nav::FilterConfig* c : {&cfg_full, &cfg_paper}) {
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
  result.alignment = sim::alignmentSettingsOf(sc);
  nav::Aligner aligner;
  if (aligner.configure(result.alignment, cfg_full) != nav::Status::kOk)
    throw std::runtime_error(sc.source_path + ": the alignment rejected its settings");
  bool started = false;
  sim::RandomStream az_noise(sc.seed, trial, sim::NoiseSource::FilterInitialAttitude);

  auto start = [&](const nav::AlignedStart& st, const nav::GpsFix& fix) {
    for (Runner& rn : runners) {
      switch (rn.spec.kind) {
        case EstimatorKind::kInsOnly:
        case EstimatorKind::kEkf15Full:
        case EstimatorKind::kEkf15Paper: {
          rn.ekf15 = std::make_unique<nav::Ekf15>();
          const auto& c = rn.spec.kind == EstimatorKind::kEkf15Paper ? cfg_paper : cfg_full;
          if (rn.ekf15->initialise(c, st.state, st.gyro_drift0_b, Eigen::Vector3d::Zero(), st.P0) != nav::Status::kOk)
            throw std::runtime_error(sc.source_path + ": the filter rejected its configuration");
          break;
        }
        case EstimatorKind::kEkf9Paper:
        case EstimatorKind::kEkf9Full: {
          rn.ekf9 = std::make_unique<nav::Ekf9>();
          const auto& c = rn.spec.kind == EstimatorKind::kEkf9Paper ? cfg_paper : cfg_full;
          if (rn.ekf9->initialise(c, st.state, st.gyro_drift0_b, Eigen::Vector3d::Zero(), st.P0.topLeftCorner<9, 9>()) !=
              nav::Status::kOk)
            throw std::runtime_error(sc.source_path + ": the filter rejected its configuration");
          break;
        }
        case EstimatorKind::kEkf18Gps: {
          rn.ekf18 = std::make_unique<nav::Ekf18>();
          Eigen::Matrix<double, 18, 18> P0 = Eigen::Matrix<double, 18, 18>::Zero();
          P0.topLeftCorner<15, 15>() = st.P0;
          const Eigen::Vector3d& sg = cfg_full.gps_pos_error.sigma;
          P0.bottomRightCorner<3, 3>() = sg.cwiseProduct(sg).asDiagonal();
          if (rn.ekf18->initialise(cfg_full, st.state, st.gyro_drift0_b, Eigen::Vector3d::Zero(), P0) != nav::Status::kOk)
            throw std::runtime_error(sc.source_path + ": the filter rejected its configuration");
          break;
        }
        case EstimatorKind::kGpsOnly: rn.last_fix = fix; break;
      }
    }
    started = true;
  };

  sim::GpsMeasurement gm;
  bool have_gm = gps.next(gm);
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
      for (Runner& rn : runners) {
        if (rn.ekf15) rn.ekf15->predict(inc);
        if (rn.ekf9) rn.ekf9->predict(inc);
        if (rn.ekf18) rn.ekf18->predict(inc);
      }
    } else {
      aligner.addImu(inc);
      if (aligner.levellingFailed())
        throw std::runtime_error(sc.source_path + ": levelling failed (the vehicle is not at rest at the end of the alignment)");
    }

    // GPS fixes delivered up to now (latency: a fix reaches the filter at t_arrival and is applied
    // then, as a flight filter without a state buffer would).
    while (have_gm && gm.t_arrival <= t + kOnGrid) {
      if (opt.on_fix) opt.on_fix(gm, t);
      if (started) {
        for (Runner& rn : runners) {
          if (rn.spec.kind == EstimatorKind::kGpsOnly) {
            rn.last_fix = gm.fix;
            continue;
          }
          if (!rn.updates) continue;
          rn.last_report = rn.ekf15   ? rn.ekf15->updateGps(gm.fix)
                           : rn.ekf18 ? rn.ekf18->updateGps(gm.fix)
                                      : rn.ekf9->updateGps(gm.fix);
          // A reset fix was gated out first: its NIS counts like any other rejected one.
          rn.has_nis = rn.last_report.status == nav::Status::kOk || rn.last_report.status == nav::Status::kRejectedByGate ||
                       rn.last_report.status == nav::Status::kResetToFix;
        }
      } else if (aligner.levelled()) {
        ++fixes_after_levelling;
        if (gm.fix.has_velocity) fastest_fix_mps = std::max(fastest_fix_mps, std::hypot(gm.fix.v_l.x(), gm.fix.v_l.y()));
        // A given heading is the truth's at this epoch plus a draw of its stated error.
        const double given_azimuth =
            sc.filter.azimuth_given ? nav::eulerFromRotationLb(truth[k].state.q_lb.toRotationMatrix()).azimuth +
                                          sc.filter.azimuth_sigma * az_noise.normal()
                                    : 0.0;
        nav::AlignedStart st;
        if (aligner.tryStart(gm.fix, t, given_azimuth, st) == nav::AlignWait::kNone) {
          start(st, gm.fix);
          result.start_t = t;
          result.start_fix_t = gm.fix.t;
          if (sc.filter.azimuth_given) result.given_azimuth = given_azimuth;
        }
      }
      have_gm = gps.next(gm);
    }

    if (!started) continue;
    const bool on_grid = grid <= 0.0 || std::abs(t / grid - std::round(t / grid)) * grid < kOnGrid;
    if (!on_grid) continue;

    const sim::ImuErrorState es = imu.errorState();
    const nav::NavState& T = truth[k].state;
    const bool outage = inOutage(sc.gps, t);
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
        const nav::earth::Radii r = nav::earth::radii(T.lat);
        const double mN = r.M + T.h, mE = (r.N + T.h) * std::cos(T.lat);
        ep.P(0, 0) = std::pow(f.pos_std_enu.y() / mN, 2);
        ep.P(1, 1) = std::pow(f.pos_std_enu.x() / mE, 2);
        ep.P(2, 2) = std::pow(f.pos_std_enu.z(), 2);
        ep.P.block<3, 3>(3, 3) = f.vel_std_enu.cwiseProduct(f.vel_std_enu).asDiagonal();
      } else if (rn.ekf15) {
        ep.estimate = rn.ekf15->state();
        ep.gyro_drift_est = rn.ekf15->gyroDrift();
        ep.accel_bias_est = rn.ekf15->accelBias();
        ep.P = rn.ekf15->currentCovariance();
        ep.states = 15;
      } else if (rn.ekf18) {
        // The 15-state core and its marginal covariance (the GPS-error states are not scored yet).
        ep.estimate = rn.ekf18->state();
        ep.gyro_drift_est = rn.ekf18->gyroDrift();
        ep.accel_bias_est = rn.ekf18->accelBias();
        ep.P = rn.ekf18->currentCovariance().topLeftCorner<15, 15>();
        ep.states = 15;
      } else {
        ep.estimate = rn.ekf9->state();
        ep.gyro_drift_est = rn.ekf9->gyroDrift();
        ep.accel_bias_est = rn.ekf9->accelBias();
        ep.P.topLeftCorner<9, 9>() = rn.ekf9->currentCovariance();
        ep.states = 9;
      }
      const nav::NavState& E = ep.estimate;
      ep.error(0) = E.lat - T.lat;
      ep.error(1) = nav::wrapPi(E.lon - T.lon);
      ep.error(2) = E.h - T.h;
      ep.error.segment<3>(3) = E.v_l - T.v_l;
      ep.error.segment<3>(6) = nav::attitudeErrorL(E.q_lb, T.q_lb);
      ep.error.segment<3>(9) = ep.gyro_drift_true - ep.gyro_drift_est;
      ep.error.segment<3>(12) = ep.accel_bias_true - ep.accel_bias_est;
      ep.has_nis = rn.has_nis;
      ep.gps = rn.last_report;
      rn.has_nis = false;
      sink(ep);
    }
  }
  result.imu_epochs = k - 1;
  result.started = started;
  for (const Runner& rn : runners)
    result.covariance_repairs.push_back(rn.ekf15   ? rn.ekf15->covarianceHealth().repairs()
                                        : rn.ekf18 ? rn.ekf18->covarianceHealth().repairs()
                                        : rn.ekf9  ? rn.ekf9->covarianceHealth().repairs()
                                                   : 0);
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
