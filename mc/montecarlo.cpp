#include "mc/montecarlo.hpp"

#include <omp.h>

#include <chrono>
#include <cmath>
#include <ctime>
#include <exception>
#include <stdexcept>

namespace mc {

namespace {

std::vector<analysis::OutageSpan> outageSpans(const sim::Scenario& sc) {
  std::vector<analysis::OutageSpan> out;
  for (const sim::OutageWindow& w : sc.gps.outages) out.push_back({w.start, w.duration});
  return out;
}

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
  std::exception_ptr error;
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
  return r;
}

MonteCarloResult runMonteCarlo(const sim::Scenario& sc, const sim::Trajectory& truth, const RunOptions& opt,
                               const std::function<void(const TrialRow&)>& on_trial) {
  if (opt.trials < 1) throw std::runtime_error("the number of trials must be at least 1");
  if (opt.threads < 1) throw std::runtime_error("the number of threads must be at least 1");
  const std::vector<EstimatorSpec> specs = estimatorsOf(sc);
  const double out_dt = opt.trial.output_dt > 0.0 ? opt.trial.output_dt : truth.dt();
  const analysis::EpochGrid grid{0.0, out_dt};
  const auto expected = static_cast<std::size_t>(truth.duration() / out_dt) + 2;

  MonteCarloResult res;
  res.trials = opt.trials;
  res.threads = opt.threads;
  res.seed = sc.seed;
  res.truth_start = truth[0].state;
  res.truth_end = truth[truth.size() - 1].state;
  for (const EstimatorSpec& s : specs)
    res.estimators.push_back({s, analysis::EpochStatistics(grid, 0.95, expected), analysis::OutageStatistics(outageSpans(sc), grid)});

  const int block = opt.block > 0 ? opt.block : 4 * opt.threads;
  std::vector<TrialOutput> outputs(static_cast<std::size_t>(block));
  const auto t0 = std::chrono::steady_clock::now();
  for (int first = 0; first < opt.trials; first += block) {
    const int n = std::min(block, opt.trials - first);
#pragma omp parallel for num_threads(opt.threads) schedule(dynamic, 1)
    for (int j = 0; j < n; ++j) {
      TrialOutput& out = outputs[static_cast<std::size_t>(j)];
      out = TrialOutput{};
      const int trial = first + j;
      try {
        const double c0 = threadCpuSeconds();
        out.records.assign(specs.size(), {});
        for (auto& v : out.records) v.reserve(expected);
        out.row.trial = trial;
        out.row.seed = sc.seed;
        out.row.estimators.assign(specs.size(), {});
        std::vector<double> sum_h2(specs.size(), 0.0), sum_nees(specs.size(), 0.0);
        std::vector<int> n_h(specs.size(), 0), n_nees(specs.size(), 0);
        for (auto& r : out.row.estimators) r.outage_end_h_err_m.assign(sc.gps.outages.size(), analysis::kNaN);
        out.imu_epochs = runTrial(sc, truth, specs, static_cast<std::uint32_t>(trial), opt.trial, [&](const TrialEpoch& ep) {
          const auto i = static_cast<std::size_t>(ep.estimator);
          analysis::EpochRecord rec = toRecord(ep, trial);
          TrialEstimatorRow& row = out.row.estimators[i];
          const double herr = rec.horizontalError();
          // End of each outage: the last epoch before GPS returns.
          for (std::size_t w = 0; w < sc.gps.outages.size(); ++w) {
            const auto& win = sc.gps.outages[w];
            if (ep.t >= win.start && ep.t < win.start + win.duration) row.outage_end_h_err_m[w] = herr;
          }
          if (std::isfinite(herr)) {
            sum_h2[i] += herr * herr;
            ++n_h[i];
          }
          const auto& ne = rec.nees[analysis::index(analysis::NeesGroup::kState)];
          if (ne.present() && std::isfinite(ne.value)) {
            sum_nees[i] += ne.value;
            ++n_nees[i];
          }
          row.end_h_err_m = herr;
          row.end_v_err_m = rec.verticalError();
          row.end_estimate = ep.estimate;
          out.records[i].push_back(rec);
        });
        for (std::size_t i = 0; i < specs.size(); ++i) {
          TrialEstimatorRow& row = out.row.estimators[i];
          if (n_h[i] > 0) row.rms_h_err_m = std::sqrt(sum_h2[i] / n_h[i]);
          if (n_nees[i] > 0) row.mean_nees = sum_nees[i] / n_nees[i];
        }
        out.cpu_s = threadCpuSeconds() - c0;
      } catch (...) {
        out.error = std::current_exception();
      }
    }
    // Fold in trial order: the fixed order makes every floating-point sum reproducible.
    for (int j = 0; j < n; ++j) {
      TrialOutput& out = outputs[static_cast<std::size_t>(j)];
      if (out.error) std::rethrow_exception(out.error);
      for (std::size_t i = 0; i < specs.size(); ++i) {
        for (const analysis::EpochRecord& r : out.records[i]) {
          res.estimators[i].epochs.add(r);
          res.estimators[i].outages.add(r);
        }
      }
      res.imu_epochs += out.imu_epochs;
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
