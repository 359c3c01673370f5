// Truth generator: integrates the commanded car motion (truth_profile.hpp) over the WGS-84
// ellipsoid with SUNDIALS CVODE, together with the ideal IMU's angle and velocity increments.
//
// The body rate and specific force are derived from the kinematics and the integrated state:
//   omega_ib_b = omega_lb_b + R_lb^T (omega_ie_l + omega_el_l)
//   f_ib_b     = R_lb^T (v_l' + (2 omega_ie_l + omega_el_l) x v_l - g_l)
// and the state is then advanced with nav::navDerivative, the filter's own continuous model, so
// truth and mechanization share one WGS-84 definition and the truth satisfies that model exactly.
#include <cvode/cvode.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunnonlinsol/sunnonlinsol_fixedpoint.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <stdexcept>
#include <string>

#include "nav/attitude.hpp"
#include "nav/earth.hpp"
#include "nav/mechanization.hpp"
#include "sim/truth.hpp"
#include "sim/imu_model.hpp"
#include "sim/truth_profile.hpp"

namespace sim {

namespace {

// State vector layout. Position is integrated as offsets from the start point, so the relative
// tolerance acts on the distance travelled rather than on the ~0.5 rad latitude (1e-10 of it is
// 0.3 mm per step). The increments restart from zero at every IMU sample (CVodeReInit), so the
// relative tolerance acts on one sample's increment, not on their ever-growing sum.
enum : int {
  kDLat = 0,    // lat - lat0 [rad]
  kDLon = 1,    // lon - lon0 [rad]
  kDH = 2,      // h - h0 [m]
  kV = 3,       // v_l, 3 [m/s]
  kQ = 6,       // q_lb as w, x, y, z
  kTheta = 10,  // integral of omega_ib_b since the last sample, 3 [rad]
  kVel = 13,    // integral of f_ib_b since the last sample, 3 [m/s]
  kNx = 16
};

// Ten times tighter than the 1e-10: at 1e-10 the 10-minute drive's worst increment error
// is 4e-11 m/s (a 2x margin on the 1e-10 requirement), at 1e-11 it is 9e-12 m/s, for about the
// same run time (the restarts at each sample dominate).
constexpr double kRelTol = 1e-11;

struct Model {
  const detail::MotionProfile* profile = nullptr;
  double lat0 = 0.0, lon0 = 0.0, h0 = 0.0;
  std::string cvode_message;  // last message from CVODE's error handler
};

nav::NavState stateFrom(const Model& m, double t, const double* y) {
  nav::NavState s;
  s.t = t;
  s.lat = m.lat0 + y[kDLat];
  s.lon = m.lon0 + y[kDLon];
  s.h = m.h0 + y[kDH];
  s.v_l = Eigen::Vector3d(y[kV], y[kV + 1], y[kV + 2]);
  s.q_lb = Eigen::Quaterniond(y[kQ], y[kQ + 1], y[kQ + 2], y[kQ + 3]).normalized();
  return s;
}

struct Rates {
  Eigen::Vector3d omega_ib_b, f_ib_b;
};

Rates imuRates(const Model& m, const nav::NavState& s, double t) {
  const detail::Kinematics k = m.profile->at(t);
  const nav::earth::Radii r = nav::earth::radii(s.lat);
  const Eigen::Vector3d w_ie = nav::earth::omegaIeL(s.lat);
  const Eigen::Vector3d w_el = nav::earth::omegaElL(s.lat, s.h, r, s.v_l);
  const Eigen::Vector3d g_l(0.0, 0.0, -nav::earth::normalGravity(s.lat, s.h).g);
  const Eigen::Matrix3d R_bl = s.q_lb.toRotationMatrix().transpose();
  return {k.omegaLbB() + R_bl * (w_ie + w_el), R_bl * (k.accelerationL() + (2.0 * w_ie + w_el).cross(s.v_l) - g_l)};
}

// CVODE right-hand side. It must not throw through C code: a non-finite value is reported as a
// recoverable failure, which CVODE turns into an error return after its retries.
int rhs(sunrealtype t, N_Vector yv, N_Vector ydotv, void* user_data) {
  const Model& m = *static_cast<const Model*>(user_data);
  const double* y = N_VGetArrayPointer(yv);
  double* yd = N_VGetArrayPointer(ydotv);
  const nav::NavState s = stateFrom(m, t, y);
  const Rates w = imuRates(m, s, t);
  const nav::NavDerivative d = nav::navDerivative(s, w.omega_ib_b, w.f_ib_b);
  // q_lb' = 1/2 q_lb (x) [0, omega_lb_b], on the unnormalised state quaternion.
  const double qw = y[kQ], qx = y[kQ + 1], qy = y[kQ + 2], qz = y[kQ + 3];
  const double ox = d.omega_lb_b.x(), oy = d.omega_lb_b.y(), oz = d.omega_lb_b.z();
  yd[kQ] = 0.5 * (-qx * ox - qy * oy - qz * oz);
  yd[kQ + 1] = 0.5 * (qw * ox + qy * oz - qz * oy);
  yd[kQ + 2] = 0.5 * (qw * oy - qx * oz + qz * ox);
  yd[kQ + 3] = 0.5 * (qw * oz + qx * oy - qy * ox);
  for (int i = 0; i < 3; ++i) {
    yd[kDLat + i] = d.r_dot[i];
    yd[kV + i] = d.v_dot_l[i];
    yd[kTheta + i] = w.omega_ib_b[i];
    yd[kVel + i] = w.f_ib_b[i];
  }
  for (int i = 0; i < kNx; ++i)
    if (!std::isfinite(yd[i])) return 1;
  return 0;
}

void errorHandler(int /*code*/, const char* /*module*/, const char* function, char* msg, void* user_data) {
  static_cast<Model*>(user_data)->cvode_message = std::string(function) + ": " + msg;
}

// Owns the CVODE objects (C API) for exception safety.
struct Cvode {
  SUNContext ctx = nullptr;
  N_Vector y = nullptr, atol = nullptr;
  SUNNonlinearSolver nls = nullptr;
  void* mem = nullptr;
  ~Cvode() {
    if (mem) CVodeFree(&mem);
    if (nls) SUNNonlinSolFree(nls);
    if (atol) N_VDestroy(atol);
    if (y) N_VDestroy(y);
    if (ctx) SUNContext_Free(&ctx);
  }
};

}  // namespace

Trajectory generateTruth(const Scenario& scenario) {
  const std::string where = scenario.source_path.empty() ? "scenario '" + scenario.name + "'" : scenario.source_path;
  const double rate = scenario.imu.rate_hz;
  if (!std::isfinite(rate) || rate <= 0.0) throw std::runtime_error(where + ": imu.rate_hz must be > 0");
  const StartPoint& st = scenario.start;
  // The l-frame mechanization is singular at the poles (longitude rate, tan(lat)).
  if (!std::isfinite(st.lat) || std::abs(st.lat) > 1.55)
    throw std::runtime_error(where + ": start.lat must be within +-88.8 deg");
  if (!std::isfinite(st.lon) || !std::isfinite(st.h)) throw std::runtime_error(where + ": start position must be finite");

  const detail::MotionProfile profile(scenario);
  Model model;
  model.profile = &profile;
  model.lat0 = st.lat;
  model.lon0 = st.lon;
  model.h0 = st.h;

  auto check = [&](int flag, const char* what) {
    if (flag >= 0) return;
    char* name = CVodeGetReturnFlagName(flag);  // malloc'ed by SUNDIALS
    const std::string flag_name = name ? name : std::to_string(flag);
    std::free(name);
    throw std::runtime_error(where + ": truth integration failed: " + what + " returned " + flag_name +
                             (model.cvode_message.empty() ? "" : " (" + model.cvode_message + ")"));
  };
  auto checkPtr = [&](const void* p, const char* what) {
    if (!p) throw std::runtime_error(where + ": truth integration failed: " + what + " returned null");
  };

  Cvode cv;
  if (SUNContext_Create(nullptr, &cv.ctx) != 0) throw std::runtime_error(where + ": SUNContext_Create failed");
  cv.y = N_VNew_Serial(kNx, cv.ctx);
  cv.atol = N_VNew_Serial(kNx, cv.ctx);
  checkPtr(cv.y, "N_VNew_Serial");
  checkPtr(cv.atol, "N_VNew_Serial");
  double* y = N_VGetArrayPointer(cv.y);
  double* atol = N_VGetArrayPointer(cv.atol);

  // Absolute tolerances: the floor for a component near zero (at rest, at the start, at the
  // start of each increment), well below the 1e-10 rad, m/s target of one increment.
  const nav::earth::Radii r0 = nav::earth::radii(st.lat);
  const double pos_atol = 1e-9;  // [m]
  atol[kDLat] = pos_atol / (r0.M + st.h);
  atol[kDLon] = pos_atol / ((r0.N + st.h) * std::cos(st.lat));
  atol[kDH] = pos_atol;
  for (int i = 0; i < 3; ++i) {
    atol[kV + i] = 1e-12;       // [m/s]
    atol[kTheta + i] = 1e-14;   // [rad]
    atol[kVel + i] = 1e-13;     // [m/s]
  }
  for (int i = 0; i < 4; ++i) atol[kQ + i] = 1e-13;

  std::fill(y, y + kNx, 0.0);
  const Eigen::Quaterniond q0 = nav::quatLbFromEuler({0.0, 0.0, st.azimuth});
  y[kQ] = q0.w();
  y[kQ + 1] = q0.x();
  y[kQ + 2] = q0.y();
  y[kQ + 3] = q0.z();

  cv.mem = CVodeCreate(CV_ADAMS, cv.ctx);
  checkPtr(cv.mem, "CVodeCreate");
  check(CVodeSetErrHandlerFn(cv.mem, errorHandler, &model), "CVodeSetErrHandlerFn");
  check(CVodeInit(cv.mem, rhs, 0.0, cv.y), "CVodeInit");
  check(CVodeSVtolerances(cv.mem, kRelTol, cv.atol), "CVodeSVtolerances");
  check(CVodeSetUserData(cv.mem, &model), "CVodeSetUserData");
  cv.nls = SUNNonlinSol_FixedPoint(cv.y, 0, cv.ctx);
  checkPtr(cv.nls, "SUNNonlinSol_FixedPoint");
  check(CVodeSetNonlinearSolver(cv.mem, cv.nls), "CVodeSetNonlinearSolver");
  check(CVodeSetMaxNumSteps(cv.mem, 100000), "CVodeSetMaxNumSteps");

  const double dt = 1.0 / rate;
  // Samples cover the whole drive; the last one may lie up to one interval past its end, where
  // the commands hold their final values.
  const long K = static_cast<long>(std::ceil(profile.endTime() * rate - 1e-6));
  std::vector<TruthSample> samples;
  samples.reserve(static_cast<std::size_t>(K) + 1);

  // CVODE integrates the vehicle; a sample holds the IMU body frame b, turned against the vehicle
  // by the scenario's mounting error (R_vb constant, so the increments rotate exactly).
  const Eigen::Matrix3d R_vb = mountingRotation(scenario.vehicle.mounting_error_rpy);
  const Eigen::Matrix3d R_bv = R_vb.transpose();
  const Eigen::Quaterniond q_vb(R_vb);
  const bool turned = !scenario.vehicle.mounting_error_rpy.isZero(0.0);
  auto record = [&](double t_now, double t_prev) {
    TruthSample s;
    s.state = stateFrom(model, t_now, y);
    const Rates w = imuRates(model, s.state, t_now);
    s.omega_ib_b = w.omega_ib_b;
    s.f_ib_b = w.f_ib_b;
    s.imu.t = t_now;
    s.imu.dt = t_now - t_prev;
    s.imu.dtheta_b = Eigen::Vector3d(y[kTheta], y[kTheta + 1], y[kTheta + 2]);
    s.imu.dvel_b = Eigen::Vector3d(y[kVel], y[kVel + 1], y[kVel + 2]);
    if (turned) {
      s.state.q_lb = (s.state.q_lb * q_vb).normalized();
      s.omega_ib_b = R_bv * s.omega_ib_b;
      s.f_ib_b = R_bv * s.f_ib_b;
      s.imu.dtheta_b = R_bv * s.imu.dtheta_b;
      s.imu.dvel_b = R_bv * s.imu.dvel_b;
    }
    samples.push_back(s);
  };
  record(0.0, 0.0);

  // CVODE's own first-step estimate after a restart is ~1e-15 s here (the increments start at
  // zero with tight absolute tolerances), which costs ten growing steps per sample. A first step
  // of dt/64 is exact at rest and otherwise cut down by the error test, so accuracy is unchanged.
  double t = 0.0;
  auto restart = [&] {
    check(CVodeReInit(cv.mem, t, cv.y), "CVodeReInit");
    check(CVodeSetInitStep(cv.mem, dt / 64.0), "CVodeSetInitStep");
  };
  const std::vector<double>& breaks = profile.breakpoints();
  std::size_t bi = 0;
  constexpr double kTimeEps = 1e-9;  // [s], as in truth_profile.cpp
  for (long k = 1; k <= K; ++k) {
    const double tk = static_cast<double>(k) / rate;
    // Restart the increments; renormalising the quaternion here is a projection of ~1e-13.
    std::fill(y + kTheta, y + kNx, 0.0);
    const double qn = std::sqrt(y[kQ] * y[kQ] + y[kQ + 1] * y[kQ + 1] + y[kQ + 2] * y[kQ + 2] + y[kQ + 3] * y[kQ + 3]);
    for (int i = 0; i < 4; ++i) y[kQ + i] /= qn;
    restart();
    while (true) {
      while (bi < breaks.size() && breaks[bi] <= t + kTimeEps) ++bi;
      // A command breakpoint inside the interval is a stop too: the commands' higher derivatives
      // jump there, and a multistep method must not step across it.
      const bool at_break = bi < breaks.size() && breaks[bi] < tk - kTimeEps;
      const double tstop = at_break ? breaks[bi] : tk;
      check(CVodeSetStopTime(cv.mem, tstop), "CVodeSetStopTime");
      double tret = t;
      check(CVode(cv.mem, tstop, cv.y, &tret, CV_NORMAL), "CVode");
      t = tstop;
      if (!at_break) break;
      restart();
    }
    record(tk, static_cast<double>(k - 1) / rate);
  }
  return Trajectory(dt, std::move(samples), R_vb);
}

}  // namespace sim
