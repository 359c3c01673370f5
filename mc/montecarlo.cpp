#include "mc/montecarlo.hpp"

#include <omp.h>

#include <chrono>
#include <cmath>
#include <limits>
#include <cstdlib>
#include <ctime>
#include <exception>
#include <memory>
#include <stdexcept>
#include <type_traits>

#include "mc/cluster.hpp"

namespace mc {

HeadingZTally tallyHeadingZ(const std::vector<double>& heading_z, double bound) {
  HeadingZTally t;
  for (const double z : heading_z) {
    if (std::isnan(z)) {
      ++t.nan;
      continue;
    }
    ++t.trials;
    t.max = std::isnan(t.max) ? z : std::max(t.max, z);
    if (z > bound) ++t.beyond;
  }
  return t;
}

std::vector<analysis::OutageSpan> outageSpans(const sim::Scenario& sc) {
  std::vector<analysis::OutageSpan> out;
  for (const sim::OutageWindow& w : sc.gps.outages) out.push_back({w.start, w.duration});
  return out;
}

namespace {

double threadCpuSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

// What one trial leaves for the fold: its records per estimator (time order) and its row.
struct TrialOutput {
  std::vector<std::vector<analysis::EpochRecord>> records;  // [estimator][epoch]
  TrialRow row;
  std::size_t imu_epochs = 0;
  double cpu_s = 0.0;
  std::string error;  // "trial K: what()" if the trial failed
};

}  // namespace

analysis::EpochRecord toRecord(const TrialEpoch& ep, std::int64_t trial) {
  analysis::EpochRecord r;
  r.trial = trial;
  r.t = ep.t;
  r.in_outage = ep.in_outage;
  const double lat = ep.truth.lat, h = ep.truth.h;
  if (ep.states >= 9) {
    const int n = ep.states;
    analysis::setErrorsFromState(r, ep.error.head(n), ep.P.topLeftCorner(n, n), lat, h);
  } else {
    // gps_only: position and velocity only.
    Eigen::Matrix<double, 9, 1> e9 = ep.error.head<9>();
    e9.tail<3>().setConstant(analysis::kNaN);
    analysis::setErrorsFromState(r, e9, lat, h);
    const Eigen::VectorXd s = analysis::errorStateToMetresScale(6, lat, h);
    const auto sig = [&](int i) { return s(i) * std::sqrt(ep.P(i, i)); };
    r.pos_sigma_enu_m = {sig(1), sig(0), sig(2)};
    r.vel_sigma_enu_mps = {sig(3), sig(4), sig(5)};
    const auto value = [](const analysis::NeesResult& res, int dof) {
      return analysis::ChiSquareValue{res.ok() ? res.value : analysis::kNaN, dof};
    };
    r.nees[analysis::index(analysis::NeesGroup::kState)] = value(analysis::nees(ep.error.head<6>(), ep.P.topLeftCorner<6, 6>()), 6);
    r.nees[analysis::index(analysis::NeesGroup::kPosition)] = value(analysis::nees(ep.error.head<3>(), ep.P.topLeftCorner<3, 3>()), 3);
    r.nees[analysis::index(analysis::NeesGroup::kVelocity)] =
        value(analysis::nees(ep.error.segment<3>(3), ep.P.block<3, 3>(3, 3)), 3);
  }
  if (ep.has_nis) r.nis = {ep.gps.nis, ep.gps.dim};
  if (ep.nhc_dof > 0) r.nhc_nis = {ep.nhc_nis, ep.nhc_dof};
  if (ep.odo_dof > 0) r.odo_nis = {ep.odo_nis, ep.odo_dof};
  return r;
}

namespace {

long envTrial(const char* name) {
  const char* v = std::getenv(name);
  return v != nullptr && *v != '\0' ? std::strtol(v, nullptr, 10) : -1;
}

// Trial `trial`: its records per estimator and its row, or the error it raised.
TrialOutput runOneTrial(const sim::Scenario& sc, const sim::Trajectory& truth, const std::vector<EstimatorSpec>& specs,
                        int trial, const RunOptions& opt, double out_dt, std::size_t expected,
                        const std::vector<analysis::TimeWindow>& windows) {
  const TrialOptions& topt = opt.trial;
  TrialOutput out;
  try {
    // Test hook (tests/mpi): INSMC_TEST_FAIL_TRIAL=K makes trial K fail, to show that a failure
    // on any rank ends the whole run; INSMC_TEST_CRASH_TRIAL=K kills its process outright.
    static const long fail_trial = envTrial("INSMC_TEST_FAIL_TRIAL"), crash_trial = envTrial("INSMC_TEST_CRASH_TRIAL");
    if (trial == crash_trial) std::abort();
    if (trial == fail_trial) throw std::runtime_error("failed on purpose (INSMC_TEST_FAIL_TRIAL)");
    const double c0 = threadCpuSeconds();
    out.records.assign(specs.size(), {});
    for (auto& v : out.records) v.reserve(expected);
    out.row.trial = trial;
    out.row.seed = sc.seed;
    out.row.estimators.assign(specs.size(), {});
    std::vector<double> sum_h2(specs.size(), 0.0), sum_nees(specs.size(), 0.0);
    std::vector<int> n_h(specs.size(), 0), n_nees(specs.size(), 0);
    std::vector<double> max_hz(specs.size(), -1.0);  // -1: no heading NEES yet; NaN: a non-finite one
    // Heading convergence per estimator: the start of the current run of epochs within
    // kHeadingSettleDeg (NaN: outside), the first run that lasted kHeadingSettleHoldS (+inf: none
    // yet; NaN: a non-finite error came first), and whether an attitude error was seen at all.
    std::vector<double> within_since(specs.size(), analysis::kNaN);
    std::vector<double> converged_t(specs.size(), std::numeric_limits<double>::infinity());
    std::vector<char> has_att(specs.size(), 0);

    std::vector<analysis::TrialWindowSums> window_sums(specs.size(), analysis::TrialWindowSums(windows));
    for (auto& r : out.row.estimators) {
      r.outage_end_h_err_m.assign(sc.gps.outages.size(), analysis::kNaN);
      r.probe_h_err_m.assign(opt.probe_times.size(), analysis::kNaN);
    }
    const TrialRun run = runTrial(sc, truth, specs, static_cast<std::uint32_t>(trial), topt, [&](const TrialEpoch& ep) {
      const auto i = static_cast<std::size_t>(ep.estimator);
      analysis::EpochRecord rec = toRecord(ep, trial);
      TrialEstimatorRow& row = out.row.estimators[i];
      const nav::NavState& x = ep.estimate;
      const bool finite = std::isfinite(x.lat) && std::isfinite(x.lon) && std::isfinite(x.h) && x.v_l.allFinite() &&
                          x.q_lb.coeffs().allFinite() && ep.P.topLeftCorner(ep.states, ep.states).allFinite();
      if (!finite) ++row.nonfinite_epochs;
      const double herr = rec.horizontalError();
      // End of each outage: the last epoch before GPS returns.
      for (std::size_t w = 0; w < sc.gps.outages.size(); ++w) {
        const auto& win = sc.gps.outages[w];
        if (ep.t >= win.start && ep.t < win.start + win.duration) row.outage_end_h_err_m[w] = herr;
      }
      for (std::size_t j = 0; j < opt.probe_times.size(); ++j)
        if (std::abs(ep.t - opt.probe_times[j]) < 1e-3 * out_dt) row.probe_h_err_m[j] = herr;
      if (std::isfinite(herr)) {
        sum_h2[i] += herr * herr;
        ++n_h[i];
      }
      const auto& ne = rec.nees[analysis::index(analysis::NeesGroup::kState)];
      if (ne.present() && std::isfinite(ne.value)) {
        sum_nees[i] += ne.value;
        ++n_nees[i];
      }
      const double au = rec.att_err_enu_deg[2];
      if (ep.states >= nav::state::kNav && std::isinf(converged_t[i])) {
        has_att[i] = 1;
        if (!std::isfinite(au)) {
          converged_t[i] = analysis::kNaN;
        } else if (std::abs(au) > kHeadingSettleDeg) {
          within_since[i] = analysis::kNaN;
        } else {
          if (std::isnan(within_since[i])) within_since[i] = ep.t;
          if (ep.t - within_since[i] >= kHeadingSettleHoldS - 1e-9) converged_t[i] = within_since[i];
        }
      }
      const auto& nh = rec.nees[analysis::index(analysis::NeesGroup::kHeading)];
      if (nh.present() && !std::isnan(max_hz[i]))
        max_hz[i] = std::isfinite(nh.value) ? std::max(max_hz[i], std::sqrt(nh.value)) : analysis::kNaN;
      if (ep.stop_verdict >= 0) {
        const bool stood = ep.truth_standing;
        if (stood) ++(ep.stop_verdict == 1 ? row.stop_detected : row.stop_missed);
        else if (ep.stop_verdict == 1) ++row.stop_false;
      }
      row.end_h_err_m = herr;
      row.end_v_err_m = rec.verticalError();
      row.end_estimate = ep.estimate;
      window_sums[i].add(rec);
      out.records[i].push_back(rec);
    });
    for (std::size_t i = 0; i < specs.size(); ++i) {
      TrialEstimatorRow& row = out.row.estimators[i];
      if (n_h[i] > 0) row.rms_h_err_m = std::sqrt(sum_h2[i] / n_h[i]);
      if (n_nees[i] > 0) row.mean_nees = sum_nees[i] / n_nees[i];
      if (max_hz[i] != -1.0) row.max_heading_z = max_hz[i];
      if (has_att[i])
        row.heading_settle_s = std::isfinite(converged_t[i]) ? std::max(0.0, converged_t[i] - run.start_t) : converged_t[i];
      row.windows = window_sums[i].values();
    }
    out.imu_epochs = run.imu_epochs;
    for (std::size_t i = 0; i < specs.size() && i < run.covariance_repairs.size(); ++i)
      out.row.estimators[i].covariance_repairs = static_cast<std::int64_t>(run.covariance_repairs[i]);
    for (std::size_t i = 0; i < specs.size() && i < run.fix_time_rejections.size(); ++i)
      out.row.estimators[i].fix_time_rejections = static_cast<std::int64_t>(run.fix_time_rejections[i]);
    for (std::size_t i = 0; i < specs.size() && i < run.nhc_rejections.size(); ++i) {
      out.row.estimators[i].nhc_rejections = static_cast<std::int64_t>(run.nhc_rejections[i]);
      out.row.estimators[i].zupt_refusals = static_cast<std::int64_t>(run.zupt_refusals[i]);
    }
    for (std::size_t i = 0; i < specs.size() && i < run.odometer_rejections.size(); ++i) {
      out.row.estimators[i].odometer_rejections = static_cast<std::int64_t>(run.odometer_rejections[i]);
      if (specs[i].kind == EstimatorKind::kEkf16Odo)
        out.row.estimators[i].odometer_dropouts = static_cast<std::int64_t>(run.odometer_dropouts);
    }
    for (std::size_t i = 0; i < specs.size() && i < run.yaw_bank.size(); ++i) {
      TrialEstimatorRow& row = out.row.estimators[i];
      row.yaw_bank = run.yaw_bank[i].on;
      row.yaw_bank_resolved_s = run.yaw_bank[i].resolved_s;
      row.yaw_bank_reset = run.yaw_bank[i].reset;
    }
    out.row.started = run.started;
    out.row.start_t = run.start_t;
    out.row.not_started_reason = run.not_started_reason;
    out.cpu_s = threadCpuSeconds() - c0;
  } catch (const std::exception& e) {
    out.error = "trial " + std::to_string(trial) + ": " + e.what();
  } catch (...) {
    out.error = "trial " + std::to_string(trial) + ": unknown error";
  }
  return out;
}

// The trials [first, first + n) on OpenMP threads.
void runBlock(const sim::Scenario& sc, const sim::Trajectory& truth, const std::vector<EstimatorSpec>& specs,
              const RunOptions& opt, double out_dt, std::size_t expected, const std::vector<analysis::TimeWindow>& windows,
              int first, int n, std::vector<TrialOutput>& outputs) {
  outputs.assign(static_cast<std::size_t>(n), TrialOutput{});
#pragma omp parallel for num_threads(opt.threads) schedule(dynamic, 1)
  for (int j = 0; j < n; ++j)
    outputs[static_cast<std::size_t>(j)] = runOneTrial(sc, truth, specs, first + j, opt, out_dt, expected, windows);
}

// A block's outputs as one message from a worker rank to rank 0. Records are trivially copyable
// and travel as their bytes (the ranks run the same binary); the rest field by field.
static_assert(std::is_trivially_copyable_v<analysis::EpochRecord>);
static_assert(std::is_trivially_copyable_v<analysis::TrialWindowValues>);

void putState(ByteWriter& w, const nav::NavState& s) {
  for (double v : {s.t, s.lat, s.lon, s.h, s.v_l.x(), s.v_l.y(), s.v_l.z(), s.q_lb.w(), s.q_lb.x(), s.q_lb.y(), s.q_lb.z()})
    w.put(v);
}

nav::NavState getState(ByteReader& r) {
  nav::NavState s;
  s.t = r.get<double>();
  s.lat = r.get<double>();
  s.lon = r.get<double>();
  s.h = r.get<double>();
  for (int i = 0; i < 3; ++i) s.v_l(i) = r.get<double>();
  const double w = r.get<double>(), x = r.get<double>(), y = r.get<double>(), z = r.get<double>();
  s.q_lb = Eigen::Quaterniond(w, x, y, z);
  return s;
}

std::vector<char> encodeBlock(const std::vector<TrialOutput>& outputs) {
  ByteWriter w;
  w.put<std::uint64_t>(outputs.size());
  for (const TrialOutput& o : outputs) {
    w.putString(o.error);
    w.put<std::uint64_t>(o.imu_epochs);
    w.put(o.cpu_s);
    w.put<std::int64_t>(o.row.trial);
    w.put<std::uint64_t>(o.row.seed);
    w.put<std::uint8_t>(o.row.started ? 1 : 0);
    w.put(o.row.start_t);
    w.putString(o.row.not_started_reason);
    w.put<std::uint64_t>(o.row.estimators.size());
    for (const TrialEstimatorRow& e : o.row.estimators) {
      w.put(e.end_h_err_m);
      w.put(e.end_v_err_m);
      w.put(e.rms_h_err_m);
      w.put(e.mean_nees);
      w.put(e.max_heading_z);
      w.put(e.heading_settle_s);
      w.putVector(e.outage_end_h_err_m);
      w.putVector(e.probe_h_err_m);
      w.putVector(e.windows);
      w.put<std::int64_t>(e.nonfinite_epochs);
      w.put<std::int64_t>(e.covariance_repairs);
      w.put<std::int64_t>(e.fix_time_rejections);
      for (const std::int64_t v : {e.stop_detected, e.stop_missed, e.stop_false, e.nhc_rejections, e.zupt_refusals,
                                   e.odometer_rejections, e.odometer_dropouts})
        w.put<std::int64_t>(v);
      w.put<std::uint8_t>(e.yaw_bank ? 1 : 0);
      w.put(e.yaw_bank_resolved_s);
      w.put<std::uint8_t>(e.yaw_bank_reset ? 1 : 0);
      putState(w, e.end_estimate);
    }
    w.put<std::uint64_t>(o.records.size());
    for (const auto& recs : o.records) w.putVector(recs);
  }
  return std::move(w.bytes());
}

std::vector<TrialOutput> decodeBlock(const std::vector<char>& bytes) {
  ByteReader r(bytes);
  std::vector<TrialOutput> outputs(r.get<std::uint64_t>());
  for (TrialOutput& o : outputs) {
    o.error = r.getString();
    o.imu_epochs = r.get<std::uint64_t>();
    o.cpu_s = r.get<double>();
    o.row.trial = static_cast<int>(r.get<std::int64_t>());
    o.row.seed = r.get<std::uint64_t>();
    o.row.started = r.get<std::uint8_t>() != 0;
    o.row.start_t = r.get<double>();
    o.row.not_started_reason = r.getString();
    o.row.estimators.resize(r.get<std::uint64_t>());
    for (TrialEstimatorRow& e : o.row.estimators) {
      e.end_h_err_m = r.get<double>();
      e.end_v_err_m = r.get<double>();
      e.rms_h_err_m = r.get<double>();
      e.mean_nees = r.get<double>();
      e.max_heading_z = r.get<double>();
      e.heading_settle_s = r.get<double>();
      e.outage_end_h_err_m = r.getVector<double>();
      e.probe_h_err_m = r.getVector<double>();
      e.windows = r.getVector<analysis::TrialWindowValues>();
      e.nonfinite_epochs = r.get<std::int64_t>();
      e.covariance_repairs = r.get<std::int64_t>();
      e.fix_time_rejections = r.get<std::int64_t>();
      for (std::int64_t* v : {&e.stop_detected, &e.stop_missed, &e.stop_false, &e.nhc_rejections, &e.zupt_refusals,
                              &e.odometer_rejections, &e.odometer_dropouts})
        *v = r.get<std::int64_t>();
      e.yaw_bank = r.get<std::uint8_t>() != 0;
      e.yaw_bank_resolved_s = r.get<double>();
      e.yaw_bank_reset = r.get<std::uint8_t>() != 0;
      e.end_estimate = getState(r);
    }
    o.records.resize(r.get<std::uint64_t>());
    for (auto& recs : o.records) recs = r.getVector<analysis::EpochRecord>();
  }
  if (!r.done()) throw std::runtime_error("MPI block message longer than its contents (mismatched build)");
  return outputs;
}

constexpr int kBlockTag = 17;

}  // namespace

MonteCarloResult runMonteCarlo(const sim::Scenario& sc, const sim::Trajectory& truth, const RunOptions& run_opt,
                               const std::function<void(const TrialRow&)>& on_trial) {
  // The drive's motion, for the filter-noise rule, once for every trial.
  RunOptions opt = run_opt;
  if (!opt.trial.motion) opt.trial.motion = std::make_shared<const sim::DriveMotion>(sim::driveMotion(truth));
  if (opt.trials < 1) throw std::runtime_error("the number of trials must be at least 1");
  if (opt.threads < 1) throw std::runtime_error("the number of threads must be at least 1");
  const std::vector<EstimatorSpec> specs = estimatorsOf(sc);
  const double out_dt = opt.trial.output_dt > 0.0 ? opt.trial.output_dt : truth.dt();
  const analysis::EpochGrid grid{0.0, out_dt};
  const auto expected = static_cast<std::size_t>(truth.duration() / out_dt) + 2;
  const Cluster& cluster = opt.local_only ? Cluster::single() : Cluster::world();

  MonteCarloResult res;
  res.trials = opt.trials;
  res.threads = opt.threads;
  res.ranks = cluster.size();
  res.root = cluster.isRoot();
  res.seed = sc.seed;
  res.truth_start = truth[0].state;
  res.truth_end = truth[truth.size() - 1].state;
  const std::vector<analysis::TimeWindow> windows = analysis::consistencyWindows(outageSpans(sc), opt.after_outage_window_s);
  for (const EstimatorSpec& s : specs)
    res.estimators.push_back({s, analysis::EpochStatistics(grid, 0.95, expected), analysis::OutageStatistics(outageSpans(sc), grid),
                              analysis::TrialMeanStatistics(windows)});

  // Blocks of trials go round-robin to the ranks: block b to rank b mod R. The block size must be
  // the same on every rank; the results do not depend on it (the fold is in trial order).
  const int block = opt.block > 0 ? opt.block : 4 * opt.threads;
  const int blocks = (opt.trials + block - 1) / block;
  const int ranks = cluster.size();
  std::vector<TrialOutput> outputs;
  const auto t0 = std::chrono::steady_clock::now();

  if (!cluster.isRoot()) {
    // A worker: run its blocks and send each to rank 0 as it completes. A failed trial travels in
    // its block, and rank 0 ends the run with its message.
    for (int b = cluster.rank(); b < blocks; b += ranks) {
      const int first = b * block;
      runBlock(sc, truth, specs, opt, out_dt, expected, windows, first, std::min(block, opt.trials - first), outputs);
      cluster.send(0, kBlockTag, encodeBlock(outputs));
    }
    res.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return res;
  }

  for (int b = 0; b < blocks; ++b) {
    const int first = b * block;
    const int n = std::min(block, opt.trials - first);
    const int owner = b % ranks;
    if (owner == 0) {
      runBlock(sc, truth, specs, opt, out_dt, expected, windows, first, n, outputs);
    } else {
      outputs = decodeBlock(cluster.receive(owner, kBlockTag));
      if (outputs.size() != static_cast<std::size_t>(n))
        throw std::runtime_error("rank " + std::to_string(owner) + " sent a block of " + std::to_string(outputs.size()) +
                                 " trials, expected " + std::to_string(n));
    }
    // Fold in trial order: the fixed order makes every floating-point sum reproducible.
    for (TrialOutput& out : outputs) {
      if (!out.error.empty()) {
        throw std::runtime_error(ranks > 1 ? "rank " + std::to_string(owner) + ", " + out.error : out.error);
      }
      for (std::size_t i = 0; i < specs.size(); ++i) {
        for (const analysis::EpochRecord& r : out.records[i]) {
          res.estimators[i].epochs.add(r);
          res.estimators[i].outages.add(r);
        }
        res.estimators[i].trial_means.addTrial(out.row.estimators[i].windows);
        res.estimators[i].nonfinite_epochs += out.row.estimators[i].nonfinite_epochs;
        res.estimators[i].covariance_repairs += out.row.estimators[i].covariance_repairs;
        if (out.row.estimators[i].covariance_repairs > 0) ++res.estimators[i].trials_with_repairs;
        res.estimators[i].fix_time_rejections += out.row.estimators[i].fix_time_rejections;
        res.estimators[i].stop_detected += out.row.estimators[i].stop_detected;
        res.estimators[i].stop_missed += out.row.estimators[i].stop_missed;
        res.estimators[i].stop_false += out.row.estimators[i].stop_false;
        res.estimators[i].nhc_rejections += out.row.estimators[i].nhc_rejections;
        res.estimators[i].zupt_refusals += out.row.estimators[i].zupt_refusals;
        res.estimators[i].odometer_rejections += out.row.estimators[i].odometer_rejections;
        res.estimators[i].odometer_dropouts += out.row.estimators[i].odometer_dropouts;
        // Every filter has an attitude (9 states or more); gps_only has none.
        if (out.row.started && specs[i].states() >= nav::state::kNav) {
          EstimatorResult& er = res.estimators[i];
          er.heading_settle_s.push_back(out.row.estimators[i].heading_settle_s);
          er.heading_z.push_back(out.row.estimators[i].max_heading_z);
          if (out.row.estimators[i].yaw_bank) {
            ++er.trials_yaw_bank;
            er.yaw_bank_resolved_s.push_back(out.row.estimators[i].yaw_bank_resolved_s);
            if (std::isfinite(out.row.estimators[i].yaw_bank_resolved_s)) ++er.trials_yaw_bank_resolved;
            if (out.row.estimators[i].yaw_bank_reset) ++er.trials_yaw_bank_reset;
          }
        }
      }
      res.imu_epochs += out.imu_epochs;
      if (!out.row.started) {
        if (res.trials_not_started++ == 0) {
          res.first_not_started = out.row.trial;
          res.first_not_started_reason = out.row.not_started_reason;
        }
      }
      res.cpu_s += out.cpu_s;
      if (on_trial) on_trial(out.row);
      out = TrialOutput{};
    }
    if (opt.progress) opt.progress(first + n, opt.trials);
  }
  res.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return res;
}

}  // namespace mc
