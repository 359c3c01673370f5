// Speed of one Monte Carlo IMU epoch and of a whole trial (project issue 4).
//
// Every benchmark reports items per second = IMU epochs per second on one core (the budget is
// 1,000,000, about 1 us per epoch, for sensor synthesis + mechanization + one ekf15_full). The
// pieces: ImuSynthesizer::next with every error of the mpu6050 profile on, Strapdown::update,
// Ekf15::predict at covariance decimation 1, 10 and 25, Ekf15::updateGps; then a whole trial of
// scenarios/urban_outages.yaml with the single estimator ekf15_full: a hand-written loop (IMU and
// GPS synthesis, predict, update at 1 Hz) and, when the mc library is built, mc::runTrial itself.
// Inputs are the urban_outages truth (CVODE, generated once per process, not timed).
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <string>
#include <vector>

#include "nav/nav.hpp"
#include "sim/filter_setup.hpp"
#include "sim/gps_model.hpp"
#include "sim/imu_model.hpp"
#include "sim/imu_profiles.hpp"
#include "sim/random.hpp"
#include "sim/scenario_io.hpp"
#include "sim/truth.hpp"
#ifdef INSMC_HAVE_MC
#include "mc/trial.hpp"
#endif

namespace {

std::string sourceDir() {
  if (const char* d = std::getenv("INSMC_SOURCE_DIR")) return d;
  return INSMC_SOURCE_DIR;
}

struct Urban {
  sim::Scenario sc;
  sim::Trajectory truth;
  std::vector<nav::ImuIncrement> ideal;  // the truth's exact increments, samples 1..n
};

const Urban& urban() {
  static const Urban u = [] {
    Urban x;
    x.sc = sim::loadScenario(sourceDir() + "/scenarios/urban_outages.yaml");
    x.truth = sim::generateTruth(x.sc);
    for (std::size_t k = 1; k < x.truth.size(); ++k) x.ideal.push_back(x.truth[k].imu);
    return x;
  }();
  return u;
}

// A matched filter: the noise model copies the scenario's IMU truth, as the harness does when the
// filter keys are unset (urban_outages leaves them unset).
nav::FilterConfig matchedConfig(const sim::Scenario& sc, int decimation) {
  nav::FilterConfig cfg;
  cfg.model = nav::ErrorModel::kFull;
  const sim::ImuErrors& e = sc.imu.errors;
  cfg.imu.gyro_arw = e.gyro_arw;
  cfg.imu.accel_vrw = e.accel_vrw;
  cfg.imu.gyro_drift.sigma = e.gyro_gm_sigma;
  cfg.imu.gyro_drift.tau = e.gyro_gm_tau;
  cfg.imu.accel_bias.sigma = e.accel_gm_sigma;
  cfg.imu.accel_bias.tau = e.accel_gm_tau;
  cfg.lever_arm_b = sc.gps.lever_arm_b;
  cfg.covariance_decimation = decimation;
  return cfg;
}

// One standard normal deviate from a counter-based stream (the IMU draws 12 per sample).
void BM_RandomStreamNormal(benchmark::State& state) {
  sim::RandomStream rs(3, 0, sim::NoiseSource::GyroWhite);
  for (auto _ : state) benchmark::DoNotOptimize(rs.normal());
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_RandomStreamNormal);

// Sensor synthesis with every error of the mpu6050 profile on (white noise, turn-on bias,
// Gauss-Markov drift, scale factor, misalignment, g-sensitivity, saturation, quantisation).
void BM_ImuSynthesizerNext(benchmark::State& state) {
  const Urban& u = urban();
  sim::ImuConfig cfg = u.sc.imu;
  cfg.errors = sim::imuProfile("mpu6050");
  std::uint32_t trial = 0;
  sim::ImuSynthesizer imu(cfg, u.truth, u.sc.seed, trial);
  for (auto _ : state) {
    if (!imu.hasNext()) imu = sim::ImuSynthesizer(cfg, u.truth, u.sc.seed, ++trial);
    benchmark::DoNotOptimize(imu.next());
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_ImuSynthesizerNext);

void BM_StrapdownUpdate(benchmark::State& state) {
  const Urban& u = urban();
  nav::Strapdown mech;
  mech.reset(u.truth[0].state);
  std::size_t k = 0;
  for (auto _ : state) {
    if (k == u.ideal.size()) {
      k = 0;
      mech.reset(u.truth[0].state);
    }
    mech.update(u.ideal[k++]);
    benchmark::DoNotOptimize(mech.state());
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_StrapdownUpdate);

// predict() = compensation + mechanization + (every `decimation` samples) F, Qc, Phi, Qd and
// P = Phi P Phi^T + Qd; the argument is the decimation.
void BM_Ekf15Predict(benchmark::State& state) {
  const Urban& u = urban();
  const nav::FilterConfig cfg = matchedConfig(u.sc, static_cast<int>(state.range(0)));
  nav::Ekf15 ekf;
  const auto init = [&] { ekf.initialise(cfg, u.truth[0].state, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()); };
  init();
  std::size_t k = 0;
  for (auto _ : state) {
    if (k == u.ideal.size()) {
      k = 0;
      init();
    }
    benchmark::DoNotOptimize(ekf.predict(u.ideal[k++]));
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_Ekf15Predict)->Arg(1)->Arg(5)->Arg(10)->Arg(25);

// The covariance propagation alone over one decimated interval (0.2 s), at a moving, tilted state
// of the urban drive: the dense reference (discretise<15> and two 15 x 15 x 15 products) and the
// block-structured nav::propagateCovariance, which computes the same to round-off.
struct PropagationInputs {
  nav::Matrix15d F, Qc, P0;
};

PropagationInputs propagationInputs() {
  const Urban& u = urban();
  const nav::FilterConfig cfg = matchedConfig(u.sc, 1);
  const sim::TruthSample& s = u.truth[u.truth.size() / 3];
  PropagationInputs in;
  in.F = nav::continuousF(nav::ErrorModel::kFull, s.state, s.state.q_lb * (s.imu.dvel_b / s.imu.dt), cfg.imu);
  in.Qc = nav::continuousQ(cfg, s.state.q_lb.toRotationMatrix());
  in.P0 = nav::initialCovariance<15>(cfg, s.state);
  return in;
}

void BM_PropagateDense(benchmark::State& state) {
  const PropagationInputs in = propagationInputs();
  nav::Matrix15d P = in.P0;
  for (auto _ : state) {
    nav::Matrix15d Phi, Qd, PhiP;
    nav::discretise<15>(in.F, in.Qc, 0.2, Phi, Qd);
    PhiP.noalias() = Phi * P;
    P.noalias() = PhiP * Phi.transpose();
    P += Qd;
    P = 0.5 * (P + P.transpose()).eval();
    benchmark::DoNotOptimize(P);
  }
}
BENCHMARK(BM_PropagateDense);

void BM_PropagateStructured(benchmark::State& state) {
  const PropagationInputs in = propagationInputs();
  nav::Matrix15d P = in.P0;
  for (auto _ : state) {
    nav::propagateCovariance<15>(in.F, in.Qc, 0.2, P);
    benchmark::DoNotOptimize(P);
  }
}
BENCHMARK(BM_PropagateStructured);

// An error-free fix at the truth with urban_outages' reported sigmas.
nav::GpsFix fixAtTruth(const nav::NavState& s) {
  nav::GpsFix fix;
  fix.t = s.t;
  fix.lat = s.lat;
  fix.lon = s.lon;
  fix.h = s.h;
  fix.v_l = s.v_l;
  fix.pos_std_enu = {2.12, 2.12, 4.24};
  fix.vel_std_enu = Eigen::Vector3d::Constant(0.1);
  return fix;
}

// One 6-row GPS update (gate, Joseph form, feedback) on a filter that has run 10 s; each iteration
// works on a fresh copy of that filter (the copy, about 2 kB, is included in the time).
void BM_Ekf15UpdateGps(benchmark::State& state) {
  const Urban& u = urban();
  const nav::FilterConfig cfg = matchedConfig(u.sc, 1);
  nav::Ekf15 base;
  base.initialise(cfg, u.truth[0].state, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero());
  for (std::size_t k = 0; k < 500; ++k) base.predict(u.ideal[k]);
  const nav::GpsFix fix = fixAtTruth(u.truth[500].state);
  for (auto _ : state) {
    nav::Ekf15 ekf = base;
    benchmark::DoNotOptimize(ekf.updateGps(fix));
    benchmark::DoNotOptimize(ekf.covariance());
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_Ekf15UpdateGps);

// The filter's cost per IMU epoch for each state layout (nav/error_state.hpp) as the Monte Carlo
// runs it: predict at every epoch (covariance decimation 10) and a GPS update every 50 epochs
// (1 Hz at 50 Hz), with every optional block's sigma set, so that all of its arithmetic runs. The
// truth's own increments and fixes at the truth (no sensor synthesis). Items = IMU epochs.
template <int N>
void layoutEpochs(benchmark::State& state, nav::ErrorModel model, bool heading_constrained = false, bool nhc = false,
                  bool odometer = false) {
  const Urban& u = urban();
  nav::FilterConfig cfg = matchedConfig(u.sc, 10);
  cfg.model = model;
  cfg.odometer.quantum = 0.02;
  if (heading_constrained) sim::applyEstimatorOptions("ekf15_oc", cfg);
  cfg.gps_pos_error.sigma = {1.96, 1.96, 3.9};
  cfg.imu.gyro_scale.sigma.setConstant(2e-3);
  cfg.imu.accel_scale.sigma.setConstant(1e-3);
  cfg.imu.gyro_g_sensitivity_sigma.setConstant(1.8e-4);
  cfg.imu.gyro_misalign_sigma = 1e-3;
  cfg.imu.accel_misalign_sigma = 1e-3;
  cfg.imu.gyro_wander = {Eigen::Vector3d::Constant(7e-5), Eigen::Vector3d::Constant(100.0)};
  nav::Ekf<N> ekf;
  ekf.initialise(cfg, u.truth[0].state, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero());
  std::size_t k = 0;
  std::int64_t epochs = 0;
  for (auto _ : state) {
    if (k + 1 >= u.ideal.size()) {
      ekf.initialise(cfg, u.truth[0].state, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero());
      k = 0;
    }
    ekf.predict(u.ideal[k]);
    ++k;
    if (nhc && k % cfg.nhc.every_samples == 0) benchmark::DoNotOptimize(nav::updateNhc(ekf, cfg.nhc));
    if constexpr (N == nav::state::kOdo)
      if (odometer && k % 5 == 0 && k >= 5) {
        // The truth's own forward distance over the last 0.1 s, counted in 2 cm pulses.
        const double T = u.truth[k].state.t - u.truth[k - 5].state.t;
        const double s = 0.5 * (u.truth[k].state.v_l.norm() + u.truth[k - 5].state.v_l.norm());
        const nav::OdometerMeasurement m{u.truth[k - 5].state.t, u.truth[k].state.t, 0.02 * std::round(s * T / 0.02)};
        benchmark::DoNotOptimize(nav::updateOdometer(ekf, cfg.odometer, m));
      }
    if (k % 50 == 0) {
      benchmark::DoNotOptimize(ekf.updateGps(fixAtTruth(u.truth[k].state)));
    }
    ++epochs;
  }
  state.SetItemsProcessed(epochs);
}
template <int N>
void BM_LayoutEpoch(benchmark::State& state) {
  layoutEpochs<N>(state, nav::ErrorModel::kFull);
}
// The invariant EKF (nav/invariant_error.hpp) on the same epochs: its F, the map of P0, the
// iterated update and the group feedback with its covariance reset.
template <int N>
void BM_InvariantEpoch(benchmark::State& state) {
  layoutEpochs<N>(state, nav::ErrorModel::kInvariant);
}
// ekf15_oc: the observability-constrained heading's threshold at every covariance propagation.
void BM_HeadingConstrainedEpoch(benchmark::State& state) {
  layoutEpochs<15>(state, nav::ErrorModel::kFull, true);
}
BENCHMARK(BM_InvariantEpoch<15>);
BENCHMARK(BM_InvariantEpoch<33>);
BENCHMARK(BM_InvariantEpoch<48>);
// ekf15_nhc: the non-holonomic constraint every 5 IMU epochs (10 Hz) on top (nav/nhc.hpp).
void BM_NhcEpoch(benchmark::State& state) {
  layoutEpochs<15>(state, nav::ErrorModel::kFull, false, true);
}
// ekf16_odo_nhc: and the wheel odometer every 5 IMU epochs (nav/odometer.hpp).
void BM_OdometerNhcEpoch(benchmark::State& state) {
  layoutEpochs<16>(state, nav::ErrorModel::kFull, false, true, true);
}
// ekf19_nhc: the NHC with the car's slip as second-order states (nav/error_model.hpp: the slip pair).
void BM_SlipPairNhcEpoch(benchmark::State& state) {
  layoutEpochs<19>(state, nav::ErrorModel::kFull, false, true);
}
BENCHMARK(BM_HeadingConstrainedEpoch);
BENCHMARK(BM_NhcEpoch);
BENCHMARK(BM_SlipPairNhcEpoch);
BENCHMARK(BM_OdometerNhcEpoch);
BENCHMARK(BM_LayoutEpoch<9>);
BENCHMARK(BM_LayoutEpoch<15>);
BENCHMARK(BM_LayoutEpoch<18>);
BENCHMARK(BM_LayoutEpoch<21>);
BENCHMARK(BM_LayoutEpoch<24>);
BENCHMARK(BM_LayoutEpoch<27>);
BENCHMARK(BM_LayoutEpoch<33>);
BENCHMARK(BM_LayoutEpoch<48>);

// A whole trial of urban_outages with one ekf15_full, written out by hand: IMU synthesis, the
// mounting rotation, predict at every IMU epoch and the 1 Hz GPS fixes from GpsSynthesizer. The
// filter starts from the true state (no alignment). Items = IMU epochs; argument = decimation.
void BM_TrialHandLoop(benchmark::State& state) {
  const Urban& u = urban();
  const nav::FilterConfig cfg = matchedConfig(u.sc, static_cast<int>(state.range(0)));
  std::uint32_t trial = 0;
  std::int64_t epochs = 0;
  int accepted = 0;
  for (auto _ : state) {
    sim::ImuSynthesizer imu(u.sc.imu, u.truth, u.sc.seed, trial);
    sim::GpsSynthesizer gps(u.sc.gps, u.truth, u.sc.seed, trial);
    ++trial;
    const Eigen::Matrix3d R_bs = imu.R_bs();
    nav::Ekf15 ekf;
    ekf.initialise(cfg, u.truth[0].state, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero());
    sim::GpsMeasurement m;
    bool have_fix = gps.next(m);
    while (imu.hasNext()) {
      nav::ImuIncrement inc = imu.next();
      inc.dtheta_b = R_bs * inc.dtheta_b;
      inc.dvel_b = R_bs * inc.dvel_b;
      ekf.predict(inc);
      ++epochs;
      while (have_fix && m.t_arrival <= inc.t + 1e-9) {
        accepted += ekf.updateGps(m.fix).accepted ? 1 : 0;
        have_fix = gps.next(m);
      }
    }
    benchmark::DoNotOptimize(ekf.state());
  }
  state.SetItemsProcessed(epochs);
  state.counters["accepted_fixes_per_trial"] =
      benchmark::Counter(static_cast<double>(accepted) / static_cast<double>(state.iterations()));
}
BENCHMARK(BM_TrialHandLoop)->Arg(1)->Arg(5)->Arg(10)->Arg(25)->Unit(benchmark::kMillisecond);

#ifdef INSMC_HAVE_MC
// The same through the harness: mc::runTrial with the single estimator ekf15_full, output at the
// scenario's 1 Hz. Items = IMU epochs (runTrial's return value); argument = decimation.
void BM_McRunTrialEkf15Full(benchmark::State& state) {
  const Urban& u = urban();
  const std::vector<mc::EstimatorSpec> est{{"ekf15_full", mc::EstimatorKind::kEkf15Full}};
  mc::TrialOptions opt;
  opt.covariance_decimation = static_cast<int>(state.range(0));
  std::uint32_t trial = 0;
  std::int64_t epochs = 0;
  for (auto _ : state) {
    epochs += static_cast<std::int64_t>(
        mc::runTrial(u.sc, u.truth, est, trial++, opt, [](const mc::TrialEpoch& e) { benchmark::DoNotOptimize(e.t); })
            .imu_epochs);
  }
  state.SetItemsProcessed(epochs);
}
BENCHMARK(BM_McRunTrialEkf15Full)->Arg(1)->Arg(5)->Arg(10)->Arg(25)->Unit(benchmark::kMillisecond);
#endif

}  // namespace

BENCHMARK_MAIN();
