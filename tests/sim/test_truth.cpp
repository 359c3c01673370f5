// Tests of the truth generator (sim/truth.cpp): route geometry, the increments at rest, the
// increments against an independent quadrature of the commanded kinematics, the integrated
// attitude against the analytic one, segment validation, and the closure gate: the flight code's
// strapdown mechanization fed the exact increments must reproduce the truth.
#include <gtest/gtest.h>

#include <algorithm>
#include <boost/math/quadrature/gauss.hpp>
#include <chrono>
#include <cmath>
#include <iostream>
#include <numbers>
#include <stdexcept>
#include <string>

#include "nav/attitude.hpp"
#include "nav/earth.hpp"
#include "nav/mechanization.hpp"
#include "sim/truth.hpp"
#include "sim/truth_profile.hpp"
#include "sim/vehicle_motion.hpp"

namespace {

using sim::Segment;
constexpr double kDeg = std::numbers::pi / 180.0;
// Requirements of the truth generator (issue 3): each interval's increments exact to 1e-10 rad,
// m/s; the integrated attitude equal to the analytic R_lb(A, p) to 1e-9 rad. The velocity is the
// running sum of such increments, so over the ~30 000 intervals of a drive it may drift by up to
// 30 000 * 1e-10 = 3e-6 m/s from the commanded one.
constexpr double kIncTol = 1e-10;  // [rad], [m/s]
constexpr double kAttTol = 1e-9;   // [rad]
constexpr double kVelTol = 3e-6;   // [m/s]

// Segment builders; yaml_line is set by addSegments to the segment's position + 10, so error
// messages can be matched to a line.
Segment accelerate(double speed, double accel, double jerk_time = 1.0) {
  Segment s;
  s.kind = Segment::Kind::Accelerate;
  s.speed = speed;
  s.accel = accel;
  s.jerk_time = jerk_time;
  return s;
}
Segment brake(double accel, double jerk_time = 1.0) {
  Segment s;
  s.kind = Segment::Kind::Brake;
  s.accel = accel;
  s.jerk_time = jerk_time;
  return s;
}
Segment cruise(double duration) {
  Segment s;
  s.kind = Segment::Kind::Cruise;
  s.duration = duration;
  return s;
}
Segment wait(double duration) {
  Segment s;
  s.kind = Segment::Kind::Wait;
  s.duration = duration;
  return s;
}
Segment turnRate(double angle, double rate, double jerk_time = 1.0) {
  Segment s;
  s.kind = Segment::Kind::Turn;
  s.turn_angle = angle;
  s.turn_rate = rate;
  s.jerk_time = jerk_time;
  return s;
}
Segment turnRadius(double angle, double radius, double jerk_time = 1.0) {
  Segment s;
  s.kind = Segment::Kind::Turn;
  s.turn_angle = angle;
  s.turn_radius = radius;
  s.jerk_time = jerk_time;
  return s;
}
Segment climb(double grade, double duration, double jerk_time = 2.0) {
  Segment s;
  s.kind = Segment::Kind::Climb;
  s.grade = grade;
  s.duration = duration;
  s.jerk_time = jerk_time;
  return s;
}

sim::Scenario makeScenario(std::vector<Segment> segments, double alignment, double azimuth = 0.0) {
  sim::Scenario sc;
  sc.name = "test";
  sc.source_path = "tests/virtual_scenario.yaml";
  sc.alignment_duration = alignment;
  sc.start.azimuth = azimuth;
  sc.imu.rate_hz = 50.0;
  for (std::size_t i = 0; i < segments.size(); ++i) segments[i].yaml_line = static_cast<int>(i) + 10;
  sc.segments = std::move(segments);
  return sc;
}

// The closure drive: about ten minutes of driving after a 30 s alignment, with right and left
// turns at a rate and at a radius (a 90 deg turn at a radius and a U-turn), climbs and descents,
// speed changes both ways, and stops.
sim::Scenario closureDrive() {
  return makeScenario(
      {
          accelerate(15.0, 1.5), cruise(30.0), turnRadius(90.0 * kDeg, 60.0), cruise(20.0),
          climb(0.06, 40.0), cruise(20.0), climb(-0.08, 40.0, 3.0), turnRate(-90.0 * kDeg, 15.0 * kDeg),
          accelerate(20.0, 1.0), cruise(60.0), brake(2.0), wait(20.0),
          accelerate(8.0, 1.0), turnRadius(180.0 * kDeg, 15.0), cruise(30.0), turnRate(-45.0 * kDeg, 10.0 * kDeg, 0.5),
          accelerate(25.0, 1.2, 2.0), cruise(90.0), climb(0.04, 60.0), turnRadius(30.0 * kDeg, 300.0),
          accelerate(12.0, 1.5), turnRadius(-120.0 * kDeg, 40.0), climb(-0.05, 30.0), cruise(40.0),
          brake(1.5), wait(30.0), accelerate(10.0, 1.0), cruise(35.0), brake(1.0),
      },
      30.0, 20.0 * kDeg);
}

struct ClosureErrors {
  double horiz = 0.0, vel = 0.0, att = 0.0, pos3d = 0.0;
};

// Runs nav::Strapdown over the truth's exact increments; maximum errors over the whole run.
ClosureErrors runClosure(const sim::Trajectory& truth) {
  nav::Strapdown sd;
  sd.reset(truth[0].state);
  ClosureErrors e;
  for (std::size_t k = 1; k < truth.size(); ++k) {
    sd.update(truth[k].imu);
    const nav::NavState& a = sd.state();
    const nav::NavState& b = truth[k].state;
    const Eigen::Vector3d d = nav::earth::enuOffset(b.lat, b.lon, b.h, a.lat, a.lon, a.h);
    e.horiz = std::max(e.horiz, d.head<2>().norm());
    e.pos3d = std::max(e.pos3d, d.norm());
    e.vel = std::max(e.vel, (a.v_l - b.v_l).norm());
    e.att = std::max(e.att, nav::attitudeErrorL(a.q_lb, b.q_lb).norm());
  }
  return e;
}

std::size_t sampleAt(const sim::Trajectory& tr, double t) {
  return static_cast<std::size_t>(std::llround(t / tr.dt()));
}

// --- At rest ---------------------------------------------------------------------------------

TEST(TruthAtRest, GivenAStandingCarWhenIntegratedThenIncrementsAreEarthRateAndGravityReaction) {
  // Given a car standing at 45 deg latitude, 500 m height, heading 30 deg, for 20 s.
  sim::Scenario sc = makeScenario({}, 20.0, 30.0 * kDeg);
  sc.start.lat = 45.0 * kDeg;
  sc.start.h = 500.0;
  // When the truth is generated.
  const sim::Trajectory tr = sim::generateTruth(sc);
  // Then every sample holds the analytic Earth rate and the reaction to normal gravity.
  ASSERT_EQ(tr.size(), 20u * 50u + 1u);
  const Eigen::Matrix3d R_bl = nav::rotationLbFromEuler({0.0, 0.0, 30.0 * kDeg}).transpose();
  const Eigen::Vector3d w_b = R_bl * nav::earth::omegaIeL(sc.start.lat);
  const Eigen::Vector3d f_b = R_bl * Eigen::Vector3d(0.0, 0.0, nav::earth::normalGravity(sc.start.lat, sc.start.h).g);
  EXPECT_EQ(tr[0].imu.dtheta_b.norm(), 0.0);
  EXPECT_EQ(tr[0].imu.dvel_b.norm(), 0.0);
  double max_dth = 0.0, max_dv = 0.0, max_pos = 0.0;
  for (std::size_t k = 1; k < tr.size(); ++k) {
    const sim::TruthSample& s = tr[k];
    EXPECT_NEAR(s.state.t, static_cast<double>(k) / 50.0, 1e-12);
    max_dth = std::max(max_dth, (s.imu.dtheta_b - w_b * s.imu.dt).cwiseAbs().maxCoeff());
    max_dv = std::max(max_dv, (s.imu.dvel_b - f_b * s.imu.dt).cwiseAbs().maxCoeff());
    max_pos = std::max(max_pos, nav::earth::enuOffset(sc.start.lat, sc.start.lon, sc.start.h, s.state.lat,
                                                      s.state.lon, s.state.h).norm());
    // The instantaneous values, to the increment requirement spread over one interval.
    EXPECT_LT((s.omega_ib_b - w_b).norm(), kIncTol / s.imu.dt);
    EXPECT_LT((s.f_ib_b - f_b).norm(), kIncTol / s.imu.dt);
  }
  EXPECT_LT(max_dth, kIncTol);
  EXPECT_LT(max_dv, kIncTol);
  // A standing car does not move: anything is numerical drift, kept three orders below the 1 mm gate.
  EXPECT_LT(max_pos, 1e-6);
}

TEST(TruthAtRest, GivenOneHourAtRestWhenStrapdownIsFedExactIncrementsThenItStaysWithinOneMillimetre) {
  // Given one hour standing still at the paper's start point.
  const sim::Scenario sc = makeScenario({}, 3600.0, 75.0 * kDeg);
  const sim::Trajectory tr = sim::generateTruth(sc);
  ASSERT_EQ(tr.size(), 3600u * 50u + 1u);
  // When the strapdown mechanization runs on the exact increments.
  const ClosureErrors e = runClosure(tr);
  std::cout << "[ rest 1 h  ] max position error " << e.pos3d << " m, velocity " << e.vel << " m/s, attitude "
            << e.att / kDeg << " deg\n";
  // Then it stays within the 1 mm gate.
  EXPECT_LT(e.pos3d, 1e-3);
}

// --- Route geometry --------------------------------------------------------------------------

TEST(TruthRoute, GivenAStraightCruiseNorthWhenIntegratedThenItMovesSpeedTimesDurationNorth) {
  // Given: accelerate to 10 m/s, cruise north for 30 s, stop.
  const sim::Scenario sc = makeScenario({accelerate(10.0, 1.0), cruise(30.0), brake(1.0)}, 2.0, 0.0);
  const sim::detail::MotionProfile profile(sc);
  const sim::detail::MotionProfile::Span cruise_span = profile.segmentSpans()[1];
  // The accelerate segment lasts dv/a + jerk_time.
  EXPECT_NEAR(cruise_span.t0, 2.0 + 10.0 + 1.0, 1e-12);
  // When the truth is generated.
  const sim::Trajectory tr = sim::generateTruth(sc);
  const nav::NavState& a = tr[sampleAt(tr, cruise_span.t0)].state;
  const nav::NavState& b = tr[sampleAt(tr, cruise_span.t1)].state;
  // Then the cruise moved 10 m/s * 30 s north within 1 mm, with no east or height change.
  const Eigen::Vector3d d = nav::earth::enuOffset(a.lat, a.lon, a.h, b.lat, b.lon, b.h);
  EXPECT_NEAR(d.y(), 300.0, 1e-3);
  EXPECT_NEAR(d.x(), 0.0, 1e-3);
  EXPECT_NEAR(b.h - a.h, 0.0, 1e-3);
  EXPECT_NEAR(b.v_l.y(), 10.0, kVelTol);
  // And the car ends at rest.
  EXPECT_LT(tr[tr.size() - 1].state.v_l.norm(), kVelTol);
}

TEST(TruthRoute, GivenANinetyDegreeRightTurnAtARadiusWhenIntegratedThenItEndsHeadingEastOnThatCircle) {
  // Given: heading north at 10 m/s, turn right by 90 deg at a 50 m radius, cruise.
  const double radius = 50.0, speed = 10.0, jerk = 1.0;
  const sim::Scenario sc = makeScenario({accelerate(speed, 2.0), turnRadius(90.0 * kDeg, radius, jerk), cruise(5.0)}, 1.0);
  const sim::detail::MotionProfile profile(sc);
  const sim::detail::MotionProfile::Span turn = profile.segmentSpans()[1];
  // A turn lasts |angle| / rate + jerk_time, with rate = speed / radius.
  EXPECT_NEAR(turn.t1 - turn.t0, (90.0 * kDeg) / (speed / radius) + jerk, 1e-9);
  // When the truth is generated.
  const sim::Trajectory tr = sim::generateTruth(sc);
  // Then the azimuth after the turn is +90 deg, to the 1e-9 rad attitude requirement.
  const nav::EulerAngles e = nav::eulerFromRotationLb(tr[tr.size() - 1].state.q_lb.toRotationMatrix());
  EXPECT_NEAR(e.azimuth, 90.0 * kDeg, kAttTol);
  EXPECT_NEAR(e.pitch, 0.0, kAttTol);
  EXPECT_NEAR(e.roll, 0.0, kAttTol);
  EXPECT_NEAR(tr[tr.size() - 1].state.v_l.x(), speed, kVelTol);
  // And while the yaw rate holds, the path is a circle of the given radius: circumradius of
  // three positions. Meridian convergence makes the azimuth rate differ from the geodesic
  // curvature by about sin(lat) * lon' / A' ~ 1e-5 relative, hence a 1e-4 relative tolerance.
  const double th0 = turn.t0 + jerk + 0.5, th1 = turn.t1 - jerk - 0.5;
  const nav::NavState& p0 = tr[sampleAt(tr, th0)].state;
  const nav::NavState& p1 = tr[sampleAt(tr, 0.5 * (th0 + th1))].state;
  const nav::NavState& p2 = tr[sampleAt(tr, th1)].state;
  const Eigen::Vector3d a = Eigen::Vector3d::Zero();
  const Eigen::Vector3d b = nav::earth::enuOffset(p0.lat, p0.lon, p0.h, p1.lat, p1.lon, p1.h);
  const Eigen::Vector3d c = nav::earth::enuOffset(p0.lat, p0.lon, p0.h, p2.lat, p2.lon, p2.h);
  const double la = (b - a).norm(), lb = (c - b).norm(), lc = (c - a).norm();
  const double circumradius = la * lb * lc / (2.0 * (b - a).cross(c - a).norm());
  EXPECT_NEAR(circumradius, radius, 1e-4 * radius);
}

TEST(TruthRoute, GivenLeftTurnsAtARateWhenIntegratedThenHeadingChangesByTheAngleAndTurnLastsAngleOverRate) {
  // Given: heading 45 deg, turn left by 90 deg at 10 deg/s, then a left U-turn at 20 deg/s.
  const double jerk = 1.5;
  const sim::Scenario sc = makeScenario(
      {accelerate(12.0, 2.0), turnRate(-90.0 * kDeg, 10.0 * kDeg, jerk), cruise(3.0), turnRate(-180.0 * kDeg, 20.0 * kDeg, jerk), cruise(3.0)},
      1.0, 45.0 * kDeg);
  const sim::detail::MotionProfile profile(sc);
  const auto& spans = profile.segmentSpans();
  EXPECT_NEAR(spans[1].t1 - spans[1].t0, 90.0 / 10.0 + jerk, 1e-9);
  EXPECT_NEAR(spans[3].t1 - spans[3].t0, 180.0 / 20.0 + jerk, 1e-9);
  // When the truth is generated.
  const sim::Trajectory tr = sim::generateTruth(sc);
  auto azimuthAt = [&](double t) {
    return nav::eulerFromRotationLb(tr[sampleAt(tr, t)].state.q_lb.toRotationMatrix()).azimuth;
  };
  // Then the heading is 315 deg after the first turn and 135 deg after the U-turn.
  EXPECT_NEAR(nav::wrapPi(azimuthAt(spans[2].t0) - 315.0 * kDeg), 0.0, kAttTol);
  EXPECT_NEAR(nav::wrapPi(azimuthAt(spans[4].t1) - 135.0 * kDeg), 0.0, kAttTol);
  // And the velocity points along the heading (no sideslip).
  const Eigen::Vector3d v = tr[tr.size() - 1].state.v_l;
  const Eigen::Vector2d across(std::cos(135.0 * kDeg), -std::sin(135.0 * kDeg));
  EXPECT_LT(std::abs(across.dot(v.head<2>())), kVelTol);
  EXPECT_NEAR(v.head<2>().norm(), 12.0, kVelTol);
}

TEST(TruthRoute, GivenAClimbWhenIntegratedThenPitchHoldsTheGradeAngleAndReturnsToLevel) {
  // Given a 10 % climb for 30 s at 10 m/s.
  const sim::Scenario sc = makeScenario({accelerate(10.0, 2.0), climb(0.10, 30.0, 2.0), cruise(2.0)}, 1.0);
  const sim::detail::MotionProfile profile(sc);
  const auto& spans = profile.segmentSpans();
  // When the truth is generated.
  const sim::Trajectory tr = sim::generateTruth(sc);
  // Then mid-climb the pitch is atan(grade) and the velocity rises at the grade.
  const nav::NavState& mid = tr[sampleAt(tr, 0.5 * (spans[1].t0 + spans[1].t1))].state;
  EXPECT_NEAR(nav::eulerFromRotationLb(mid.q_lb.toRotationMatrix()).pitch, std::atan(0.10), kAttTol);
  EXPECT_NEAR(mid.v_l.z() / mid.v_l.head<2>().norm(), 0.10, kVelTol / 10.0);
  // And after the segment the road is level again.
  const nav::NavState& end = tr[sampleAt(tr, spans[1].t1)].state;
  EXPECT_NEAR(nav::eulerFromRotationLb(end.q_lb.toRotationMatrix()).pitch, 0.0, kAttTol);
  EXPECT_NEAR(end.v_l.z(), 0.0, kVelTol);
}

// --- The 10-minute drive ----------------------------------------------------------------------

class TruthDrive : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    scenario_ = new sim::Scenario(closureDrive());
    const auto t0 = std::chrono::steady_clock::now();
    truth_ = new sim::Trajectory(sim::generateTruth(*scenario_));
    const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::cout << "[ truth     ] " << truth_->size() << " samples (" << truth_->duration()
              << " s at 50 Hz) generated in " << secs << " s\n";
  }
  static void TearDownTestSuite() {
    delete truth_;
    delete scenario_;
  }
  static sim::Scenario* scenario_;
  static sim::Trajectory* truth_;
};
sim::Scenario* TruthDrive::scenario_ = nullptr;
sim::Trajectory* TruthDrive::truth_ = nullptr;

TEST_F(TruthDrive, GivenTheDriveThenItLastsTenMinutesAfterAlignment) {
  EXPECT_GE(truth_->duration() - scenario_->alignment_duration, 600.0);
  EXPECT_DOUBLE_EQ(truth_->dt(), 0.02);
}

TEST_F(TruthDrive, GivenTheDriveWhenComparedWithTheAnalyticKinematicsThenAttitudeAgreesTo1e9Rad) {
  const sim::detail::MotionProfile profile(*scenario_);
  double max_att = 0.0, max_vel = 0.0;
  for (std::size_t k = 0; k < truth_->size(); ++k) {
    const sim::TruthSample& s = (*truth_)[k];
    const sim::detail::Kinematics kin = profile.at(s.state.t);
    const Eigen::Quaterniond q = nav::quatLbFromEuler({kin.pitch, 0.0, kin.azimuth});
    max_att = std::max(max_att, nav::attitudeErrorL(s.state.q_lb, q).norm());
    max_vel = std::max(max_vel, (s.state.v_l - kin.velocityL()).norm());
  }
  std::cout << "[ analytic  ] max |q_lb - R_lb(A, p)| " << max_att << " rad, max |v_l - s u(A, p)| " << max_vel
            << " m/s\n";
  EXPECT_LT(max_att, kAttTol);
  EXPECT_LT(max_vel, kVelTol);
}

TEST_F(TruthDrive, GivenTheDriveWhenIncrementsAreRecomputedByQuadratureThenTheyAgreeTo1e10) {
  // Independent check of every interval's increments: Gauss-Legendre quadrature of the rate and
  // specific force built from the analytic kinematics (attitude R_lb(A, p), velocity s u(A, p)),
  // split at the command breakpoints. Position enters only the Earth-rate, transport-rate and
  // gravity terms; it is interpolated linearly between samples, which is accurate to ~1e-4 m
  // and so to ~1e-14 in the increments.
  const sim::detail::MotionProfile profile(*scenario_);
  const std::vector<double>& breaks = profile.breakpoints();
  double max_dth = 0.0, max_dv = 0.0;
  std::size_t worst_k = 0;
  using Quad = boost::math::quadrature::gauss<double, 10>;
  for (std::size_t k = 1; k < truth_->size(); ++k) {
    const nav::NavState& s0 = (*truth_)[k - 1].state;
    const nav::NavState& s1 = (*truth_)[k].state;
    auto rates = [&](double t) {
      const double u = (t - s0.t) / (s1.t - s0.t);
      const double lat = s0.lat + u * (s1.lat - s0.lat), h = s0.h + u * (s1.h - s0.h);
      const sim::detail::Kinematics kin = profile.at(t);
      const Eigen::Matrix3d R_bl = nav::rotationLbFromEuler({kin.pitch, 0.0, kin.azimuth}).transpose();
      const Eigen::Vector3d v = kin.velocityL();
      const Eigen::Vector3d w_ie = nav::earth::omegaIeL(lat);
      const Eigen::Vector3d w_el = nav::earth::omegaElL(lat, h, nav::earth::radii(lat), v);
      const Eigen::Vector3d g(0.0, 0.0, -nav::earth::normalGravity(lat, h).g);
      Eigen::Matrix<double, 6, 1> out;
      out << kin.omegaLbB() + R_bl * (w_ie + w_el), R_bl * (kin.accelerationL() + (2.0 * w_ie + w_el).cross(v) - g);
      return out;
    };
    std::vector<double> cuts = {s0.t};
    for (double b : breaks)
      if (b > s0.t && b < s1.t) cuts.push_back(b);
    cuts.push_back(s1.t);
    Eigen::Matrix<double, 6, 1> integral = Eigen::Matrix<double, 6, 1>::Zero();
    for (std::size_t c = 0; c + 1 < cuts.size(); ++c)
      for (int i = 0; i < 6; ++i)
        integral[i] += Quad::integrate([&](double t) { return rates(t)[i]; }, cuts[c], cuts[c + 1]);
    const double e_th = (integral.head<3>() - (*truth_)[k].imu.dtheta_b).cwiseAbs().maxCoeff();
    const double e_v = (integral.tail<3>() - (*truth_)[k].imu.dvel_b).cwiseAbs().maxCoeff();
    if (e_v > max_dv) worst_k = k;
    max_dth = std::max(max_dth, e_th);
    max_dv = std::max(max_dv, e_v);
  }
  std::cout << "[ quadrature] max increment difference " << max_dth << " rad, " << max_dv << " m/s (worst at t = "
            << (*truth_)[worst_k].state.t << " s)\n";
  EXPECT_LT(max_dth, kIncTol);
  EXPECT_LT(max_dv, kIncTol);
}

TEST_F(TruthDrive, GivenTheDriveWhenStrapdownIsFedExactIncrementsThenItReproducesTheTruth) {
  // When the flight code's mechanization starts from the truth at sample 0 and runs on the
  // truth's exact increments.
  const ClosureErrors e = runClosure(*truth_);
  std::cout << "[ closure   ] max horizontal " << e.horiz << " m, velocity " << e.vel << " m/s, attitude "
            << e.att / kDeg << " deg\n";
  // Then it stays within the closure gate of the issue.
  EXPECT_LT(e.horiz, 0.05);
  EXPECT_LT(e.vel, 0.005);
  EXPECT_LT(e.att, 0.01 * kDeg);
}

// --- A car that slips, bounces and carries its IMU misaligned (sim/scenario.hpp, VehicleConfig) --

TEST(TruthVehicle, GivenCorneringSlipAndAMountingError_ThenTheCarSlidesOutOfTurnsAndTheIncrementsStillCloseOnTheTruth) {
  // Given the closure drive in a car with 3 deg of slip per g whose IMU is turned 1, 2, 3 deg.
  sim::Scenario sc = closureDrive();
  sc.vehicle.slip_per_lateral_accel = 3.0 * kDeg / 9.80665;
  sc.vehicle.mounting_error_rpy = Eigen::Vector3d(1.0, 2.0, 3.0) * kDeg;
  // When its truth is integrated.
  const sim::Trajectory truth = sim::generateTruth(sc);
  const sim::detail::MotionProfile profile(sc);
  // Then the vehicle-frame velocity is the commanded speed forward and -K s^2 A' sideways (to
  // 1e-6 m/s), nothing vertical, and the IMU's attitude is the car's turned by R_vb.
  double largest_slip = 0.0;
  for (std::size_t k = 0; k < truth.size(); k += 25) {
    const sim::detail::Kinematics kin = profile.at(truth[k].state.t);
    const Eigen::Vector3d v_v = truth.velocityVehicle(k);
    const double slip = -sc.vehicle.slip_per_lateral_accel * kin.speed * kin.speed * kin.azimuth_rate;
    largest_slip = std::max(largest_slip, std::abs(slip));
    EXPECT_NEAR(v_v.x(), slip, 1e-6) << "t = " << truth[k].state.t;
    EXPECT_NEAR(v_v.y(), kin.speed, 1e-6);
    EXPECT_NEAR(v_v.z(), 0.0, 1e-6);
  }
  EXPECT_GT(largest_slip, 0.05);  // the drive's tightest turns slide by centimetres a second
  // And the mechanization on its increments reproduces it within the closure gate.
  const ClosureErrors e = runClosure(truth);
  EXPECT_LT(e.horiz, 0.05);
  EXPECT_LT(e.vel, 0.005);
  EXPECT_LT(e.att, 0.01 * kDeg);
}

TEST(TruthVehicle, GivenRandomSlipAndRoughness_ThenEachTrialHasItsOwnAndItsIncrementsCloseOnItsTruth) {
  // Given the closure drive with 0.05 m/s of random slip (1 s) and of roughness (0.2 s).
  sim::Scenario sc = closureDrive();
  sc.vehicle.slip_noise_sigma = 0.05;
  sc.vehicle.slip_noise_tau = 1.0;
  sc.vehicle.roughness_sigma = 0.05;
  sc.vehicle.roughness_tau = 0.2;
  const sim::Trajectory shared = sim::generateTruth(sc);
  // When trials 0 to 9 are drawn (and trial 3 twice).
  double sum_lat = 0.0, sum_up = 0.0;
  long n = 0;
  std::vector<sim::Trajectory> trials;
  for (std::uint32_t k = 0; k < 10; ++k) trials.push_back(sim::vehicleTruthOfTrial(shared, sc.vehicle, 7, k));
  const sim::Trajectory again = sim::vehicleTruthOfTrial(shared, sc.vehicle, 7, 3);
  // Then each trial's increments mechanize to its own truth within a tenth of what the MPU-6050's
  // white accelerometer noise alone (VRW 400 ug/sqrt(Hz) = 3.9e-3 m/s/sqrt(s)) does over the drive
  // (T, about 1000 s): velocity 0.1 VRW sqrt(T) = 12 mm/s, position 0.1 VRW T^1.5 / sqrt(3) = 7 m. The
  // perturbation is not exact to the shared truth's 1e-6 m/s: measured 0.7-1.1 mm/s and 0.14-0.44 m
  // (3 mm/s and 0.9 m with tau 10 s), a second-order term not found (README, NHC); without its
  // rotating-frame term the velocity is 0.1-0.17 m/s off, so the test sees that term.
  constexpr double kVrw = 400e-6 * 9.80665;
  for (const sim::Trajectory& tr : trials) {
    const ClosureErrors e = runClosure(tr);
    const double kT = tr.duration();
    EXPECT_LT(e.vel, 0.1 * kVrw * std::sqrt(kT));
    EXPECT_LT(e.horiz, 0.1 * kVrw * std::pow(kT, 1.5) / std::sqrt(3.0));
    EXPECT_LT(e.att, 0.01 * kDeg);
    for (std::size_t k = 0; k < tr.size(); k += 5) {
      const Eigen::Vector3d v_v = tr.velocityVehicle(k);
      if (v_v.y() < 10.0) continue;  // where the fade-in s^2 / (s^2 + 4) is within 4 % of 1
      sum_lat += v_v.x() * v_v.x();
      sum_up += v_v.z() * v_v.z();
      ++n;
    }
  }
  // And the lateral and vertical velocities have the configured sigma: over 10 trials of about
  // 400 s above 10 m/s, some 4000 correlation times of the slip, the pooled variance's relative
  // standard error is about sqrt(2 / 4000) = 2 %; 10 % covers it with the fade and the spectrum's
  // truncation (6 % of a Gauss-Markov process's variance lies above 10 / tau, which the model moves
  // into the kept band: its variance is exactly sigma^2).
  ASSERT_GT(n, 10000);
  EXPECT_NEAR(std::sqrt(sum_lat / static_cast<double>(n)), 0.05, 0.005);
  EXPECT_NEAR(std::sqrt(sum_up / static_cast<double>(n)), 0.05, 0.005);
  // And trials differ, while the same trial is the same bytes.
  EXPECT_NE(trials[3][5000].state.v_l, trials[4][5000].state.v_l);
  for (std::size_t k = 0; k < again.size(); k += 1000) {
    EXPECT_EQ(again[k].state.v_l, trials[3][k].state.v_l);
    EXPECT_EQ(again[k].imu.dvel_b, trials[3][k].imu.dvel_b);
  }
}

TEST(TruthVehicle, GivenIdleRocking_ThenAStoppedCarMovesWithItsSigmaInEveryAxisAMovingOneHardlyAndItsIncrementsClose) {
  // Given the closure drive (about 80 s at rest: its start and two stops) with 3 mm/s of idle
  // rocking correlated over 1 s and nothing else random.
  sim::Scenario sc = closureDrive();
  sc.vehicle.idle_sigma = 0.003;
  sc.vehicle.idle_tau = 1.0;
  ASSERT_TRUE(sim::hasRandomVehicleMotion(sc.vehicle));
  const sim::Trajectory shared = sim::generateTruth(sc);
  Eigen::Vector3d sum_rest = Eigen::Vector3d::Zero();
  double sum_fast = 0.0;
  long n_rest = 0, n_fast = 0;
  constexpr double kVrw = 400e-6 * 9.80665;
  // When trials 0 to 9 are drawn.
  for (std::uint32_t trial = 0; trial < 10; ++trial) {
    const sim::Trajectory tr = sim::vehicleTruthOfTrial(shared, sc.vehicle, 7, trial);
    // Then each trial's increments mechanize to its own truth (the bounds of the slip test above).
    const ClosureErrors e = runClosure(tr);
    EXPECT_LT(e.vel, 0.1 * kVrw * std::sqrt(tr.duration()));
    EXPECT_LT(e.horiz, 0.1 * kVrw * std::pow(tr.duration(), 1.5) / std::sqrt(3.0));
    EXPECT_LT(e.att, 0.01 * kDeg);
    for (std::size_t k = 0; k < tr.size(); k += 5) {
      const double s = shared.velocityVehicle(k).y();
      const Eigen::Vector3d dv_v = tr.velocityVehicle(k) - shared.velocityVehicle(k);
      if (std::abs(s) < 1e-3) {  // standing: the fade-in is 1 to 3e-7
        sum_rest += dv_v.cwiseAbs2();
        ++n_rest;
      } else if (s > 10.0) {
        sum_fast += dv_v.squaredNorm();
        ++n_fast;
      }
    }
  }
  // And at rest every vehicle axis moves with the configured sigma: 10 trials of about 80 s are
  // some 400 independent stretches of 2 tau per axis, a relative standard error of the variance of
  // sqrt(2 / 400) = 7 %, 3.5 % of the sigma; 15 % is four of them.
  ASSERT_GT(n_rest, 5000);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(std::sqrt(sum_rest(i) / static_cast<double>(n_rest)), 0.003, 0.00045) << "axis " << i;
  // And above 10 m/s the rocking has faded below 0.15 % of itself: ((2 m/s)^2 / (s^2 + (2 m/s)^2))^2.
  ASSERT_GT(n_fast, 10000);
  EXPECT_LT(std::sqrt(sum_fast / static_cast<double>(n_fast)), 0.0015 * 0.003 * std::sqrt(3.0));
}

// --- Validation -------------------------------------------------------------------------------

// Expects generateTruth to throw a runtime_error naming the file, the line and `what`.
void expectRejected(const std::vector<Segment>& segments, int bad_index, const std::string& what) {
  const sim::Scenario sc = makeScenario(segments, 1.0);
  try {
    (void)sim::generateTruth(sc);
    ADD_FAILURE() << "accepted a scenario with: " << what;
  } catch (const std::runtime_error& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("tests/virtual_scenario.yaml:" + std::to_string(bad_index + 10)), std::string::npos) << msg;
    EXPECT_NE(msg.find(what), std::string::npos) << msg;
  }
}

TEST(TruthValidation, GivenImpossibleSegmentsWhenGeneratingThenTheFileAndLineAreNamed) {
  expectRejected({turnRadius(90.0 * kDeg, 20.0)}, 0, "turn with zero speed");
  expectRejected({accelerate(5.0, 1.0), brake(1.0), turnRate(90.0 * kDeg, 0.1)}, 2, "turn with zero speed");
  expectRejected({climb(0.05, 20.0)}, 0, "climb at rest");
  expectRejected({brake(1.0)}, 0, "brake when stopped");
  expectRejected({accelerate(5.0, 1.0), accelerate(5.0, 1.0)}, 1, "accelerate to the current speed");
  expectRejected({accelerate(5.0, 1.0), wait(3.0)}, 1, "wait while moving");
  Segment both = turnRate(90.0 * kDeg, 0.1);
  both.turn_radius = 30.0;
  expectRejected({accelerate(5.0, 1.0), both}, 1, "exactly one of turn rate and turn radius");
  expectRejected({accelerate(5.0, 1.0), climb(0.05, 3.0, 2.0)}, 1, "at least 2 * jerk_time");
  expectRejected({accelerate(5.0, 1.0, 0.0)}, 0, "jerk_time must be > 0");
  expectRejected({accelerate(5.0, 0.0)}, 0, "accel must be > 0");
  expectRejected({cruise(-1.0)}, 0, "duration must be > 0");
}

TEST(TruthValidation, GivenDynamicsThatAreNotFiniteWhenIntegratingThenTheCvodeFailureNamesTheFile) {
  // Given a start at the Earth's centre of meridian curvature (h = -M), where the transport rate
  // is 0/0: the right-hand side is not finite and CVODE must give up.
  sim::Scenario sc = makeScenario({}, 5.0);
  sc.start.h = -nav::earth::radii(sc.start.lat).M;
  try {
    (void)sim::generateTruth(sc);
    ADD_FAILURE() << "integrated non-finite dynamics";
  } catch (const std::runtime_error& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("tests/virtual_scenario.yaml"), std::string::npos) << msg;
    EXPECT_NE(msg.find("CVode"), std::string::npos) << msg;
  }
}

}  // namespace
