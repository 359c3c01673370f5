// Strapdown mechanization: stationary closure over one hour and attitude conventions.
#include <gtest/gtest.h>

#include <numbers>

#include "nav/attitude.hpp"
#include "nav/earth.hpp"
#include "nav/mechanization.hpp"

namespace {
constexpr double kDeg = std::numbers::pi / 180.0;

double horizontalErrorM(const nav::NavState& a, const nav::NavState& b) {
  return nav::earth::enuOffset(a.lat, a.lon, a.h, b.lat, b.lon, b.h).head<2>().norm();
}
}  // namespace

TEST(Attitude, EulerRoundTripAndForwardAxis) {
  const nav::EulerAngles e{5.0 * kDeg, -12.0 * kDeg, 250.0 * kDeg};
  const Eigen::Matrix3d R = nav::rotationLbFromEuler(e);
  const nav::EulerAngles back = nav::eulerFromRotationLb(R);
  EXPECT_NEAR(back.pitch, e.pitch, 1e-12);
  EXPECT_NEAR(back.roll, e.roll, 1e-12);
  EXPECT_NEAR(back.azimuth, e.azimuth, 1e-12);
  // Forward axis y_b in l points along the azimuth, raised by the pitch.
  const Eigen::Vector3d fwd = R.col(1);
  EXPECT_NEAR(fwd.x(), std::sin(e.azimuth) * std::cos(e.pitch), 1e-12);
  EXPECT_NEAR(fwd.y(), std::cos(e.azimuth) * std::cos(e.pitch), 1e-12);
  EXPECT_NEAR(fwd.z(), std::sin(e.pitch), 1e-12);
  // Positive roll lowers the right side.
  const Eigen::Matrix3d Rr = nav::rotationLbFromEuler({0.0, 10.0 * kDeg, 0.0});
  EXPECT_LT(Rr.col(0).z(), 0.0);
}

TEST(Attitude, RotationVectorQuaternionRoundTrip) {
  for (const Eigen::Vector3d& phi : {Eigen::Vector3d(1e-9, -2e-9, 3e-9), Eigen::Vector3d(0.3, -1.2, 2.0)}) {
    const Eigen::Vector3d back = nav::rotationVectorFromQuat(nav::quatFromRotationVector(phi));
    EXPECT_LT((back - phi).norm(), 1e-15 + 1e-12 * phi.norm());
  }
}

// Given a vehicle at rest at 30.09 deg latitude with an arbitrary attitude,
// when the mechanization integrates the exact increments (Earth rate and gravity reaction) for 1 h,
// then position stays within 1 mm and attitude within 1 microradian of the start.
TEST(Mechanization, StationaryClosureOneHour) {
  nav::NavState s0;
  s0.lat = 30.09 * kDeg;
  s0.lon = 31.37 * kDeg;
  s0.h = 101.4;
  s0.q_lb = nav::quatLbFromEuler({3.0 * kDeg, -2.0 * kDeg, 40.0 * kDeg});
  const Eigen::Matrix3d R_lb = s0.q_lb.toRotationMatrix();
  const Eigen::Vector3d omega_ib_b = R_lb.transpose() * nav::earth::omegaIeL(s0.lat);
  const Eigen::Vector3d f_ib_b = R_lb.transpose() * Eigen::Vector3d(0.0, 0.0, nav::earth::normalGravity(s0.lat, s0.h).g);
  const double dt = 0.02;
  nav::Strapdown mech;
  mech.reset(s0);
  double worst_pos = 0.0, worst_att = 0.0;
  const int n = static_cast<int>(3600.0 / dt);
  for (int k = 1; k <= n; ++k) {
    mech.update(nav::incrementFromRates(k * dt, dt, omega_ib_b, f_ib_b));
    const nav::NavState& s = mech.state();
    worst_pos = std::max(worst_pos, std::hypot(horizontalErrorM(s0, s), s.h - s0.h));
    worst_att = std::max(worst_att, nav::attitudeErrorL(s.q_lb, s0.q_lb).norm());
  }
  EXPECT_LT(worst_pos, 1e-3);
  EXPECT_LT(worst_att, 1e-6);
  EXPECT_LT(mech.state().v_l.norm(), 1e-6);
}
