#include "study/run_files.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <iomanip>
#include <numbers>
#include <sstream>
#include <stdexcept>

#include "analysis/consistency.hpp"
#include "nav/nav.hpp"
#include "sim/filter_setup.hpp"
#include "sim/gps_model.hpp"
#include "sim/truth.hpp"

namespace study {

namespace fs = std::filesystem;
using analysis::Channel;
using analysis::NeesGroup;
using analysis::index;

namespace {

constexpr double kRadToDeg = 180.0 / std::numbers::pi;

}  // namespace


const std::vector<std::string>& epochsCsvColumns() {
  static const std::vector<std::string> cols = {
      "t_s", "estimator", "trials", "in_outage",
      "rms_pos_h_m", "rms_pos_v_m", "mean_pos_e_m", "mean_pos_n_m", "mean_pos_u_m",
      "sigma_pos_h_m", "sigma_pos_v_m",
      "rms_vel_mps", "sigma_vel_mps", "rms_att_deg", "sigma_att_deg",
      "anees_state", "anees_state_dof", "anees_state_lo", "anees_state_hi",
      "anees_pos", "anees_pos_lo", "anees_pos_hi",
      "anees_vel", "anees_vel_lo", "anees_vel_hi",
      "anees_att", "anees_att_lo", "anees_att_hi",
      "anees_gyro", "anees_gyro_lo", "anees_gyro_hi",
      "anees_accel", "anees_accel_lo", "anees_accel_hi",
      "anis", "anis_dof", "anis_lo", "anis_hi",
      "mean_gyro_x_dph", "mean_gyro_y_dph", "mean_gyro_z_dph", "rms_gyro_x_dph", "rms_gyro_y_dph", "rms_gyro_z_dph",
      "sigma_gyro_x_dph", "sigma_gyro_y_dph", "sigma_gyro_z_dph",
      "mean_accel_x_mg", "mean_accel_y_mg", "mean_accel_z_mg", "rms_accel_x_mg", "rms_accel_y_mg", "rms_accel_z_mg",
      "sigma_accel_x_mg", "sigma_accel_y_mg", "sigma_accel_z_mg",
      "anees_gps_error", "anees_gps_error_lo", "anees_gps_error_hi",
      "anees_gyro_scale", "anees_gyro_scale_lo", "anees_gyro_scale_hi",
      "anees_accel_scale", "anees_accel_scale_lo", "anees_accel_scale_hi",
      "mean_gps_err_e_m", "mean_gps_err_n_m", "mean_gps_err_u_m", "rms_gps_err_e_m", "rms_gps_err_n_m", "rms_gps_err_u_m",
      "sigma_gps_err_e_m", "sigma_gps_err_n_m", "sigma_gps_err_u_m",
      "mean_gyro_sf_x_ppm", "mean_gyro_sf_y_ppm", "mean_gyro_sf_z_ppm", "rms_gyro_sf_x_ppm", "rms_gyro_sf_y_ppm",
      "rms_gyro_sf_z_ppm", "sigma_gyro_sf_x_ppm", "sigma_gyro_sf_y_ppm", "sigma_gyro_sf_z_ppm",
      "mean_accel_sf_x_ppm", "mean_accel_sf_y_ppm", "mean_accel_sf_z_ppm", "rms_accel_sf_x_ppm", "rms_accel_sf_y_ppm",
      "rms_accel_sf_z_ppm", "sigma_accel_sf_x_ppm", "sigma_accel_sf_y_ppm", "sigma_accel_sf_z_ppm",
      "anees_gyro_gsens", "anees_gyro_gsens_lo", "anees_gyro_gsens_hi"};
  static const std::vector<std::string> all = [] {
    std::vector<std::string> c = cols;
    for (const char* what : {"mean", "rms", "sigma"})
      for (const char* ij : {"xx", "xy", "xz", "yx", "yy", "yz", "zx", "zy", "zz"})
        c.push_back(std::string(what) + "_gyro_gs_" + ij + "_dphpg");
    for (const char* h : {"anees_heading", "anees_heading_lo", "anees_heading_hi", "mean_att_u_deg", "rms_att_u_deg",
                          "sigma_att_u_deg", "anis_nhc", "anis_nhc_dof", "anis_nhc_lo", "anis_nhc_hi", "anis_odo",
                          "anis_odo_dof", "anis_odo_lo", "anis_odo_hi"})
      c.push_back(h);
    return c;
  }();
  return all;
}

void writeEpochsCsv(std::ostream& out, const std::vector<std::string>& names,
                    const std::vector<analysis::EpochStatisticsSummary>& sums) {
  out << csvLine(epochsCsvColumns());
  std::size_t n_epochs = 0;
  for (const auto& s : sums) n_epochs = std::max(n_epochs, s.epochs.size());
  const auto dofPerRun = [](const analysis::ChiSquareStats& c) {
    return c.count > 0 ? fmt(static_cast<double>(c.dof) / static_cast<double>(c.count)) : std::string("nan");
  };
  for (std::size_t k = 0; k < n_epochs; ++k) {
    for (std::size_t i = 0; i < sums.size(); ++i) {
      if (k >= sums[i].epochs.size()) continue;
      const analysis::EpochSummary& e = sums[i].epochs[k];
      if (e.records == 0) continue;
      const auto& ch = e.channels;
      const auto& st = e.nees[index(NeesGroup::kState)];
      const auto& po = e.nees[index(NeesGroup::kPosition)];
      const auto& ve = e.nees[index(NeesGroup::kVelocity)];
      const auto& at = e.nees[index(NeesGroup::kAttitude)];
      const auto& gy = e.nees[index(NeesGroup::kGyro)];
      const auto& ac = e.nees[index(NeesGroup::kAccel)];
      const std::string outage = e.inOutage() ? "1" : (e.gpsAvailable() ? "0" : "mixed");
      std::vector<std::string> row = {fmt(e.t), names[i], std::to_string(e.records), outage,
                      fmt(ch[index(Channel::kPosHorizontal)].rms), fmt(ch[index(Channel::kPosU)].rms),
                      fmt(ch[index(Channel::kPosE)].mean), fmt(ch[index(Channel::kPosN)].mean),
                      fmt(ch[index(Channel::kPosU)].mean),
                      fmt(ch[index(Channel::kPosHorizontal)].sigma_rms), fmt(ch[index(Channel::kPosU)].sigma_rms),
                      fmt(ch[index(Channel::kVelNorm)].rms), fmt(ch[index(Channel::kVelNorm)].sigma_rms),
                      fmt(ch[index(Channel::kAttNorm)].rms), fmt(ch[index(Channel::kAttNorm)].sigma_rms),
                      fmt(st.average), dofPerRun(st), fmt(st.lower), fmt(st.upper),
                      fmt(po.average), fmt(po.lower), fmt(po.upper),
                      fmt(ve.average), fmt(ve.lower), fmt(ve.upper),
                      fmt(at.average), fmt(at.lower), fmt(at.upper),
                      fmt(gy.average), fmt(gy.lower), fmt(gy.upper),
                      fmt(ac.average), fmt(ac.lower), fmt(ac.upper),
                      fmt(e.nis.average), dofPerRun(e.nis), fmt(e.nis.lower), fmt(e.nis.upper),
                      fmt(ch[index(Channel::kGyroX)].mean), fmt(ch[index(Channel::kGyroY)].mean),
                      fmt(ch[index(Channel::kGyroZ)].mean), fmt(ch[index(Channel::kGyroX)].rms),
                      fmt(ch[index(Channel::kGyroY)].rms), fmt(ch[index(Channel::kGyroZ)].rms),
                      fmt(ch[index(Channel::kGyroX)].sigma_rms), fmt(ch[index(Channel::kGyroY)].sigma_rms),
                      fmt(ch[index(Channel::kGyroZ)].sigma_rms),
                      fmt(ch[index(Channel::kAccelX)].mean), fmt(ch[index(Channel::kAccelY)].mean),
                      fmt(ch[index(Channel::kAccelZ)].mean), fmt(ch[index(Channel::kAccelX)].rms),
                      fmt(ch[index(Channel::kAccelY)].rms), fmt(ch[index(Channel::kAccelZ)].rms),
                      fmt(ch[index(Channel::kAccelX)].sigma_rms), fmt(ch[index(Channel::kAccelY)].sigma_rms),
                      fmt(ch[index(Channel::kAccelZ)].sigma_rms)};
      // The optional layout blocks: their ANEES, then mean, RMS and sigma per component.
      for (const NeesGroup g : {NeesGroup::kGpsError, NeesGroup::kGyroScale, NeesGroup::kAccelScale}) {
        const auto& c = e.nees[index(g)];
        for (const double x : {c.average, c.lower, c.upper}) row.push_back(fmt(x));
      }
      for (const Channel first : {Channel::kGpsErrE, Channel::kGyroScaleX, Channel::kAccelScaleX}) {
        const std::size_t f = index(first);
        for (std::size_t a = 0; a < 3; ++a) row.push_back(fmt(ch[f + a].mean));
        for (std::size_t a = 0; a < 3; ++a) row.push_back(fmt(ch[f + a].rms));
        for (std::size_t a = 0; a < 3; ++a) row.push_back(fmt(ch[f + a].sigma_rms));
      }
      const auto& gs = e.nees[index(NeesGroup::kGyroGSens)];
      for (const double x : {gs.average, gs.lower, gs.upper}) row.push_back(fmt(x));
      const std::size_t g0 = index(Channel::kGyroGSensFirst);
      for (std::size_t a = 0; a < 9; ++a) row.push_back(fmt(ch[g0 + a].mean));
      for (std::size_t a = 0; a < 9; ++a) row.push_back(fmt(ch[g0 + a].rms));
      for (std::size_t a = 0; a < 9; ++a) row.push_back(fmt(ch[g0 + a].sigma_rms));
      const auto& hd = e.nees[index(NeesGroup::kHeading)];
      for (const double x : {hd.average, hd.lower, hd.upper}) row.push_back(fmt(x));
      const auto& au = ch[index(Channel::kAttU)];
      for (const double x : {au.mean, au.rms, au.sigma_rms}) row.push_back(fmt(x));
      row.push_back(fmt(e.nhc_nis.average));
      row.push_back(dofPerRun(e.nhc_nis));
      row.push_back(fmt(e.nhc_nis.lower));
      row.push_back(fmt(e.nhc_nis.upper));
      row.push_back(fmt(e.odo_nis.average));
      row.push_back(dofPerRun(e.odo_nis));
      row.push_back(fmt(e.odo_nis.lower));
      row.push_back(fmt(e.odo_nis.upper));
      out << csvLine(row);
    }
  }
}

// ---- trials.csv ----

std::vector<std::string> trialsCsvColumns(const std::vector<std::string>& names, std::size_t outages) {
  std::vector<std::string> c = {"trial", "seed"};
  for (const std::string& n : names) {
    c.push_back(n + ".end_h_err_m");
    c.push_back(n + ".end_v_err_m");
    c.push_back(n + ".rms_h_err_m");
    c.push_back(n + ".mean_nees");
    for (std::size_t w = 0; w < outages; ++w) c.push_back(n + ".outage" + std::to_string(w) + "_end_h_err_m");
    c.push_back(n + ".max_heading_z");
    c.push_back(n + ".heading_settle_s");
    if (sim::hasYawBank(n)) {
      c.push_back(n + ".yaw_bank_resolved_s");
      c.push_back(n + ".yaw_bank_reset");
    }
  }
  return c;
}

std::string trialsCsvRow(const mc::TrialRow& row) {
  std::vector<std::string> f = {std::to_string(row.trial), std::to_string(row.seed)};
  for (const mc::TrialEstimatorRow& e : row.estimators) {
    f.push_back(fmt(e.end_h_err_m));
    f.push_back(fmt(e.end_v_err_m));
    f.push_back(fmt(e.rms_h_err_m));
    f.push_back(fmt(e.mean_nees));
    for (const double v : e.outage_end_h_err_m) f.push_back(fmt(v));
    f.push_back(fmt(e.max_heading_z));
    f.push_back(fmt(e.heading_settle_s));
    if (e.yaw_bank) {
      f.push_back(fmt(e.yaw_bank_resolved_s));
      f.push_back(e.yaw_bank_reset ? "1" : "0");
    }
  }
  return csvLine(f);
}

// ---- outage_curves.csv ----

const std::vector<std::string>& outageCurvesCsvColumns() {
  static const std::vector<std::string> cols = {"estimator", "window", "start_s", "duration_s", "offset_s", "t_s",
                                                "count", "p50_m", "p95_m", "max_m"};
  return cols;
}

void writeOutageCurvesCsv(std::ostream& out, const std::vector<std::string>& names,
                          const std::vector<analysis::OutageSummary>& sums) {
  out << csvLine(outageCurvesCsvColumns());
  for (std::size_t i = 0; i < sums.size(); ++i)
    for (std::size_t w = 0; w < sums[i].windows.size(); ++w) {
      const analysis::OutageWindowSummary& win = sums[i].windows[w];
      for (const analysis::CurvePoint& p : win.curve)
        out << csvLine({names[i], std::to_string(w), fmt(win.start), fmt(win.duration), fmt(p.offset),
                        fmt(win.start + p.offset), std::to_string(p.horizontal.count), fmt(p.horizontal.p50),
                        fmt(p.horizontal.p95), fmt(p.horizontal.max)});
    }
}

// ---- trajectory.csv and gps_fixes.csv ----

const std::vector<std::string>& trajectoryCsvColumns() {
  static const std::vector<std::string> cols = {
      "t_s", "estimator", "in_outage",
      "true_e_m", "true_n_m", "true_u_m", "est_e_m", "est_n_m", "est_u_m",
      "err_h_m", "sigma_pos_e_m", "sigma_pos_n_m",
      "gyro_err_x_dph", "gyro_err_y_dph", "gyro_err_z_dph", "gyro_sigma_x_dph", "gyro_sigma_y_dph", "gyro_sigma_z_dph",
      "accel_err_x_mg", "accel_err_y_mg", "accel_err_z_mg", "accel_sigma_x_mg", "accel_sigma_y_mg", "accel_sigma_z_mg",
      "gps_err_e_m", "gps_err_n_m", "gps_err_u_m", "gps_sigma_e_m", "gps_sigma_n_m", "gps_sigma_u_m",
      "gyro_sf_err_x_ppm", "gyro_sf_err_y_ppm", "gyro_sf_err_z_ppm", "gyro_sf_sigma_x_ppm", "gyro_sf_sigma_y_ppm",
      "gyro_sf_sigma_z_ppm", "accel_sf_err_x_ppm", "accel_sf_err_y_ppm", "accel_sf_err_z_ppm", "accel_sf_sigma_x_ppm",
      "accel_sf_sigma_y_ppm", "accel_sf_sigma_z_ppm"};
  static const std::vector<std::string> all = [] {
    std::vector<std::string> c = cols;
    for (const char* what : {"err", "sigma"})
      for (const char* ij : {"xx", "xy", "xz", "yx", "yy", "yz", "zx", "zy", "zz"})
        c.push_back(std::string("gyro_gs_") + what + "_" + ij + "_dphpg");
    return c;
  }();
  return all;
}

const std::vector<std::string>& gpsFixesCsvColumns() {
  static const std::vector<std::string> cols = {
      "t_s", "t_arrival_s", "e_m", "n_m", "u_m", "vE_mps", "vN_mps", "vU_mps",
      "sigma_e_m", "sigma_n_m", "sigma_u_m", "err_e_m", "err_n_m", "err_u_m", "outlier"};
  return cols;
}

std::size_t writeTrialTrajectory(const sim::Scenario& sc, const sim::Trajectory& truth, const mc::TrialOptions& opt,
                                 std::uint32_t trial, const fs::path& dir) {
  const std::vector<mc::EstimatorSpec> specs = mc::estimatorsOf(sc);
  // Origin: the truth's first sample, the point the vehicle aligns at.
  const nav::NavState& o = truth[0].state;
  const auto enu = [&](double lat, double lon, double h) { return nav::earth::enuOffset(o.lat, o.lon, o.h, lat, lon, h); };

  AtomicFile traj(dir / "trajectory.csv");
  traj.stream() << csvLine(trajectoryCsvColumns());
  std::size_t rows = 0;
  mc::runTrial(sc, truth, specs, trial, opt, [&](const mc::TrialEpoch& ep) {
    // The same record the Monte Carlo folds, so err_h_m and the sensor columns are the run's.
    const analysis::EpochRecord r = mc::toRecord(ep, static_cast<std::int64_t>(trial));
    const Eigen::Vector3d t = enu(ep.truth.lat, ep.truth.lon, ep.truth.h);
    const Eigen::Vector3d e = enu(ep.estimate.lat, ep.estimate.lon, ep.estimate.h);
    std::vector<std::string> v = {fmt(ep.t), specs[static_cast<std::size_t>(ep.estimator)].name, ep.in_outage ? "1" : "0",
                                  fmt(t.x()), fmt(t.y()), fmt(t.z()), fmt(e.x()), fmt(e.y()), fmt(e.z()),
                                  fmt(r.horizontalError()), fmt(r.pos_sigma_enu_m[0]), fmt(r.pos_sigma_enu_m[1])};
    for (const auto* a : {&r.gyro_err_b_dph, &r.gyro_sigma_b_dph, &r.accel_err_b_mg, &r.accel_sigma_b_mg,
                          &r.gps_err_enu_m, &r.gps_sigma_enu_m, &r.gyro_scale_err_ppm, &r.gyro_scale_sigma_ppm,
                          &r.accel_scale_err_ppm, &r.accel_scale_sigma_ppm})
      for (const double x : *a) v.push_back(fmt(x));
    for (const auto* a : {&r.gyro_gsens_err_dphpg, &r.gyro_gsens_sigma_dphpg})
      for (const double x : *a) v.push_back(fmt(x));
    traj.stream() << csvLine(v);
    ++rows;
  });

  AtomicFile fixes(dir / "gps_fixes.csv");
  fixes.stream() << csvLine(gpsFixesCsvColumns());
  sim::GpsSynthesizer gps(sc.gps, truth, sc.seed, trial);  // the trial's own streams: the fixes it received
  sim::GpsMeasurement m;
  while (gps.next(m)) {
    const Eigen::Vector3d p = enu(m.fix.lat, m.fix.lon, m.fix.h);
    fixes.stream() << csvLine({fmt(m.fix.t), fmt(m.t_arrival), fmt(p.x()), fmt(p.y()), fmt(p.z()), fmt(m.fix.v_l.x()),
                               fmt(m.fix.v_l.y()), fmt(m.fix.v_l.z()), fmt(m.fix.pos_std_enu.x()),
                               fmt(m.fix.pos_std_enu.y()), fmt(m.fix.pos_std_enu.z()), fmt(m.pos_error_enu.x()),
                               fmt(m.pos_error_enu.y()), fmt(m.pos_error_enu.z()), m.outlier ? "1" : "0"});
  }
  traj.commit();
  fixes.commit();
  return rows;
}

// ---- summary.json ----

nlohmann::json warningsJson(const std::vector<RunWarning>& w) {
  nlohmann::json a = nlohmann::json::array();
  for (const RunWarning& x : w)
    a.push_back({{"code", x.code},
                 {"message", x.message},
                 {"estimator", x.estimator.empty() ? nlohmann::json(nullptr) : nlohmann::json(x.estimator)},
                 {"count", x.count}});
  return a;
}

nlohmann::json insideFractionsJson(const analysis::InsideFractions& f) {
  const auto one = [](const analysis::InsideFraction& x) {
    return nlohmann::json{{"epochs", x.epochs}, {"inside", x.inside}, {"fraction", jsonNumber(x.fraction)}};
  };
  return {{"all", one(f.all)}, {"in_outage", one(f.in_outage)}, {"gps_available", one(f.gps_available)}};
}

nlohmann::json epochSummaryJson(const analysis::EpochStatisticsSummary& s) {
  nlohmann::json j;
  j["t0_s"] = s.t0;
  j["dt_s"] = s.dt;
  j["confidence"] = s.confidence;
  j["trials"] = s.trials;
  j["epochs"] = s.epochs.size();
  nlohmann::json anees;
  for (std::size_t g = 0; g < analysis::kNeesGroups; ++g)
    anees[analysis::toString(static_cast<NeesGroup>(g))] = insideFractionsJson(s.anees[g]);
  j["anees_inside"] = anees;
  j["anis_inside"] = insideFractionsJson(s.anis);
  if (s.anis_nhc.all.epochs > 0) j["anis_nhc_inside"] = insideFractionsJson(s.anis_nhc);
  if (s.anis_odo.all.epochs > 0) j["anis_odo_inside"] = insideFractionsJson(s.anis_odo);
  // Mean over epochs (with a value) of the across-trial RMS of each channel, and of the filter's
  // RMS sigma of the same channel: the two should agree for a consistent filter.
  nlohmann::json rms, sig;
  for (std::size_t c = 0; c < analysis::kChannels; ++c) {
    double sum = 0, ssum = 0;
    std::int64_t n = 0, sn = 0;
    for (const auto& e : s.epochs) {
      if (std::isfinite(e.channels[c].rms)) sum += e.channels[c].rms, ++n;
      if (std::isfinite(e.channels[c].sigma_rms)) ssum += e.channels[c].sigma_rms, ++sn;
    }
    const std::string name = analysis::toString(static_cast<Channel>(c));
    rms[name] = jsonNumber(n > 0 ? sum / static_cast<double>(n) : analysis::kNaN);
    sig[name] = jsonNumber(sn > 0 ? ssum / static_cast<double>(sn) : analysis::kNaN);
  }
  j["mean_rms_over_epochs"] = rms;
  j["mean_sigma_rms_over_epochs"] = sig;
  // The failed NEES solves, summed over epochs (should be 0).
  nlohmann::json failed;
  for (std::size_t g = 0; g < analysis::kNeesGroups; ++g) {
    std::int64_t f = 0;
    for (const auto& e : s.epochs) f += e.nees[g].failed;
    failed[analysis::toString(static_cast<NeesGroup>(g))] = f;
  }
  j["nees_failed"] = failed;
  return j;
}

nlohmann::json outageSummaryJson(const analysis::OutageSummary& s) {
  nlohmann::json j;
  j["recovery_hold_epochs"] = s.hold_epochs;
  nlohmann::json windows = nlohmann::json::array();
  for (const auto& w : s.windows) {
    nlohmann::json wj;
    wj["start_s"] = w.start;
    wj["duration_s"] = w.duration;
    wj["first_epoch"] = w.first_epoch;
    wj["end_epoch"] = w.end_epoch;
    nlohmann::json cps = nlohmann::json::array();
    for (const auto& c : w.checkpoints) {
      const auto pct = [](const analysis::PercentileStats& p) {
        return nlohmann::json{{"count", p.count}, {"p50_m", jsonNumber(p.p50)}, {"p95_m", jsonNumber(p.p95)}, {"max_m", jsonNumber(p.max)}};
      };
      cps.push_back({{"checkpoint", std::isnan(c.nominal_offset) ? std::string("end") : fmt(c.nominal_offset) + " s"},
                     {"nominal_offset_s", jsonNumber(c.nominal_offset)},
                     {"offset_s", jsonNumber(c.offset)},
                     {"epoch", c.epoch},
                     {"horizontal", pct(c.horizontal)},
                     {"vertical", pct(c.vertical)}});
    }
    wj["checkpoints"] = cps;
    // The drift curve, column-wise (one entry per epoch into the outage; outage_curves.csv has it too).
    nlohmann::json off = nlohmann::json::array(), cnt = nlohmann::json::array(), p50 = nlohmann::json::array(),
                   p95 = nlohmann::json::array(), mx = nlohmann::json::array();
    for (const auto& p : w.curve) {
      off.push_back(p.offset);
      cnt.push_back(p.horizontal.count);
      p50.push_back(jsonNumber(p.horizontal.p50));
      p95.push_back(jsonNumber(p.horizontal.p95));
      mx.push_back(jsonNumber(p.horizontal.max));
    }
    wj["curve"] = {{"offset_s", off}, {"count", cnt}, {"p50_m", p50}, {"p95_m", p95}, {"max_m", mx}};
    nlohmann::json mn, rec;
    for (std::size_t g = 0; g < analysis::kNeesGroups; ++g) {
      const std::string name = analysis::toString(static_cast<NeesGroup>(g));
      mn[name] = {{"count", w.mean_nees[g].count}, {"mean", jsonNumber(w.mean_nees[g].mean)}, {"mean_dof", jsonNumber(w.mean_nees[g].mean_dof)}};
      rec[name] = {{"time_s", jsonNumber(w.recovery[g].time)}, {"epoch", w.recovery[g].epoch}};
    }
    wj["mean_nees"] = mn;
    wj["recovery"] = rec;
    windows.push_back(wj);
  }
  j["windows"] = windows;
  return j;
}

nlohmann::json trialMeanJson(const std::vector<analysis::TrialMeanWindowSummary>& s, double alpha) {
  nlohmann::json a = nlohmann::json::array();
  for (const auto& w : s) {
    nlohmann::json groups = nlohmann::json::object();
    for (std::size_t g = 0; g < analysis::kTrialMeanGroups; ++g) {
      const analysis::TrialMeanStats& t = w.groups[g];
      if (t.trials == 0 && t.failed == 0) continue;  // the estimator has no such group
      const analysis::ChiSquareInterval band = t.interval(alpha);
      groups[analysis::trialMeanGroupName(g)] = {
          {"trials", t.trials},
          {"values", t.values},
          {"failed", t.failed},
          {"mean_dof", jsonNumber(t.mean_dof)},
          {"mean", jsonNumber(t.mean_ratio * t.mean_dof)},
          {"mean_ratio", jsonNumber(t.mean_ratio)},
          {"sd_ratio", jsonNumber(t.sd_ratio)},
          {"sd_limit", jsonNumber(t.sd_limit)},
          {"standard_error", jsonNumber(t.standard_error)},
          {"t", jsonNumber(t.t)},
          {"p", jsonNumber(t.pValue())},
          {"band_ratio", {jsonNumber(band.lower), jsonNumber(band.upper)}},
          {"consistent", t.trials >= 2 && band.contains(t.mean_ratio)}};
    }
    a.push_back({{"window", w.window.name},
                 {"start_s", jsonNumber(w.window.start)},
                 {"end_s", jsonNumber(w.window.end)},
                 {"alpha", alpha},
                 {"groups", groups}});
  }
  return a;
}

nlohmann::json table1Json(const std::vector<Table1Row>& rows) {
  nlohmann::json a = nlohmann::json::array();
  for (const auto& r : rows)
    a.push_back({{"estimator", r.estimator},
                 {"rate", r.rate},
                 {"start_lat_deg", jsonNumber(r.start_lat_deg)},
                 {"start_lon_deg", jsonNumber(r.start_lon_deg)},
                 {"median_end_lat_deg", jsonNumber(r.median_end_lat_deg)},
                 {"median_end_lon_deg", jsonNumber(r.median_end_lon_deg)},
                 {"median_end_err_m", jsonNumber(r.median_end_err_m)},
                 {"median_rms_err_m", jsonNumber(r.median_rms_err_m)}});
  return a;
}

std::string table1Text(const std::vector<Table1Row>& rows) {
  std::ostringstream s;
  s << "Table 1 (paper_drive; medians over the trials)\n";
  char line[256];
  std::snprintf(line, sizeof line, "  %-12s %-20s %-22s %-22s %12s %12s\n", "estimator", "rate", "start lat/lon [deg]",
                "end lat/lon [deg]", "end err [m]", "RMS err [m]");
  s << line;
  for (const auto& r : rows) {
    std::snprintf(line, sizeof line, "  %-12s %-20s %10.6f %10.6f  %10.6f %10.6f  %12.2f %12.2f\n", r.estimator.c_str(),
                  r.rate.c_str(), r.start_lat_deg, r.start_lon_deg, r.median_end_lat_deg, r.median_end_lon_deg,
                  r.median_end_err_m, r.median_rms_err_m);
    s << line;
  }
  return s.str();
}

}  // namespace study
