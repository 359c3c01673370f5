#include "nav/alignment.hpp"

#include <algorithm>
#include <cmath>

#include "nav/earth.hpp"

namespace nav {

void StaticLeveller::reset() { *this = StaticLeveller(); }

void StaticLeveller::add(const ImuIncrement& imu) {
  sum_dvel_ += imu.dvel_b;
  sum_dtheta_ += imu.dtheta_b;
  duration_ += imu.dt;
  ++n_;
}

Status StaticLeveller::level(double azimuth, EulerAngles& out) const {
  if (n_ == 0 || !(duration_ > 0.0)) return Status::kBadInput;
  const Eigen::Vector3d f = meanSpecificForceB();
  const double g = f.norm();
  // A mean far from 1 g means the vehicle was not at rest (or the units are wrong).
  if (!std::isfinite(g) || g < 0.8 * earth::kGammaE || g > 1.2 * earth::kGammaP) return Status::kBadInput;
  out.pitch = std::atan2(f.y(), std::sqrt(f.x() * f.x() + f.z() * f.z()));
  out.roll = std::atan2(-f.x(), f.z());
  out.azimuth = wrapTwoPi(azimuth);
  return Status::kOk;
}

double StaticLeveller::tiltSigma(double accel_bias_sigma, double accel_vrw) const {
  const double noise = duration_ > 0.0 ? accel_vrw / std::sqrt(duration_) : 0.0;
  return std::sqrt(accel_bias_sigma * accel_bias_sigma + noise * noise) / earth::kGammaE;
}

Status azimuthFromVelocity(const Eigen::Vector3d& v_l, double min_speed, double& azimuth) {
  const double speed = std::hypot(v_l.x(), v_l.y());
  if (!std::isfinite(speed) || speed < min_speed || speed <= 0.0) return Status::kBadInput;
  azimuth = wrapTwoPi(std::atan2(v_l.x(), v_l.y()));
  return Status::kOk;
}

double azimuthFromVelocitySigma(double speed, double vel_sigma) { return vel_sigma / speed; }

}  // namespace nav

namespace nav {

const char* toString(AlignWait w) {
  switch (w) {
    case AlignWait::kNone: return "started";
    case AlignWait::kLevelling: return "the levelling period is not over";
    case AlignWait::kNoVelocity: return "the fix has no velocity (no GPS course, and no start velocity for a moving start)";
    case AlignWait::kTooSlow: return "the fix's horizontal speed is below the alignment speed";
    case AlignWait::kBadFix: return "the fix has a non-finite value";
    case AlignWait::kBadLevel: return "levelling failed: the mean specific force is not near 1 g (not at rest, or wrong units)";
  }
  return "unknown";
}

namespace {

bool finiteNonNegative(double x) { return std::isfinite(x) && x >= 0.0; }

// A position-only fix this soon after the end of the static levelling [s] starts the filter at
// rest (velocity zero with the start_velocity_sigma); later the vehicle may be moving.
constexpr double kStillAtRest = 1.0;

// Azimuth [rad] of the body's forward axis under R_lb.
double forwardAzimuth(const Eigen::Matrix3d& R_lb, const Eigen::Vector3d& forward_b) {
  const Eigen::Vector3d f_l = R_lb * forward_b;
  return std::atan2(f_l.x(), f_l.y());
}

}  // namespace

Status Aligner::configure(const AlignmentSettings& s, const FilterConfig& cfg) {
  if (!finiteNonNegative(s.level_s) || !finiteNonNegative(s.tilt_sigma) || !finiteNonNegative(s.azimuth_sigma) ||
      !finiteNonNegative(s.alignment_speed) || !std::isfinite(s.roll) || !std::isfinite(s.pitch) ||
      !s.start_velocity_l.allFinite() || !(s.start_velocity_sigma.array() >= 0.0).all() ||
      !s.start_velocity_sigma.allFinite() || (s.gyro_bias_from_static && s.level_s <= 0.0) ||
      !(s.p0_pos_enu.array() >= 0.0).all() || !(s.p0_vel_enu.array() >= 0.0).all() || !(s.p0_att_enu.array() >= 0.0).all() ||
      !s.p0_pos_enu.allFinite() || !s.p0_vel_enu.allFinite() || !s.p0_att_enu.allFinite())
    return Status::kBadInput;
  *this = Aligner();
  s_ = s;
  cfg_ = cfg;
  return Status::kOk;
}

void Aligner::addImu(const ImuIncrement& imu) {
  t_last_ = imu.t;
  if (level_failed_) return;
  if (!levelled_) {
    if (s_.level_s <= 0.0) {
      // Roll and pitch given at the log's start: this sample is already part of the wait.
      tilt_ = {s_.pitch, s_.roll, 0.0};
      levelled_ = true;
      t_level_ = imu.t - imu.dt;
    } else {
      leveller_.add(imu);
      if (leveller_.duration() < s_.level_s - 0.5 * imu.dt) return;
      if (leveller_.level(0.0, tilt_) != Status::kOk) {
        level_failed_ = true;
        return;
      }
      levelled_ = true;
      t_level_ = imu.t;
      tilt_noise_sigma_ = leveller_.tiltSigma(0.0, cfg_.imu.accel_vrw.maxCoeff());
      if (s_.gyro_bias_from_static) static_rate_b_ = leveller_.meanAngularRateB();
      return;
    }
  }
  q_b0b_ = (q_b0b_ * quatFromRotationVector(imu.dtheta_b - static_rate_b_ * imu.dt)).normalized();
  wait_dtheta_b_ += imu.dtheta_b;
  wait_dvel_b_ += imu.dvel_b;
}

AlignWait Aligner::tryStart(const GpsFix& fix_in, double t_now, double given_azimuth, AlignedStart& out) const {
  if (level_failed_) return AlignWait::kBadLevel;
  if (!levelled_) return AlignWait::kLevelling;
  if (!std::isfinite(fix_in.lat) || !std::isfinite(fix_in.lon) || !std::isfinite(fix_in.h) || !fix_in.pos_std_enu.allFinite() ||
      (fix_in.has_velocity && (!fix_in.v_l.allFinite() || !fix_in.vel_std_enu.allFinite())) || !std::isfinite(t_now))
    return AlignWait::kBadFix;
  const double wait = t_now - t_level_;

  // The start velocity: the fix's; the given one; or at rest, right after the static levelling.
  Eigen::Vector3d v_l = Eigen::Vector3d::Zero(), vel_std = s_.start_velocity_sigma;
  if (fix_in.has_velocity) {
    v_l = fix_in.v_l;
    vel_std = fix_in.vel_std_enu;
  } else if (s_.has_start_velocity) {
    v_l = s_.start_velocity_l;
  } else if (!(s_.level_s > 0.0 && wait <= kStillAtRest)) {
    return AlignWait::kNoVelocity;
  }

  double azimuth = given_azimuth, azimuth_sigma = s_.azimuth_sigma;
  // A given azimuth is the IMU's; a course is the vehicle's forward axis, R_vb^T e_y in body axes.
  Eigen::Vector3d forward_b = Eigen::Vector3d::UnitY();
  if (!s_.azimuth_given) {
    if (!fix_in.has_velocity) return AlignWait::kNoVelocity;
    if (azimuthFromVelocity(v_l, s_.alignment_speed, azimuth) != Status::kOk) return AlignWait::kTooSlow;
    azimuth_sigma = azimuthFromVelocitySigma(std::hypot(v_l.x(), v_l.y()), std::max(vel_std.x(), vel_std.y()));
    forward_b = cfg_.nhc.R_vb.transpose() * Eigen::Vector3d::UnitY();
  }

  // The fix is at most one IMU sample old: carry it to t_now with its velocity.
  GpsFix fix = fix_in;
  const earth::Radii r = earth::radii(fix.lat);
  const Eigen::Vector3d d = earth::enuToGeodeticDelta(fix.lat, fix.h, r, v_l * (t_now - fix.t));
  fix.lat += d(0);
  fix.lon += d(1);
  fix.h += d(2);
  fix.t = t_now;

  // The local frame's own rotation over the wait: the Earth's rate (unless the static mean rate,
  // which holds it, was already taken out) and the transport rate.
  Eigen::Vector3d omega_il_l = earth::omegaElL(fix.lat, fix.h, r, v_l);
  if (!s_.gyro_bias_from_static) omega_il_l += earth::omegaIeL(fix.lat);
  const AzimuthAlignment al = alignToAzimuth(tilt_, q_b0b_, azimuth, forward_b, omega_il_l, wait);

  out.state = imuStateAtFix(fix, t_now, al.q_lb, cfg_.lever_arm_b, v_l);
  out.P0 = alignmentCovariance(cfg_, out.state, al.R_lb_level, fix, vel_std,
                               s_.level_s > 0.0 ? tilt_noise_sigma_ : s_.tilt_sigma, s_.level_s > 0.0, azimuth_sigma, wait,
                               !s_.azimuth_given);
  // Sigmas the user set replace the derived ones, the correlations kept (P -> D P D).
  Eigen::Matrix<double, 15, 1> D = Eigen::Matrix<double, 15, 1>::Ones();
  const earth::Radii rs = earth::radii(out.state.lat);
  const double to_rad[3] = {1.0 / ((rs.N + out.state.h) * std::cos(out.state.lat)), 1.0 / (rs.M + out.state.h), 1.0};
  for (int i = 0; i < 3; ++i) {
    const int pos = i == 0 ? 1 : (i == 1 ? 0 : 2);  // E, N, U -> lon, lat, h
    const auto rescale = [&](int k, double sigma) {
      if (sigma > 0.0 && out.P0(k, k) > 0.0) D(k) = sigma / std::sqrt(out.P0(k, k));
    };
    rescale(pos, s_.p0_pos_enu(i) * to_rad[i]);
    rescale(3 + i, s_.p0_vel_enu(i));
    rescale(6 + i, s_.p0_att_enu(i));
  }
  out.P0 = D.asDiagonal() * out.P0 * D.asDiagonal();
  out.gyro_drift0_b.setZero();
  if (s_.gyro_bias_from_static)
    out.gyro_drift0_b = static_rate_b_ - al.R_lb_level.transpose() * earth::omegaIeL(fix.lat);
  out.levelled = tilt_;
  out.azimuth_sigma = azimuth_sigma;
  out.course_speed = s_.azimuth_given ? 0.0 : std::hypot(v_l.x(), v_l.y());
  out.wait_s = wait;
  out.R_lb_level = al.R_lb_level;
  out.wait_dtheta_b = wait_dtheta_b_;
  out.wait_dvel_b = wait_dvel_b_;
  out.f_static_b = s_.level_s > 0.0 ? leveller_.meanSpecificForceB() : Eigen::Vector3d::Zero();
  out.omega_static_b = static_rate_b_;
  out.tilt_from_levelling = s_.level_s > 0.0;
  return AlignWait::kNone;
}

AzimuthAlignment alignToAzimuth(const EulerAngles& tilt, const Eigen::Quaterniond& q_b0b, double azimuth,
                                const Eigen::Vector3d& forward_b, const Eigen::Vector3d& omega_il_l, double wait_s) {
  const Eigen::Matrix3d R_tilt = rotationLbFromEuler(tilt);
  const Eigen::Matrix3d R_rel = R_tilt * q_b0b.toRotationMatrix();
  // The local frame turned by omega_il over the wait: a vector fixed in inertial space has
  // coordinates E x in l(now) if it had x in l(levelling).
  const double angle = omega_il_l.norm() * wait_s;
  const Eigen::Matrix3d E =
      angle > 0.0 ? Eigen::AngleAxisd(-angle, omega_il_l.normalized()).toRotationMatrix() : Eigen::Matrix3d::Identity();
  // The turn about the vertical that puts the forward axis on `azimuth` now; E is a rotation of
  // ~1e-4 rad, so two corrections converge to rounding.
  double A0 = azimuth - forwardAzimuth(R_rel, forward_b);
  Eigen::Matrix3d Rz, R_now;
  for (int i = 0; i < 3; ++i) {
    Rz = Eigen::AngleAxisd(-A0, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    R_now = E * Rz * R_rel;
    A0 += wrapPi(azimuth - forwardAzimuth(R_now, forward_b));
  }
  Rz = Eigen::AngleAxisd(-A0, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  R_now = E * Rz * R_rel;
  return {Rz * R_tilt, Eigen::Quaterniond(R_now).normalized()};
}

NavState imuStateAtFix(const GpsFix& fix, double t, const Eigen::Quaterniond& q_lb, const Eigen::Vector3d& lever_arm_b,
                       const Eigen::Vector3d& v_l) {
  NavState s;
  s.t = t;
  s.q_lb = q_lb;
  // The IMU is at the antenna minus the lever arm.
  const earth::Radii r = earth::radii(fix.lat);
  const Eigen::Vector3d d = earth::enuToGeodeticDelta(fix.lat, fix.h, r, q_lb * lever_arm_b);
  s.lat = fix.lat - d(0);
  s.lon = fix.lon - d(1);
  s.h = fix.h - d(2);
  s.v_l = v_l;
  return s;
}

// Initial covariance that describes the alignment's real error (see the header): position from
// the fix's reported sigmas, velocity from vel_std_enu; with levelling, the tilt is the
// horizontal accelerometer bias seen as gravity, eps = -(1/g) e_U x (R_lb b_a), so it is
// correlated with the accelerometer-bias state, plus the averaged accelerometer noise; given,
// its sigma alone; azimuth from the given sigma or the GPS course; and the attitude the gyros
// integrated between levelling and the start (wait_s), which carries the gyro drift times that
// time, eps = R_lb b_g wait_s, correlated with the gyro-drift state.
Eigen::Matrix<double, 15, 15> alignmentCovariance(const FilterConfig& cfg, const NavState& s,
                                                  const Eigen::Matrix3d& R_lb_at_levelling, const GpsFix& fix,
                                                  const Eigen::Vector3d& vel_std_enu, double tilt_noise_sigma,
                                                  bool tilt_from_levelling, double azimuth_sigma, double wait_s,
                                                  bool azimuth_from_velocity) {
  const earth::Radii r = earth::radii(s.lat);
  Eigen::Matrix<double, 15, 15> P = Eigen::Matrix<double, 15, 15>::Zero();
  const double sN = fix.pos_std_enu.y() / (r.M + s.h), sE = fix.pos_std_enu.x() / ((r.N + s.h) * std::cos(s.lat));
  P(0, 0) = sN * sN;
  P(1, 1) = sE * sE;
  P(2, 2) = fix.pos_std_enu.z() * fix.pos_std_enu.z();
  P.block<3, 3>(3, 3) = vel_std_enu.cwiseProduct(vel_std_enu).asDiagonal();
  // The initial sensor-error sigmas: the configured ones, or (zero entries) the Gauss-Markov sigma.
  Eigen::Vector3d sg, sa;
  for (int i = 0; i < 3; ++i) {
    sg(i) = cfg.p0.gyro_drift(i) > 0.0 ? cfg.p0.gyro_drift(i) : cfg.imu.gyro_drift.sigma(i);
    sa(i) = cfg.p0.accel_bias(i) > 0.0 ? cfg.p0.accel_bias(i) : cfg.imu.accel_bias.sigma(i);
  }
  const Eigen::Matrix3d Pg = sg.cwiseProduct(sg).asDiagonal(), Pa = sa.cwiseProduct(sa).asDiagonal();
  const double g = earth::normalGravity(s.lat, s.h).g;
  // d(eps)/d(b_a): the levelling takes the horizontal accelerometer bias for gravity.
  const Eigen::Matrix3d J =
      tilt_from_levelling ? Eigen::Matrix3d(-(1.0 / g) * skew(Eigen::Vector3d::UnitZ()) * R_lb_at_levelling) : Eigen::Matrix3d::Zero();
  Eigen::Matrix3d Patt = J * Pa * J.transpose();
  Patt(0, 0) += tilt_noise_sigma * tilt_noise_sigma;
  Patt(1, 1) += tilt_noise_sigma * tilt_noise_sigma;
  Patt(2, 2) += azimuth_sigma * azimuth_sigma;
  // d(eps)/d(b_g): only the tilt. The azimuth, the course's or a given one, is the forward axis'
  // at the start, the end of the wait, which absorbs any rotation the gyros integrated about the
  // vertical. (A given azimuth kept the vertical here before: a heading variance and a
  // heading-drift correlation the truth does not have.)
  Eigen::Matrix3d Jg = s.q_lb.toRotationMatrix() * wait_s;
  Jg.row(2).setZero();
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
    const double vE = s.v_l.x(), vN = s.v_l.y(), s2 = vE * vE + vN * vN;
    const Eigen::RowVector3d d_epsU_dv(-vN / s2, vE / s2, 0.0);
    const Eigen::Matrix3d Pv = P.block<3, 3>(3, 3);
    P(8, 8) += (d_epsU_dv * Pv * d_epsU_dv.transpose())(0, 0) - azimuth_sigma * azimuth_sigma;
    P.block<1, 3>(8, 3) = d_epsU_dv * Pv;
    P.block<3, 1>(3, 8) = (d_epsU_dv * Pv).transpose();
  }
  // The correlations above make the attitude block nearly determined by the velocity and sensor
  // errors; what the linear model leaves out must be added so that it is not falsely certain: the
  // tilt rotated by the azimuth error (sigma_A sigma_tilt), and the second-order term of the course
  // atan2(vE, vN) at the low alignment speed, of the order (sigma_v / speed)^2 = sigma_A^2. (The
  // local frame's rotation over the wait is no longer an error: the alignment takes it out.)
  const double tilt_sigma = std::sqrt(0.5 * (Patt(0, 0) + Patt(1, 1)));
  P(6, 6) += std::pow(azimuth_sigma * tilt_sigma, 2);
  P(7, 7) += std::pow(azimuth_sigma * tilt_sigma, 2);
  // The course's second-order term belongs to an azimuth from the GPS velocity only: added to a
  // given one it would turn the uniform 104 deg of an unknown azimuth into 214 deg, beyond the
  // covariance guard's ceiling of pi, whose clamp then decorrelates the heading at every step.
  if (azimuth_from_velocity) P(8, 8) += std::pow(azimuth_sigma * azimuth_sigma, 2);
  return P;
}

template <int N>
Eigen::Matrix<double, N, N> startCovariance(const FilterConfig& cfg, const AlignedStart& st) {
  Eigen::Matrix<double, N, N> P0 = initialCovariance<N>(cfg, st.state);
  constexpr int kCore = N < state::kFull ? N : state::kFull;
  P0.template topLeftCorner<kCore, kCore>() = st.P0.template topLeftCorner<kCore, kCore>();
  // A filter with the vehicle model (the land-vehicle aids, nhc.on) knows that the car's random
  // lateral velocity, faded at the course's speed as the truth's, turned the course off the car's
  // forward axis, independently of the GPS error. (Its correlation with the slip states of the 17-
  // and 19-state layouts is left out, as is the cornering slip: the course may be taken anywhere.)
  if (cfg.nhc.on && st.course_speed > 0.0) {
    const double slip = cfg.nhc.sigma_lateral * slipFade(st.course_speed, cfg.nhc.fade_speed) / st.course_speed;
    P0(state::kAtt.index + 2, state::kAtt.index + 2) += slip * slip;
  }
  using L = StateLayout<N>;
  if constexpr (L::kHasGpsError) {
    // Position rows lat, lon, h [rad, rad, m] against the GPS-error axes E, N, U [m].
    const Eigen::Vector3d mpu = earth::metresPerPositionUnit(st.state.lat, st.state.h, earth::radii(st.state.lat));
    for (int i = 0; i < 3; ++i) {
      const int g = L::kGpsError.index + state::kPosRowAxis[i];
      const double var_pos_m2 = P0(i, i) * mpu(i) * mpu(i);
      const double c_m2 = -std::min(P0(g, g), var_pos_m2);
      P0(i, g) = P0(g, i) = c_m2 / mpu(i);
    }
  }
  if constexpr (L::kHasGSens || L::kHasScale || L::kHasMisalign || L::kHasGyroWander) {
    // The motion-scaled sensor errors in the start (header): x_start = T x, P0 -> T P0 T^T.
    constexpr int A = state::kAtt.index, G = state::kGyroDrift.index;
    Eigen::Matrix3d J_eps_w = st.state.q_lb.toRotationMatrix();  // tilt of the wait per rate error
    J_eps_w.row(2).setZero();  // the azimuth is the one at the start (alignmentCovariance)
    const double g = earth::normalGravity(st.state.lat, st.state.h).g;
    const Eigen::Matrix3d J_eps_fa = st.tilt_from_levelling
                                         ? Eigen::Matrix3d(-(1.0 / g) * skew(Eigen::Vector3d::UnitZ()) * st.R_lb_level)
                                         : Eigen::Matrix3d::Zero();
    // What the wait integrated beyond the static mean rate taken out (all of it when none was).
    const bool from_static = !st.omega_static_b.isZero(0.0);
    const Eigen::Vector3d f_int = st.wait_dvel_b - (from_static ? Eigen::Vector3d(st.f_static_b * st.wait_s) : Eigen::Vector3d::Zero());
    const Eigen::Vector3d w_int = st.wait_dtheta_b - st.omega_static_b * st.wait_s;
    Eigen::Matrix<double, N, N> T = Eigen::Matrix<double, N, N>::Identity();
    if constexpr (L::kHasGSens)
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) {
          const int k = L::kGyroGSens.index + 3 * i + j;
          T.template block<3, 1>(A, k) = J_eps_w.col(i) * f_int(j);
          if (from_static) T(G + i, k) = -st.f_static_b(j);
        }
    if constexpr (L::kHasScale)
      for (int i = 0; i < 3; ++i) {
        T.template block<3, 1>(A, L::kGyroScale.index + i) = J_eps_w.col(i) * w_int(i);
        if (from_static) T(G + i, L::kGyroScale.index + i) = -st.omega_static_b(i);
        T.template block<3, 1>(A, L::kAccelScale.index + i) = J_eps_fa.col(i) * st.f_static_b(i);
      }
    if constexpr (L::kHasMisalign)
      for (int k = 0; k < 6; ++k) {
        const int i = state::kMisalignRow[k], j = state::kMisalignCol[k];
        T.template block<3, 1>(A, L::kGyroMisalign.index + k) = J_eps_w.col(i) * w_int(j);
        if (from_static) T(G + i, L::kGyroMisalign.index + k) = -st.omega_static_b(j);
        T.template block<3, 1>(A, L::kAccelMisalign.index + k) = J_eps_fa.col(i) * st.f_static_b(j);
      }
    if constexpr (L::kHasGyroWander)
      for (int i = 0; i < 3; ++i) {
        // Like the drift: the wait integrates it unless the static mean took it out.
        if (from_static) T(G + i, L::kGyroWander.index + i) = -1.0;
        else T.template block<3, 1>(A, L::kGyroWander.index + i) = J_eps_w.col(i) * st.wait_s;
      }
    P0 = (T * P0 * T.transpose()).eval();
  }
  return P0;
}

template Eigen::Matrix<double, 9, 9> startCovariance<9>(const FilterConfig&, const AlignedStart&);
template Eigen::Matrix<double, 15, 15> startCovariance<15>(const FilterConfig&, const AlignedStart&);
template Eigen::Matrix<double, 18, 18> startCovariance<18>(const FilterConfig&, const AlignedStart&);
template Eigen::Matrix<double, 21, 21> startCovariance<21>(const FilterConfig&, const AlignedStart&);
template Eigen::Matrix<double, 24, 24> startCovariance<24>(const FilterConfig&, const AlignedStart&);
template Eigen::Matrix<double, 27, 27> startCovariance<27>(const FilterConfig&, const AlignedStart&);
template Eigen::Matrix<double, 33, 33> startCovariance<33>(const FilterConfig&, const AlignedStart&);
template Eigen::Matrix<double, 48, 48> startCovariance<48>(const FilterConfig&, const AlignedStart&);
template Eigen::Matrix<double, 16, 16> startCovariance<16>(const FilterConfig&, const AlignedStart&);
template Eigen::Matrix<double, 17, 17> startCovariance<17>(const FilterConfig&, const AlignedStart&);
template Eigen::Matrix<double, 19, 19> startCovariance<19>(const FilterConfig&, const AlignedStart&);

}  // namespace nav
