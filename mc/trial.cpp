#include "mc/trial.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <stdexcept>
#include <variant>

#include <boost/math/distributions/chi_squared.hpp>

#include "sim/gps_model.hpp"
#include "sim/imu_model.hpp"
#include "sim/random.hpp"

namespace mc {

int EstimatorSpec::states() const {
  switch (kind) {
    case EstimatorKind::kInsOnly:
    case EstimatorKind::kEkf15Full:
    case EstimatorKind::kEkf15Paper: return 15;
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
    else throw std::runtime_error(sc.source_path + ": unknown estimator '" + n + "'");
    out.push_back({n, k});
  }
  return out;
}

nav::FilterConfig filterConfigOf(const sim::Scenario& sc, nav::ErrorModel model, const sim::DriveMotion& motion) {
  const sim::FilterSettings& f = sc.filter;
  const sim::ImuErrors& e = sc.imu.errors;
  nav::FilterConfig c;
  c.model = model;
  // White noise: the sensor's density and its quantisation, white with variance LSB^2 / 12 per
  // sample, i.e. density LSB sqrt(dt / 12) (sim/effective_error.hpp).
  const double dt = 1.0 / sc.imu.rate_hz;
  const auto withLsb = [&](const Eigen::Vector3d& n, double lsb) {
    return (n.array().square() + lsb * lsb * dt / 12.0).sqrt().matrix().eval();
  };
  c.imu.gyro_arw = f.gyro_arw.value_or(withLsb(e.gyro_arw, e.gyro_lsb));
  c.imu.accel_vrw = f.accel_vrw.value_or(withLsb(e.accel_vrw, e.accel_lsb));
  // The bias states carry every error the compensated measurement still has (sim/effective_error.hpp).
  const sim::MatchedBiasModels rule = sim::matchedBiasModel(e, sim::mountingRotation(sc.imu.mounting_rpy), motion);
  c.imu.gyro_drift.sigma = f.gyro_gm_sigma.value_or(rule.gyro.sigma);
  c.imu.gyro_drift.tau = f.gyro_gm_tau.value_or(rule.gyro.tau);
  c.imu.accel_bias.sigma = f.accel_gm_sigma.value_or(rule.accel.sigma);
  c.imu.accel_bias.tau = f.accel_gm_tau.value_or(rule.accel.tau);
  c.q_scale_velocity = f.q_scale_velocity;
  c.q_scale_attitude = f.q_scale_attitude;
  c.q_scale_gyro = f.q_scale_gyro;
  c.q_scale_accel = f.q_scale_accel;
  c.r_scale_position = f.r_scale_position;
  c.r_scale_velocity = f.r_scale_velocity;
  namespace bm = boost::math;
  c.gate_chi2_pos_vel = bm::quantile(bm::chi_squared(6.0), f.gate_probability);
  c.gate_chi2_pos = bm::quantile(bm::chi_squared(3.0), f.gate_probability);
  c.gps_reset_after = f.gps_reset_after;
  c.lever_arm_b = sc.gps.lever_arm_b;
  c.covariance_decimation = f.covariance_decimation;
  c.p0.gyro_drift = f.p0_gyro_bias.value_or(c.imu.gyro_drift.sigma);
  c.p0.accel_bias = f.p0_accel_bias.value_or(c.imu.accel_bias.sigma);
  return c;
}

namespace {

constexpr double kOnGrid = 1e-6;  // [s] tolerance for "t is an output epoch"

bool inOutage(const sim::GpsConfig& g, double t) {
  for (const sim::OutageWindow& w : g.outages)
    if (t >= w.start && t < w.start + w.duration) return true;
  return false;
}

// The aligned start shared by all estimators, and what its errors are.
struct AlignedStart {
  nav::NavState state;
  Eigen::Matrix<double, 15, 15> P0 = Eigen::Matrix<double, 15, 15>::Zero();
};

}  // namespace

// Initial covariance that describes the alignment's real error (see the header): position and
// velocity from the fix's reported sigmas; tilt from levelling, which is the horizontal
// accelerometer bias seen as gravity, eps = -(1/g) e_U x (R_lb b_a), so it is correlated with the
// accelerometer-bias state; plus the averaged accelerometer noise; azimuth from the GPS course;
// and the attitude the gyros integrated between levelling and the start (wait_s), which carries
// the gyro drift times that time, eps = R_lb b_g wait_s, correlated with the gyro-drift state.
Eigen::Matrix<double, 15, 15> alignmentCovariance(const nav::FilterConfig& cfg, const nav::NavState& s,
                                                  const Eigen::Matrix3d& R_lb_at_levelling, const nav::GpsFix& fix,
                                                  double tilt_noise_sigma, double azimuth_sigma, double wait_s,
                                                  bool azimuth_from_velocity) {
  using namespace nav;
  const earth::Radii r = earth::radii(s.lat);
  Eigen::Matrix<double, 15, 15> P = Eigen::Matrix<double, 15, 15>::Zero();
  const double sN = fix.pos_std_enu.y() / (r.M + s.h), sE = fix.pos_std_enu.x() / ((r.N + s.h) * std::cos(s.lat));
  P(0, 0) = sN * sN;
  P(1, 1) = sE * sE;
  P(2, 2) = fix.pos_std_enu.z() * fix.pos_std_enu.z();
  P.block<3, 3>(3, 3) = fix.vel_std_enu.cwiseProduct(fix.vel_std_enu).asDiagonal();
  const Eigen::Vector3d sg = cfg.p0.gyro_drift, sa = cfg.p0.accel_bias;
  const Eigen::Matrix3d Pg = sg.cwiseProduct(sg).asDiagonal(), Pa = sa.cwiseProduct(sa).asDiagonal();
  const double g = earth::normalGravity(s.lat, s.h).g;
  const Eigen::Matrix3d J = -(1.0 / g) * skew(Eigen::Vector3d::UnitZ()) * R_lb_at_levelling;  // d(eps)/d(b_a)
  Eigen::Matrix3d Patt = J * Pa * J.transpose();
  Patt(0, 0) += tilt_noise_sigma * tilt_noise_sigma;
  Patt(1, 1) += tilt_noise_sigma * tilt_noise_sigma;
  Patt(2, 2) += azimuth_sigma * azimuth_sigma;
  // d(eps)/d(b_g): only the tilt; the azimuth is taken from the course at the end of the wait,
  // which absorbs any rotation the gyros integrated about the vertical.
  Eigen::Matrix3d Jg = s.q_lb.toRotationMatrix() * wait_s;
  if (azimuth_from_velocity) Jg.row(2).setZero();
  Patt += Jg * Pg * Jg.transpose();
  Patt += (cfg.imu.gyro_arw.cwiseProduct(cfg.imu.gyro_arw) * wait_s).asDiagonal();
  P.block<3, 3>(6, 6) = Patt;
  P.block<3, 3>(9, 9) = Pg;
  P.block<3, 3>(12, 12) = Pa;
  P.block<3, 3>(6, 12) = J * Pa;
  P.block<3, 3>(12, 6) = (J * Pa).transpose();
  P.block<3, 3>(6, 9) = Jg * Pg;
  P.block<3, 3>(9, 6) = (Jg * Pg).transpose();
  if (azimuth_from_velocity) {
    // The course and the initial velocity come from the same GPS velocity, so their errors are one:
    // A = atan2(vE, vN) gives dA = (vN dvE - vE dvN) / |v|^2, and eps_U = -dA.
    const double vE = fix.v_l.x(), vN = fix.v_l.y(), s2 = vE * vE + vN * vN;
    const Eigen::RowVector3d d_epsU_dv(-vN / s2, vE / s2, 0.0);
    const Eigen::Matrix3d Pv = P.block<3, 3>(3, 3);
    P(8, 8) += (d_epsU_dv * Pv * d_epsU_dv.transpose())(0, 0) - azimuth_sigma * azimuth_sigma;
    P.block<1, 3>(8, 3) = d_epsU_dv * Pv;
    P.block<3, 1>(3, 8) = (d_epsU_dv * Pv).transpose();
  }
  // The correlations above make the attitude block nearly determined by the velocity and sensor
  // errors; what the linear model leaves out must be added so that it is not falsely certain: the
  // Earth rate the gyros integrate during the wait (the levelled frame is not yet tied to l), the
  // tilt rotated by the azimuth error (sigma_A sigma_tilt), and the second-order term of the course
  // atan2(vE, vN) at the low alignment speed, of the order (sigma_v / speed)^2 = sigma_A^2.
  const double tilt_sigma = std::sqrt(0.5 * (Patt(0, 0) + Patt(1, 1)));
  const double earth2 = std::pow(earth::kOmegaIe * wait_s, 2);
  P(6, 6) += earth2 + std::pow(azimuth_sigma * tilt_sigma, 2);
  P(7, 7) += earth2 + std::pow(azimuth_sigma * tilt_sigma, 2);
  P(8, 8) += earth2 + std::pow(azimuth_sigma * azimuth_sigma, 2);
  return P;
}

AzimuthAlignment alignToAzimuth(const nav::EulerAngles& tilt, const Eigen::Quaterniond& q_b0b, double azimuth) {
  // Levelled attitude times the rotation since levelling, turned about the vertical so that the
  // forward axis points along `azimuth`.
  const Eigen::Matrix3d R_tilt = nav::rotationLbFromEuler(tilt);
  const Eigen::Matrix3d R_now0 = R_tilt * q_b0b.toRotationMatrix();
  const Eigen::Vector3d fwd = R_now0.col(1);
  const double A0 = azimuth - std::atan2(fwd.x(), fwd.y());
  const Eigen::Matrix3d Rz = Eigen::AngleAxisd(-A0, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return {Rz * R_tilt, Eigen::Quaterniond(Rz * R_now0).normalized()};
}

nav::NavState imuStateAtFix(const nav::GpsFix& fix, double t, const Eigen::Quaterniond& q_lb,
                            const Eigen::Vector3d& lever_arm_b) {
  nav::NavState s;
  s.t = t;
  s.q_lb = q_lb;
  // The IMU is at the antenna minus the lever arm.
  const nav::earth::Radii r = nav::earth::radii(fix.lat);
  const Eigen::Vector3d d = nav::earth::enuToGeodeticDelta(fix.lat, fix.h, r, q_lb * lever_arm_b);
  s.lat = fix.lat - d(0);
  s.lon = fix.lon - d(1);
  s.h = fix.h - d(2);
  s.v_l = fix.has_velocity ? fix.v_l : Eigen::Vector3d::Zero();
  return s;
}

namespace {

// One running estimator.
struct Runner {
  EstimatorSpec spec;
  std::unique_ptr<nav::Ekf15> ekf15;
  std::unique_ptr<nav::Ekf9> ekf9;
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
  const double dt = truth.dt();
  const std::size_t k_level = static_cast<std::size_t>(std::llround(sc.alignment_duration / dt));

  const sim::DriveMotion motion = sim::driveMotion(truth);
  nav::FilterConfig cfg_full = filterConfigOf(sc, nav::ErrorModel::kFull, motion);
  nav::FilterConfig cfg_paper = filterConfigOf(sc, nav::ErrorModel::kPaper, motion);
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

  nav::StaticLeveller leveller;
  bool levelled = false, started = false;
  nav::EulerAngles tilt{};
  Eigen::Quaterniond q_b0b = Eigen::Quaterniond::Identity();  // body rotation since levelling
  double tilt_noise_sigma = 0.0;
  double t_level = 0.0;
  sim::RandomStream az_noise(sc.seed, trial, sim::NoiseSource::FilterInitialAttitude);

  auto start = [&](const nav::GpsFix& fix, double t, double azimuth_sigma, const Eigen::Matrix3d& R_lb_level,
                   const Eigen::Quaterniond& q_lb) {
    const nav::NavState s = imuStateAtFix(fix, t, q_lb, cfg_full.lever_arm_b);
    const Eigen::Matrix<double, 15, 15> P0 =
        alignmentCovariance(cfg_full, s, R_lb_level, fix, tilt_noise_sigma, azimuth_sigma, t - t_level, !sc.filter.azimuth_given);
    for (Runner& rn : runners) {
      switch (rn.spec.kind) {
        case EstimatorKind::kInsOnly:
        case EstimatorKind::kEkf15Full:
        case EstimatorKind::kEkf15Paper: {
          rn.ekf15 = std::make_unique<nav::Ekf15>();
          const auto& c = rn.spec.kind == EstimatorKind::kEkf15Paper ? cfg_paper : cfg_full;
          if (rn.ekf15->initialise(c, s, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), P0) != nav::Status::kOk)
            throw std::runtime_error(sc.source_path + ": the filter rejected its configuration");
          break;
        }
        case EstimatorKind::kEkf9Paper:
        case EstimatorKind::kEkf9Full: {
          rn.ekf9 = std::make_unique<nav::Ekf9>();
          const auto& c = rn.spec.kind == EstimatorKind::kEkf9Paper ? cfg_paper : cfg_full;
          if (rn.ekf9->initialise(c, s, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), P0.topLeftCorner<9, 9>()) !=
              nav::Status::kOk)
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
  TrialRun result;
  std::size_t fixes_after_levelling = 0;
  double fastest_fix_mps = 0.0;  // horizontal speed of the fastest fix after levelling
  const sim::ImuErrors& e = sc.imu.errors;
  const double accel_vrw = e.accel_vrw.maxCoeff();
  const double grid = opt.output_dt;
  std::size_t k = 1;
  for (; k < truth.size(); ++k) {
    nav::ImuIncrement inc = imu.next();
    inc.dtheta_b = R_bs * inc.dtheta_b;
    inc.dvel_b = R_bs * inc.dvel_b;
    const double t = truth[k].state.t;

    if (!levelled) {
      leveller.add(inc);
      if (k >= k_level) {
        if (leveller.level(0.0, tilt) != nav::Status::kOk)
          throw std::runtime_error(sc.source_path + ": levelling failed (the vehicle is not at rest at the end of the alignment)");
        levelled = true;
        t_level = t;
        tilt_noise_sigma = leveller.tiltSigma(0.0, accel_vrw);
      }
    } else if (started) {
      for (Runner& rn : runners) {
        if (rn.ekf15) rn.ekf15->predict(inc);
        if (rn.ekf9) rn.ekf9->predict(inc);
      }
    } else {
      q_b0b = (q_b0b * nav::quatFromRotationVector(inc.dtheta_b)).normalized();
    }

    // GPS fixes delivered up to now (latency: a fix reaches the filter at t_arrival and is applied
    // then, as a flight filter without a state buffer would).
    while (have_gm && gm.t_arrival <= t + kOnGrid) {
      if (started) {
        for (Runner& rn : runners) {
          if (rn.spec.kind == EstimatorKind::kGpsOnly) {
            rn.last_fix = gm.fix;
            continue;
          }
          if (!rn.updates) continue;
          rn.last_report = rn.ekf15 ? rn.ekf15->updateGps(gm.fix) : rn.ekf9->updateGps(gm.fix);
          // A reset fix was gated out first: its NIS counts like any other rejected one.
          rn.has_nis = rn.last_report.status == nav::Status::kOk || rn.last_report.status == nav::Status::kRejectedByGate ||
                       rn.last_report.status == nav::Status::kResetToFix;
        }
      } else if (levelled) {
        ++fixes_after_levelling;
        if (gm.fix.has_velocity) fastest_fix_mps = std::max(fastest_fix_mps, std::hypot(gm.fix.v_l.x(), gm.fix.v_l.y()));
        // The heading the body's forward axis has now: given (the truth's plus a draw of its stated
        // error), or the GPS course once fast enough.
        double azimuth = 0.0, azimuth_sigma = 0.0;
        bool have_azimuth = false;
        if (sc.filter.azimuth_given) {
          azimuth_sigma = sc.filter.azimuth_sigma;
          azimuth = nav::eulerFromRotationLb(truth[k].state.q_lb.toRotationMatrix()).azimuth +
                    azimuth_sigma * az_noise.normal();
          have_azimuth = true;
        } else if (gm.fix.has_velocity &&
                   nav::azimuthFromVelocity(gm.fix.v_l, sc.filter.alignment_speed, azimuth) == nav::Status::kOk) {
          const double speed = std::hypot(gm.fix.v_l.x(), gm.fix.v_l.y());
          azimuth_sigma = nav::azimuthFromVelocitySigma(speed, std::max(gm.fix.vel_std_enu.x(), gm.fix.vel_std_enu.y()));
          have_azimuth = true;
        }
        if (have_azimuth) {
          const AzimuthAlignment al = alignToAzimuth(tilt, q_b0b, azimuth);
          start(gm.fix, t, azimuth_sigma, al.R_lb_level, al.q_lb);
          result.start_t = t;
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
  if (!started) {
    char why[320];
    if (!levelled)
      std::snprintf(why, sizeof why, "the drive (%.6g s) ends before the alignment (alignment_s %.6g s) is over",
                    truth.duration(), sc.alignment_duration);
    else if (fixes_after_levelling == 0)
      std::snprintf(why, sizeof why, "no GPS fix arrived after the alignment ended at %.6g s (outages or the drive's end)", t_level);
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
