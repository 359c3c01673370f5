// The covariance guard (nav/covariance_health.hpp) inside the filter: what it repairs, that it
// counts it, that nothing non-finite reaches the state, that a healthy filter never needs it, and
// that a day of free-inertial propagation stays a covariance.
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <cmath>
#include <limits>
#include <numbers>
#include <random>

#include "nav/nav.hpp"
#include "tests/nav/mpu_filter.hpp"

namespace {
using testnav::kDeg;
using testnav::mpuConfig;
using testnav::restState;
constexpr double kDt = 0.02;
using Mat15 = Eigen::Matrix<double, 15, 15>;

// Exact increments of an IMU at rest at s.
struct Rest {
  Eigen::Vector3d w_b, f_b;
  explicit Rest(const nav::NavState& s) {
    const Eigen::Matrix3d R_bl = s.q_lb.toRotationMatrix().transpose();
    w_b = R_bl * nav::earth::omegaIeL(s.lat);
    f_b = R_bl * Eigen::Vector3d(0, 0, nav::earth::normalGravity(s.lat, s.h).g);
  }
  nav::ImuIncrement at(long k) const { return nav::incrementFromRates(static_cast<double>(k) * kDt, kDt, w_b, f_b); }
};

nav::GpsFix fixAt(const nav::NavState& s, double north_m, double east_m) {
  const auto r = nav::earth::radii(s.lat);
  nav::GpsFix f;
  f.t = s.t;
  f.lat = s.lat + north_m / (r.M + s.h);
  f.lon = s.lon + east_m / ((r.N + s.h) * std::cos(s.lat));
  f.h = s.h;
  f.v_l.setZero();
  f.pos_std_enu = {2.0, 2.0, 4.0};
  f.vel_std_enu = {0.1, 0.1, 0.1};
  return f;
}

// P is a covariance in the guard's sense: symmetric, finite, and its correlation matrix has a
// Cholesky factor whose smallest squared pivot is at least the guard's trip level.
template <int N>
bool isCovariance(const Eigen::Matrix<double, N, N>& P) {
  if (!P.allFinite() || !(P.array() == P.transpose().array()).all() || (P.diagonal().array() <= 0.0).any()) return false;
  const Eigen::Matrix<double, N, 1> isd = P.diagonal().cwiseSqrt().cwiseInverse();
  const Eigen::Matrix<double, N, N> C = isd.asDiagonal() * P * isd.asDiagonal();
  const Eigen::LLT<Eigen::Matrix<double, N, N>> llt(C);
  return llt.info() == Eigen::Success &&
         llt.matrixLLT().diagonal().cwiseAbs2().minCoeff() >= nav::CovarianceGuard<N>::kMinPivot;
}

// A filter that has run 20 s at rest with a fix each second.
nav::Ekf15 warmFilter(const nav::FilterConfig& cfg, long& k) {
  const nav::NavState s0 = restState();
  const Rest rest(s0);
  nav::Ekf15 ekf;
  EXPECT_EQ(ekf.initialise(cfg, s0, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()), nav::Status::kOk);
  for (k = 1; k <= 1000; ++k) {
    ekf.predict(rest.at(k));
    if (k % 50 == 0) {
      EXPECT_TRUE(ekf.updateGps(testnav::validNow(fixAt(s0, 0.5, -0.3), ekf)).accepted);
    }
  }
  return ekf;
}

}  // namespace

// Given a healthy filter at rest with fixes and a filter propagating without them for ten minutes,
// when the guard checks every step, then it never repairs anything (so it changes no result of a
// working filter), yet it has run its full check.
TEST(CovarianceHealth, AHealthyFilterNeedsNoRepair) {
  for (const int decimation : {1, 10}) {
    nav::FilterConfig cfg = mpuConfig();
    cfg.covariance_decimation = decimation;
    const nav::NavState s0 = restState();
    const Rest rest(s0);
    nav::Ekf15 aided, free;
    ASSERT_EQ(aided.initialise(cfg, s0, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()), nav::Status::kOk);
    ASSERT_EQ(free.initialise(cfg, s0, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()), nav::Status::kOk);
    std::mt19937 gen(3);
    std::normal_distribution<double> nd;
    for (long k = 1; k <= 30000; ++k) {
      aided.predict(rest.at(k));
      free.predict(rest.at(k));
      if (k % 50 == 0) aided.updateGps(testnav::validNow(fixAt(s0, 2.0 * nd(gen), 2.0 * nd(gen)), aided));
    }
    for (const nav::Ekf15* f : {&aided, &free}) {
      EXPECT_EQ(f->covarianceHealth().repairs(), 0u) << "decimation " << decimation;
      EXPECT_GT(f->covarianceHealth().full_checks, 10u);
      EXPECT_TRUE(std::isnan(f->covarianceHealth().last_repair_t));
      EXPECT_TRUE(isCovariance<15>(f->covariance()));
    }
  }
}

// Given a running filter, when a NaN is put into one off-diagonal entry of P, a variance is made
// negative, a variance is made 1e40 or P is made indefinite (two states correlated beyond 1), then
// the guard repairs it at the next step (NaN, negative, huge: at once; indefinite: at the next
// full check), counts it under its kind with the time, and P is a covariance again; the next fix
// is accepted and every state stays finite.
TEST(CovarianceHealth, InjectedFaultsAreRepairedAndCounted) {
  enum Fault { kNaN, kNegative, kHuge, kIndefinite };
  for (const Fault fault : {kNaN, kNegative, kHuge, kIndefinite}) {
    SCOPED_TRACE(testing::Message() << "fault " << fault);
    const nav::FilterConfig cfg = mpuConfig();
    long k = 0;
    nav::Ekf15 ekf = warmFilter(cfg, k);
    ASSERT_EQ(ekf.covarianceHealth().repairs(), 0u);
    Mat15 P = ekf.covariance();
    switch (fault) {
      case kNaN: P(3, 10) = P(10, 3) = std::numeric_limits<double>::quiet_NaN(); break;
      case kNegative: P(4, 4) = -P(4, 4); break;
      case kHuge: P(2, 2) = 1e40; break;
      case kIndefinite: {
        const double c = 1.5 * std::sqrt(P(6, 6) * P(7, 7));
        P(6, 7) = P(7, 6) = c;
        break;
      }
    }
    ekf.setCovarianceUnchecked(P);
    const nav::Ekf15::Matrix P_before = P;
    const Rest rest(restState());
    const double t_fault = static_cast<double>(k) * kDt;
    // One propagation step (decimation 1), or up to a full-check interval for the indefinite one.
    const int steps = fault == kIndefinite ? cfg.covariance_full_check_interval : 1;
    for (int i = 0; i < steps; ++i) ASSERT_EQ(ekf.predict(rest.at(k++)), nav::Status::kOk);
    const nav::CovarianceHealth& h = ekf.covarianceHealth();
    // One repair of the fault's kind. The huge height variance also drives the states it feeds
    // (vertical velocity through F(vU, h) = 2 g / R, ...) past their ceilings within the step, and
    // what is left beside 1e40 is positive definite only to round-off: clamps and an eigenvalue
    // floor, nothing restored.
    if (fault == kHuge) {
      EXPECT_EQ(h.restored_non_finite + h.restored_negative + h.symmetrised, 0u);
    } else {
      EXPECT_EQ(h.repairs(), 1u);
    }
    switch (fault) {
      case kNaN: EXPECT_EQ(h.restored_non_finite, 1u); break;
      case kNegative: EXPECT_EQ(h.restored_negative, 1u); break;
      case kHuge:
        EXPECT_GE(h.clamped_to_ceiling, 1u);
        EXPECT_NEAR(std::sqrt(ekf.covariance()(2, 2)), cfg.covariance_ceilings.pos_sigma_m, 1e-6);
        break;
      case kIndefinite: EXPECT_EQ(h.eigenvalue_floored, 1u); break;
    }
    EXPECT_GE(h.last_repair_t, t_fault);
    EXPECT_LE(h.last_repair_t, static_cast<double>(k) * kDt + 1e-9);
    EXPECT_TRUE(isCovariance<15>(ekf.covariance()));
    EXPECT_NE(ekf.covariance(), P_before);
    // The next fix: accepted (a huge height variance only makes it more welcome), states finite.
    for (; k % 50 != 0; ++k) ASSERT_EQ(ekf.predict(rest.at(k)), nav::Status::kOk);
    const nav::GpsUpdateReport rep = ekf.updateGps(testnav::validNow(fixAt(restState(), 0.5, -0.3), ekf));
    EXPECT_TRUE(rep.accepted) << nav::toString(rep.status);
    EXPECT_TRUE(std::isfinite(ekf.state().lat) && std::isfinite(ekf.state().h) && ekf.state().v_l.allFinite() &&
                ekf.gyroDrift().allFinite() && ekf.accelBias().allFinite());
    EXPECT_TRUE(isCovariance<15>(ekf.covariance()));
  }
}

// Given a NaN put into P just before a fix (no propagation in between), when the fix is applied,
// then the guard restores P before the update uses it: the update is accepted and nothing
// non-finite reaches the state.
TEST(CovarianceHealth, ANaNBeforeAnUpdateNeverReachesTheState) {
  long k = 0;
  nav::Ekf15 ekf = warmFilter(mpuConfig(), k);
  Mat15 P = ekf.covariance();
  P(13, 13) = std::numeric_limits<double>::quiet_NaN();
  ekf.setCovarianceUnchecked(P);
  const nav::GpsUpdateReport rep = ekf.updateGps(testnav::validNow(fixAt(restState(), 1.0, 1.0), ekf));
  EXPECT_TRUE(rep.accepted);
  EXPECT_EQ(ekf.covarianceHealth().restored_non_finite, 1u);
  EXPECT_TRUE(ekf.accelBias().allFinite() && std::isfinite(ekf.state().lat));
  EXPECT_TRUE(isCovariance<15>(ekf.covariance()));
}

// Given ekf15 at rest from exact increments with the MPU-6050 noise model, when it propagates
// for 24 hours without a single fix (decimation 10, as the harness runs it), then at every hour
// P is a covariance (symmetric, finite, positive definite to the guard's pivot level) and every
// sigma is within its ceiling.
// Without the guard (measured on this filter): the vertical channel (time constant
// sqrt(R / 2 g) = 570 s) grows the height variance by e^(2 t / 570 s) and through Coriolis and the
// transport-rate terms carries every navigation state with it; by 4 h the correlation matrix is a
// single mode to round-off and its smallest eigenvalue -7e-15 (Cholesky fails), and the position
// sigma reaches 3e25 m by 24 h. With it the states that reach their ceilings are decorrelated there.
TEST(CovarianceHealth, TwentyFourHoursFreeInertialStaysACovariance) {
  nav::FilterConfig cfg = mpuConfig();
  cfg.covariance_decimation = 10;
  const nav::NavState s0 = restState();
  const Rest rest(s0);
  nav::Ekf15 ekf;
  ASSERT_EQ(ekf.initialise(cfg, s0, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()), nav::Status::kOk);
  const long per_hour = std::lround(3600.0 / kDt);
  const auto r = nav::earth::radii(s0.lat);
  for (long k = 1; k <= 24 * per_hour; ++k) {
    ASSERT_EQ(ekf.predict(rest.at(k)), nav::Status::kOk);
    if (k % per_hour != 0) continue;
    const Mat15& P = ekf.covariance();
    ASSERT_TRUE(isCovariance<15>(P)) << "hour " << k / per_hour;
    const double sigma_n = std::sqrt(P(0, 0)) * (r.M + s0.h), sigma_u = std::sqrt(P(2, 2));
    EXPECT_LE(sigma_n, cfg.covariance_ceilings.pos_sigma_m * (1.0 + 1e-9)) << "hour " << k / per_hour;
    EXPECT_LE(sigma_u, cfg.covariance_ceilings.pos_sigma_m * (1.0 + 1e-9)) << "hour " << k / per_hour;
    EXPECT_LE(std::sqrt(P(6, 6)), cfg.covariance_ceilings.att_sigma_rad * (1.0 + 1e-9));
  }
  const nav::CovarianceHealth& h = ekf.covarianceHealth();
  std::printf("24 h free inertial: %llu ceiling clamps, %llu eigenvalue floors, %llu restores, %llu full checks\n",
              static_cast<unsigned long long>(h.clamped_to_ceiling), static_cast<unsigned long long>(h.eigenvalue_floored),
              static_cast<unsigned long long>(h.restored_non_finite + h.restored_negative),
              static_cast<unsigned long long>(h.full_checks));
  EXPECT_EQ(h.restored_non_finite + h.restored_negative, 0u);
  EXPECT_GT(h.clamped_to_ceiling, 0u);
}
