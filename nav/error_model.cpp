#include "nav/error_model.hpp"

#include <cmath>

#include "nav/attitude.hpp"
#include "nav/earth.hpp"

namespace nav {

namespace {
constexpr int P = state::kPos.index;
constexpr int V = state::kVel.index;
constexpr int A = state::kAtt.index;
constexpr int G = state::kGyroDrift.index;
constexpr int B = state::kAccelBias.index;
// The misalignment states are random constants (a mounting and a manufacturing error).
constexpr double kMisalignTau = 1e12;  // [s]
}  // namespace

Matrix15d continuousF(ErrorModel model, const NavState& s, const Eigen::Vector3d& f_l, const ImuNoiseModel& imu) {
  const earth::LatTrig tr = earth::latTrig(s.lat);
  const earth::Radii r = earth::radii(tr);
  const double Mh = r.M + s.h;
  const double Nh = r.N + s.h;
  const double c = tr.c;
  const double sn = tr.s;
  const double tn = sn / c;
  const double vE = s.v_l.x(), vN = s.v_l.y();
  const Eigen::Matrix3d R_lb = s.q_lb.toRotationMatrix();

  Matrix15d F = Matrix15d::Zero();
  // Equation 1: position errors from velocity errors.
  F(P + 0, V + 1) = 1.0 / Mh;
  F(P + 1, V + 0) = 1.0 / (Nh * c);
  F(P + 2, V + 2) = 1.0;
  // Equation 2: velocity errors from misalignment (-[f_l x]) and accelerometer bias.
  F.block<3, 3>(V, A) = -skew(f_l);
  F.block<3, 3>(V, B) = R_lb;
  // Equation 3: misalignment from velocity errors (through the transport rate) and gyro drift.
  // W_v = d(omega_el_l)/d(v_l); the paper's block is -W_v.
  const Eigen::Matrix3d W_v = earth::omegaElVelocityJacobian(Mh, Nh, tn);
  F.block<3, 3>(A, V) = -W_v;
  F.block<3, 3>(A, G) = R_lb;
  // Equations 4-5: first-order Gauss-Markov sensor errors.
  for (int i = 0; i < 3; ++i) {
    F(G + i, G + i) = -1.0 / imu.gyro_drift.tau(i);
    F(B + i, B + i) = -1.0 / imu.accel_bias.tau(i);
  }
  if (model == ErrorModel::kPaper) return F;

  // Full model: the remaining terms of the exact linearisation.
  const Eigen::Vector3d w_ie = earth::omegaIeL(tr);
  const Eigen::Vector3d w_el = earth::omegaElL(tr, s.h, r, s.v_l);
  const earth::Gravity g = earth::normalGravity(tr, s.h);
  // Position rates wrt position: radii change with latitude and height.
  const double D = Nh * c;
  const double dD_dlat = r.dN_dlat * c - Nh * sn;
  F(P + 0, P + 0) = -vN * r.dM_dlat / (Mh * Mh);
  F(P + 0, P + 2) = -vN / (Mh * Mh);
  F(P + 1, P + 0) = -vE * dD_dlat / (D * D);
  F(P + 1, P + 2) = -vE * c / (D * D);
  // E_r = d(omega_ie_l)/d(r), W_r = d(omega_el_l)/d(r); columns lat, lon, h.
  Eigen::Matrix3d E_r = Eigen::Matrix3d::Zero();
  E_r(1, 0) = -earth::kOmegaIe * sn;
  E_r(2, 0) = earth::kOmegaIe * c;
  Eigen::Matrix3d W_r = Eigen::Matrix3d::Zero();
  W_r(0, 0) = vN * r.dM_dlat / (Mh * Mh);
  W_r(1, 0) = -vE * r.dN_dlat / (Nh * Nh);
  W_r(2, 0) = vE * (1.0 / (c * c * Nh) - tn * r.dN_dlat / (Nh * Nh));
  W_r(0, 2) = vN / (Mh * Mh);
  W_r(1, 2) = -vE / (Nh * Nh);
  W_r(2, 2) = -vE * tn / (Nh * Nh);
  // Velocity: d[-(2 w_ie + w_el) x v] = [v x](2 dw_ie + dw_el) - [(2 w_ie + w_el) x] dv, and gravity.
  const Eigen::Matrix3d Sv = skew(s.v_l);
  F.block<3, 3>(V, P) = Sv * (2.0 * E_r + W_r);
  F(V + 2, P + 0) += -g.dg_dlat;
  F(V + 2, P + 2) += -g.dg_dh;
  F.block<3, 3>(V, V) = Sv * W_v - skew(2.0 * w_ie + w_el);
  // Attitude: eps' = R_lb dw - omega_il x eps - d(omega_il).
  F.block<3, 3>(A, P) = -(E_r + W_r);
  F.block<3, 3>(A, A) = -skew(w_ie + w_el);
  return F;
}

Matrix15d continuousFInvariant(const NavState& s, const Eigen::Vector3d& omega_ib_b, const Eigen::Vector3d& f_ib_b,
                               const ImuNoiseModel& imu) {
  const earth::LatTrig tr = earth::latTrig(s.lat);
  const earth::Radii r = earth::radii(tr);
  const earth::Gravity g = earth::normalGravity(tr, s.h);
  const Eigen::Matrix3d R_lb = s.q_lb.toRotationMatrix();
  const Eigen::Vector3d w_ie_b = R_lb.transpose() * earth::omegaIeL(tr);
  // The gravity gradient in l per metre of displacement: the normal gravity vector turns with the
  // l-frame over a horizontal step (-g / R: the Schuler loop) and its magnitude changes with height
  // and latitude (invariant_error.hpp).
  Eigen::Matrix3d Gamma_l = Eigen::Matrix3d::Zero();
  Gamma_l(0, 0) = -g.g / (r.N + s.h);
  Gamma_l(1, 1) = -g.g / (r.M + s.h);
  Gamma_l(2, 1) = -g.dg_dlat / (r.M + s.h);
  Gamma_l(2, 2) = -g.dg_dh;
  const Eigen::Matrix3d W = skew(omega_ib_b);
  const Eigen::Matrix3d E = skew(w_ie_b);
  Matrix15d F = Matrix15d::Zero();
  F.block<3, 3>(P, P) = E - W;
  F.block<3, 3>(P, V).setIdentity();
  F.block<3, 3>(V, P) = R_lb.transpose() * Gamma_l * R_lb;
  F.block<3, 3>(V, V) = -W - E;
  F.block<3, 3>(V, A) = -skew(f_ib_b);
  F.block<3, 3>(V, B).setIdentity();
  F.block<3, 3>(A, A) = -W;
  F.block<3, 3>(A, G).setIdentity();
  for (int i = 0; i < 3; ++i) {
    F(G + i, G + i) = -1.0 / imu.gyro_drift.tau(i);
    F(B + i, B + i) = -1.0 / imu.accel_bias.tau(i);
  }
  return F;
}

Matrix15d continuousQ(const FilterConfig& cfg, const Eigen::Matrix3d& R_lb) {
  Matrix15d Q = Matrix15d::Zero();
  const ImuNoiseModel& m = cfg.imu;
  const Eigen::Vector3d q_acc = m.accel_vrw.cwiseProduct(m.accel_vrw) * cfg.q_scale_velocity;
  const Eigen::Vector3d q_gyr = m.gyro_arw.cwiseProduct(m.gyro_arw) * cfg.q_scale_attitude;
  Q.block<3, 3>(V, V) = R_lb * q_acc.asDiagonal() * R_lb.transpose();
  Q.block<3, 3>(A, A) = R_lb * q_gyr.asDiagonal() * R_lb.transpose();
  for (int i = 0; i < 3; ++i) {
    const double sg = m.gyro_drift.sigma(i), sa = m.accel_bias.sigma(i);
    Q(G + i, G + i) = 2.0 * sg * sg / m.gyro_drift.tau(i) * cfg.q_scale_gyro;
    Q(B + i, B + i) = 2.0 * sa * sa / m.accel_bias.tau(i) * cfg.q_scale_accel;
  }
  return Q;
}

template <int N>
void layoutModel(ErrorModel model, const NavState& s, const Eigen::Vector3d& f_l, const Eigen::Vector3d& omega_ib_b,
                 const Eigen::Vector3d& f_ib_b, const FilterConfig& cfg, Eigen::Matrix<double, N, N>& F,
                 Eigen::Matrix<double, N, N>& Qc) {
  using L = StateLayout<N>;
  const bool invariant = model == ErrorModel::kInvariant;
  // What a body-axis sensor error drives: the l-frame errors through R_lb, the invariant ones directly.
  const Eigen::Matrix3d R_lb = invariant ? Eigen::Matrix3d::Identity() : s.q_lb.toRotationMatrix().eval();
  const Matrix15d F15 = invariant ? continuousFInvariant(s, omega_ib_b, f_ib_b, cfg.imu) : continuousF(model, s, f_l, cfg.imu);
  const Matrix15d Q15 = continuousQ(cfg, R_lb);
  constexpr int kCore = N < 15 ? N : 15;
  F.setZero();
  Qc.setZero();
  F.template topLeftCorner<kCore, kCore>() = F15.template topLeftCorner<kCore, kCore>();
  Qc.template topLeftCorner<kCore, kCore>() = Q15.template topLeftCorner<kCore, kCore>();
  const auto gaussMarkov = [&](const StateBlock& b, const GaussMarkov3& gm, double q_scale) {
    for (int i = 0; i < 3; ++i) {
      F(b.index + i, b.index + i) = -1.0 / gm.tau(i);
      Qc(b.index + i, b.index + i) = 2.0 * gm.sigma(i) * gm.sigma(i) / gm.tau(i) * q_scale;
    }
  };
  if constexpr (L::kHasGpsError) gaussMarkov(L::kGpsError, cfg.gps_pos_error, 1.0);
  if constexpr (L::kHasScale) {
    gaussMarkov(L::kGyroScale, cfg.imu.gyro_scale, cfg.q_scale_gyro);
    gaussMarkov(L::kAccelScale, cfg.imu.accel_scale, cfg.q_scale_accel);
    F.template block<3, 3>(A, L::kGyroScale.index) = R_lb * omega_ib_b.asDiagonal();
    F.template block<3, 3>(V, L::kAccelScale.index) = R_lb * f_ib_b.asDiagonal();
  }
  if constexpr (L::kHasGSens) {
    // dG_ij f_j adds to gyro axis i what a drift residual there does: eps' += R_lb e_i f_j.
    const double tau = cfg.imu.gyro_g_sensitivity_tau;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) {
        const int k = L::kGyroGSens.index + 3 * i + j;
        const double sigma = cfg.imu.gyro_g_sensitivity_sigma(i, j);
        F(k, k) = -1.0 / tau;
        Qc(k, k) = 2.0 * sigma * sigma / tau * cfg.q_scale_gyro;
        F.template block<3, 1>(A, k) = R_lb.col(i) * f_ib_b(j);
      }
  }
  if constexpr (L::kHasMisalign) {
    // dM_ij w_j (f_j) adds to axis i what a drift (bias) residual there does; random constants.
    for (int k = 0; k < 6; ++k) {
      const int i = state::kMisalignRow[k], j = state::kMisalignCol[k];
      const int kg = L::kGyroMisalign.index + k, ka = L::kAccelMisalign.index + k;
      F(kg, kg) = -1.0 / kMisalignTau;
      F(ka, ka) = -1.0 / kMisalignTau;
      Qc(kg, kg) = 2.0 * cfg.imu.gyro_misalign_sigma * cfg.imu.gyro_misalign_sigma / kMisalignTau;
      Qc(ka, ka) = 2.0 * cfg.imu.accel_misalign_sigma * cfg.imu.accel_misalign_sigma / kMisalignTau;
      F.template block<3, 1>(A, kg) = R_lb.col(i) * omega_ib_b(j);
      F.template block<3, 1>(V, ka) = R_lb.col(i) * f_ib_b(j);
    }
  }
  if constexpr (L::kHasGyroWander) {
    gaussMarkov(L::kGyroWander, cfg.imu.gyro_wander, cfg.q_scale_gyro);
    F.template block<3, 3>(A, L::kGyroWander.index) = R_lb;  // as the drift (identity for the invariant error)
  }
  if constexpr (L::kHasOdoScale) {
    // A random constant (tau large) or slow Gauss-Markov; it drives nothing, only the odometer sees it.
    const OdometerConfig& o = cfg.odometer;
    F(L::kOdoScale.index, L::kOdoScale.index) = -1.0 / o.scale_tau;
    Qc(L::kOdoScale.index, L::kOdoScale.index) = 2.0 * o.scale_sigma * o.scale_sigma / o.scale_tau;
  }
  if constexpr (L::kHasSlip) {
    // The car's random lateral and vertical velocity before its fade at walking speed (nhc.hpp:
    // the measurement applies the fade), a stationary process whatever the car's speed.
    const NhcConfig& n = cfg.nhc;
    const double sigma[2] = {n.sigma_lateral, n.sigma_vertical};
    if constexpr (L::kSlipOrder == 1) {
      const double tau[2] = {n.state_tau_lateral, n.state_tau_vertical};
      for (int i = 0; i < 2; ++i) {
        F(L::kSlip.index + i, L::kSlip.index + i) = -1.0 / tau[i];
        Qc(L::kSlip.index + i, L::kSlip.index + i) = 2.0 * sigma[i] * sigma[i] / tau[i];
      }
    } else {
      // The second-order pair (above): velocity x at kSlip.index + i, its rate a two states on.
      for (int i = 0; i < 2; ++i) {
        const int x = L::kSlip.index + i, a = x + 2;
        const double p = n.pairP(i), sr = n.pairS(i);
        F(x, a) = 1.0;
        F(a, x) = -p;
        F(a, a) = -sr;
        Qc(a, a) = slipPairDensity(sigma[i], p, sr);
      }
    }
  }
}

template void layoutModel<9>(ErrorModel, const NavState&, const Eigen::Vector3d&, const Eigen::Vector3d&,
                             const Eigen::Vector3d&, const FilterConfig&, Eigen::Matrix<double, 9, 9>&,
                             Eigen::Matrix<double, 9, 9>&);
template void layoutModel<15>(ErrorModel, const NavState&, const Eigen::Vector3d&, const Eigen::Vector3d&,
                              const Eigen::Vector3d&, const FilterConfig&, Matrix15d&, Matrix15d&);
template void layoutModel<18>(ErrorModel, const NavState&, const Eigen::Vector3d&, const Eigen::Vector3d&,
                              const Eigen::Vector3d&, const FilterConfig&, Eigen::Matrix<double, 18, 18>&,
                              Eigen::Matrix<double, 18, 18>&);
template void layoutModel<21>(ErrorModel, const NavState&, const Eigen::Vector3d&, const Eigen::Vector3d&,
                              const Eigen::Vector3d&, const FilterConfig&, Eigen::Matrix<double, 21, 21>&,
                              Eigen::Matrix<double, 21, 21>&);
template void layoutModel<24>(ErrorModel, const NavState&, const Eigen::Vector3d&, const Eigen::Vector3d&,
                              const Eigen::Vector3d&, const FilterConfig&, Eigen::Matrix<double, 24, 24>&,
                              Eigen::Matrix<double, 24, 24>&);
template void layoutModel<27>(ErrorModel, const NavState&, const Eigen::Vector3d&, const Eigen::Vector3d&,
                              const Eigen::Vector3d&, const FilterConfig&, Eigen::Matrix<double, 27, 27>&,
                              Eigen::Matrix<double, 27, 27>&);
template void layoutModel<16>(ErrorModel, const NavState&, const Eigen::Vector3d&, const Eigen::Vector3d&,
                              const Eigen::Vector3d&, const FilterConfig&, Eigen::Matrix<double, 16, 16>&,
                              Eigen::Matrix<double, 16, 16>&);
template void layoutModel<17>(ErrorModel, const NavState&, const Eigen::Vector3d&, const Eigen::Vector3d&,
                              const Eigen::Vector3d&, const FilterConfig&, Eigen::Matrix<double, 17, 17>&,
                              Eigen::Matrix<double, 17, 17>&);
template void layoutModel<19>(ErrorModel, const NavState&, const Eigen::Vector3d&, const Eigen::Vector3d&,
                              const Eigen::Vector3d&, const FilterConfig&, Eigen::Matrix<double, 19, 19>&,
                              Eigen::Matrix<double, 19, 19>&);
template void layoutModel<33>(ErrorModel, const NavState&, const Eigen::Vector3d&, const Eigen::Vector3d&,
                              const Eigen::Vector3d&, const FilterConfig&, Eigen::Matrix<double, 33, 33>&,
                              Eigen::Matrix<double, 33, 33>&);
template void layoutModel<48>(ErrorModel, const NavState&, const Eigen::Vector3d&, const Eigen::Vector3d&,
                              const Eigen::Vector3d&, const FilterConfig&, Eigen::Matrix<double, 48, 48>&,
                              Eigen::Matrix<double, 48, 48>&);

// The Gauss-Markov coefficients (error_model.hpp). Below |z| = kSeriesBelow each is its Taylor
// series, summed until the next term no longer changes it; above, its closed form from expm1,
// whose cancellation then costs at most ~ 6 u / z^2 = 1e-14 relative. The series of the largest
// coefficients, 2^m |z|^m / (m + 1)!, has converged to round-off after at most 17 terms there.
GaussMarkovCoefficients gaussMarkovCoefficients(double z) {
  constexpr double kSeriesBelow = 0.25;
  GaussMarkovCoefficients c;
  if (std::abs(z) < kSeriesBelow) {
    // Term m of each series: z^m times  1/(m+1)!, 1/(m+2)!, 1/(m+3)!, 2^m/(m+1)!,
    // (2^(m+1) - 1)/(m+2)!, (2^(m+2) - m - 3)/(m+3)!, (2^(m+2) - 2)/(m+3)!.
    double zm = 1.0, two_m = 1.0;
    double f1 = 1.0, f2 = 0.5, f3 = 1.0 / 6.0;  // 1/(m+1)!, 1/(m+2)!, 1/(m+3)!
    double p1 = 0.0, p2 = 0.0, p3 = 0.0, q1 = 0.0, x0 = 0.0, x1 = 0.0, ps = 0.0;
    for (int m = 0; m < 30; ++m) {
      const double t1 = zm * f1, t2 = zm * f2, t3 = zm * f3;
      const double tq = two_m * t1;
      const double tx0 = (2.0 * two_m - 1.0) * t2;
      const double tx1 = (4.0 * two_m - m - 3.0) * t3;
      const double tps = (4.0 * two_m - 2.0) * t3;
      const double q1_old = q1, x1_old = x1, ps_old = ps;
      p1 += t1;
      p2 += t2;
      p3 += t3;
      q1 += tq;
      x0 += tx0;
      x1 += tx1;
      ps += tps;
      if (m > 0 && q1 == q1_old && x1 == x1_old && ps == ps_old) break;
      zm *= z;
      two_m *= 2.0;
      f1 *= 1.0 / (m + 2);
      f2 *= 1.0 / (m + 3);
      f3 *= 1.0 / (m + 4);
    }
    c.exp_z = 1.0 + z * p1;
    c.phi1 = p1;
    c.phi2 = p2;
    c.phi3 = p3;
    c.phi1_2z = q1;
    c.chi0 = x0;
    c.chi1 = x1;
    c.psi = ps;
    return c;
  }
  const double e1 = std::expm1(z);        // e^z - 1
  const double ez = std::exp(z);          // not 1 + e1: that loses e^z's relative precision for z << 0
  const double e2 = e1 * (e1 + 2.0);      // e^(2z) - 1
  const double z2 = z * z, z3 = z2 * z;
  c.exp_z = ez;
  c.phi1 = e1 / z;
  c.phi2 = (e1 - z) / z2;
  c.phi3 = (e1 - z - 0.5 * z2) / z3;
  c.phi1_2z = e2 / (2.0 * z);
  const double dphi = c.phi1_2z - c.phi1;  // phi1(2z) - phi1(z)
  c.chi0 = dphi / z;
  c.chi1 = dphi / z2 - (z * ez - e1) / z3;  // z e^z - e^z + 1
  c.psi = (c.phi1_2z - 2.0 * c.phi1 + 1.0) / z2;
  return c;
}

namespace {

// The pair's poles l1 > l2 > 0 (l1 + l2 = s, l1 l2 = p), the smaller one from the product (no
// cancellation).
struct SlipPairPoles {
  double l1, l2, dl;
};
SlipPairPoles slipPairPoles(double p, double s) {
  const double l1 = 0.5 * (s + std::sqrt(s * s - 4.0 * p)), l2 = p / l1;
  return {l1, l2, l1 - l2};
}

Eigen::Matrix2d slipPairPhi(const SlipPairPoles& z, double p, double dt) {
  const double m1 = std::expm1(-z.l1 * dt), m2 = std::expm1(-z.l2 * dt);  // e^(-l dt) - 1
  // Phi = T diag(e^(-l1 dt), e^(-l2 dt)) T^-1, T = [1 1; -l1 -l2], written around the identity.
  Eigen::Matrix2d Phi;
  Phi(0, 0) = 1.0 + (z.l1 * m2 - z.l2 * m1) / z.dl;
  Phi(0, 1) = (m2 - m1) / z.dl;
  Phi(1, 0) = -p * Phi(0, 1);
  Phi(1, 1) = 1.0 + (z.l1 * m1 - z.l2 * m2) / z.dl;
  return Phi;
}

}  // namespace

Eigen::Matrix2d slipPairTransition(double p, double s, double dt) { return slipPairPhi(slipPairPoles(p, s), p, dt); }

void slipPairDiscrete(double p, double s, double q, double dt, Eigen::Matrix2d& Phi, Eigen::Matrix2d& Qd) {
  const SlipPairPoles z = slipPairPoles(p, s);
  const double l1 = z.l1, l2 = z.l2, dl = z.dl;
  Phi = slipPairPhi(z, p, dt);
  // In the eigenbasis the noise enters as q g g^T, g = [-1, 1] / dl; Qd_u(i, j) = q g_i g_j I_ij with
  // I_ij = int_0^dt e^(-(l_i + l_j) u) du, and Qd = T Qd_u T^T.
  const auto integral = [dt](double l) { return -std::expm1(-l * dt) / l; };
  const double I11 = integral(2.0 * l1), I12 = integral(l1 + l2), I22 = integral(2.0 * l2);
  const double c = q / (dl * dl);
  Qd(0, 0) = c * (I11 - 2.0 * I12 + I22);
  Qd(0, 1) = Qd(1, 0) = c * (-l1 * I11 + (l1 + l2) * I12 - l2 * I22);
  Qd(1, 1) = c * (l1 * l1 * I11 - 2.0 * p * I12 + l2 * l2 * I22);
}

namespace {

using Mat9 = Eigen::Matrix<double, 9, 9>;
using Mat9r = Eigen::Matrix<double, 9, 9, Eigen::RowMajor>;
using Mat96r = Eigen::Matrix<double, 9, 6, Eigen::RowMajor>;
using Mat96 = Eigen::Matrix<double, 9, 6>;
using Vec9 = Eigen::Matrix<double, 9, 1>;

// The navigation block (V: velocity, A: attitude, -1: none) that sensor state j (index 9 + j)
// drives in the layout of N states (error_model.hpp).
template <int N>
constexpr int drivenBlock(int j) {
  using L = StateLayout<N>;
  const int i = 9 + j;
  const auto in = [i](StateBlock b) { return i >= b.index && i < b.end(); };
  if (in(L::kGyroDrift) || in(L::kGyroScale) || in(L::kGyroGSens) || in(L::kGyroMisalign) || in(L::kGyroWander)) return A;
  if (in(L::kAccelBias) || in(L::kAccelScale) || in(L::kAccelMisalign)) return V;
  return -1;
}

// The blocks of Phi and Qd that are not structurally zero (error_model.hpp), S = N - 9 sensor
// states (none for the nine-state filter).
//
// Layout: the left factor of every 9 x k product is row-major and the right one column-major, so
// Eigen's coefficient-based product (lazyProduct; its blocked GEMM costs more than it saves at
// these sizes) runs contiguous dot products. At the odd sizes 9 and 15, without AVX, that is about
// twice as fast as the column-major default.
template <int N>
struct DiscreteBlocks {
  static constexpr int S = N - 9;
  Eigen::Matrix<double, 9, N, Eigen::RowMajor> Phi_n;  // navigation rows of Phi: [Phi_nn Phi_ns]
  Eigen::Matrix<double, S, 1> phi_s;                   // diagonal of Phi_ss
  Mat9 Qd_nn;
  Eigen::Matrix<double, 9, S> Qd_ns;
  Eigen::Matrix<double, S, 1> qd_s;                    // diagonal of Qd_ss
  // The 19-state layout's slip pairs (error_model.hpp), per axis: Phi and Qd of (x, a).
  Eigen::Matrix2d slip_phi[2], slip_qd[2];
};

// The slip pair of axis i in layout N: its velocity and rate indices.
template <int N>
constexpr int slipPairState(int i, int which) {
  return StateLayout<N>::kSlip.index + i + 2 * which;
}

// Writes the slip pairs' 2 x 2 blocks of b into Phi and Qd, whose row and column 0 stand for
// state `first` (0 for N x N matrices, 9 for the sensor block alone).
template <int N, class Mat>
void placeSlipPairs(const DiscreteBlocks<N>& b, int first, Mat& Phi, Mat& Qd) {
  for (int i = 0; i < 2; ++i) {
    const int idx[2] = {slipPairState<N>(i, 0) - first, slipPairState<N>(i, 1) - first};
    for (int r = 0; r < 2; ++r)
      for (int c = 0; c < 2; ++c) {
        Phi(idx[r], idx[c]) = b.slip_phi[i](r, c);
        Qd(idx[r], idx[c]) = b.slip_qd[i](r, c);
      }
  }
}

template <int N>
void discreteBlocks(const Eigen::Matrix<double, N, N>& F, const Eigen::Matrix<double, N, N>& Qc, double dt,
                    DiscreteBlocks<N>& b, GaussMarkovCache* cache) {
  constexpr int S = N - 9;
  const Mat9 An = F.template topLeftCorner<9, 9>() * dt;
  const Mat9r An_r = An;
  Mat9r An2;
  An2.noalias() = An_r.lazyProduct(An);
  Mat9r An3;
  An3.noalias() = An2.lazyProduct(An);
  auto Phi_nn = b.Phi_n.template leftCols<9>();
  Phi_nn = An + 0.5 * An2 + (1.0 / 6.0) * An3;
  Phi_nn.diagonal().array() += 1.0;

  // Qn = blockdiag(0, Qvv, Qaa): C = Ann Qn and C2 = Ann^2 Qn have a zero position column block,
  // so only their velocity and attitude columns (C6, C26) are formed.
  const Eigen::Matrix3d Qvv = Qc.template block<3, 3>(V, V);
  const Eigen::Matrix3d Qaa = Qc.template block<3, 3>(A, A);
  Mat96r C6;
  C6.leftCols<3>().noalias() = An.middleCols<3>(V) * Qvv;
  C6.rightCols<3>().noalias() = An.middleCols<3>(A) * Qaa;
  Mat96 C26;
  C26.leftCols<3>().noalias() = An2.middleCols<3>(V) * Qvv;
  C26.rightCols<3>().noalias() = An2.middleCols<3>(A) * Qaa;
  // (A Qc A^T)_nn = Ann Qn Ann^T + Ans Qs Ans^T; the first term is C6 times the last six rows of
  // Ann^T.
  Mat9 E;
  E.noalias() = C6.lazyProduct(An_r.rightCols<6>().transpose());

  if constexpr (S > 0) {
    // Ans: each sensor column drives one 3-row navigation block (drivenBlock) or none; D and Qs are
    // diagonal, so each sensor column is handled on its own, with the Gauss-Markov coefficients
    // of its z = -dt / tau (error_model.hpp).
    const Eigen::Matrix<double, S, 1> d = F.diagonal().template tail<S>() * dt;
    const Eigen::Matrix<double, S, 1> q = Qc.diagonal().template tail<S>();
    GaussMarkovCache local;
    GaussMarkovCache& gm = cache ? *cache : local;
    if (!(gm.z.template head<S>().array() == d.array()).all()) {
      gm.z.template head<S>() = d;
      for (int j = 0; j < S; ++j) gm.c[j] = gaussMarkovCoefficients(d(j));
    }
    for (int j = 0; j < S; ++j) {
      const GaussMarkovCoefficients& c = gm.c[j];
      b.phi_s(j) = c.exp_z;
      b.qd_s(j) = q(j) * dt * c.phi1_2z;
      const int row = drivenBlock<N>(j);
      auto phi_col = b.Phi_n.col(9 + j);
      if (row < 0) {
        phi_col.setZero();
        b.Qd_ns.col(j).setZero();
        continue;
      }
      const Eigen::Vector3d ans = F.template block<3, 1>(row, 9 + j) * dt;
      Vec9 X1, X2;  // Ann Ans and Ann^2 Ans of this column
      X1.noalias() = An.middleCols<3>(row) * ans;
      X2.noalias() = An2.middleCols<3>(row) * ans;
      phi_col = X1 * c.phi2 + X2 * c.phi3;
      phi_col.template segment<3>(row) += ans * c.phi1;
      b.Qd_ns.col(j) = X1 * (q(j) * dt * c.chi1);
      b.Qd_ns.col(j).template segment<3>(row) += ans * (q(j) * dt * c.chi0);
      // 3 psi(z): the weight of Ans Qs Ans^T in Qd_nn relative to the series' 1/3.
      E.block<3, 3>(row, row).noalias() += (q(j) * 3.0 * c.psi) * ans * ans.transpose();
    }
    if constexpr (StateLayout<N>::kSlipOrder == 2)
      for (int i = 0; i < 2; ++i) {
        const int x = slipPairState<N>(i, 0), a = slipPairState<N>(i, 1);
        slipPairDiscrete(-F(a, x), -F(a, a), Qc(a, a), dt, b.slip_phi[i], b.slip_qd[i]);
      }
  }
  // Qd = [Qc + K + K^T + (A Qc A^T) / 3] dt with K = (A Qc) / 2 + (A^2 Qc) / 6: the dense formula
  // regrouped; K's position columns are zero.
  const Mat96 K6 = 0.5 * C6 + (1.0 / 6.0) * C26;
  b.Qd_nn = Qc.template topLeftCorner<9, 9>() + (1.0 / 3.0) * E;
  b.Qd_nn.template rightCols<6>() += K6;
  b.Qd_nn.template bottomRows<6>() += K6.transpose();
  b.Qd_nn *= dt;
}

// The sum of |x| over the entries that must be zero: 0 exactly when they all are (NaN and inf
// propagate, so such an F takes the dense path and shows its NaN there).
template <class Block>
double offStructure(const Block& blk) {
  return blk.cwiseAbs().sum();
}

template <class Block>
double offDiagonal(const Block& blk) {
  auto m = blk.eval();
  m.diagonal().setZero();
  return m.cwiseAbs().sum();
}

}  // namespace

template <int N>
bool hasFilterStructure(const Eigen::Matrix<double, N, N>& F, const Eigen::Matrix<double, N, N>& Qc) {
  constexpr int S = N - 9;
  // F: position rows see only position and velocity; Q: no position noise, no v-a coupling.
  double off = offStructure(F.template block<3, 3>(P, A)) + offStructure(Qc.template block<3, N>(P, 0)) +
               offStructure(Qc.template block<N, 3>(0, P)) + offStructure(Qc.template block<3, 3>(V, A)) +
               offStructure(Qc.template block<3, 3>(A, V));
  if constexpr (S > 0) {
    // Sensor rows: diagonal only (but for the slip pairs' couplings); sensor columns: only their
    // driven navigation block.
    Eigen::Matrix<double, S, S> F_ss = F.template block<S, S>(9, 9);
    if constexpr (StateLayout<N>::kSlipOrder == 2)
      for (int i = 0; i < 2; ++i) {
        const int x = slipPairState<N>(i, 0) - 9, a = slipPairState<N>(i, 1) - 9;
        // The pair's own entries; only distinct real poles keep its exact discretisation valid.
        const double p = -F_ss(a, x), sr = -F_ss(a, a);
        if (!(F_ss(x, a) == 1.0 && p > 0.0 && sr * sr > 4.05 * p && std::isfinite(sr)) || F_ss(x, x) != 0.0) off += 1.0;
        F_ss(x, a) = F_ss(a, x) = 0.0;
      }
    off += offStructure(F.template block<S, 9>(9, 0)) + offDiagonal(F_ss) +
           offStructure(Qc.template block<9, S>(0, 9)) + offStructure(Qc.template block<S, 9>(9, 0)) +
           offDiagonal(Qc.template block<S, S>(9, 9));
    for (int j = 0; j < S; ++j) {
      const int row = drivenBlock<N>(j);
      for (int r : {P, V, A})
        if (r != row) off += offStructure(F.template block<3, 1>(r, 9 + j));
    }
  }
  return off == 0.0;
}

template <int N>
void discretiseStructured(const Eigen::Matrix<double, N, N>& F, const Eigen::Matrix<double, N, N>& Qc, double dt,
                          Eigen::Matrix<double, N, N>& Phi, Eigen::Matrix<double, N, N>& Qd,
                          GaussMarkovCache* cache) {
  constexpr int S = N - 9;
  if (!hasFilterStructure<N>(F, Qc)) {
    discretise<N>(F, Qc, dt, Phi, Qd);
    return;
  }
  DiscreteBlocks<N> b;
  discreteBlocks<N>(F, Qc, dt, b, cache);
  Phi.setZero();
  Qd.setZero();
  Phi.template topRows<9>() = b.Phi_n;
  Qd.template topLeftCorner<9, 9>() = b.Qd_nn;
  if constexpr (S > 0) {
    Phi.template bottomRightCorner<S, S>().diagonal() = b.phi_s;
    Qd.template topRightCorner<9, S>() = b.Qd_ns;
    Qd.template bottomLeftCorner<S, 9>() = b.Qd_ns.transpose();
    Qd.template bottomRightCorner<S, S>().diagonal() = b.qd_s;
    if constexpr (StateLayout<N>::kSlipOrder == 2) placeSlipPairs<N>(b, 0, Phi, Qd);
  }
}

template <int N>
void propagateCovariance(const Eigen::Matrix<double, N, N>& F, const Eigen::Matrix<double, N, N>& Qc, double dt,
                         Eigen::Matrix<double, N, N>& P, GaussMarkovCache* cache) {
  constexpr int S = N - 9;
  using Mat = Eigen::Matrix<double, N, N>;
  if (!hasFilterStructure<N>(F, Qc)) {
    Mat Phi, Qd, PhiP;
    discretise<N>(F, Qc, dt, Phi, Qd);
    PhiP.noalias() = Phi * P;
    P.noalias() = PhiP * Phi.transpose();
    P += Qd;
    P = 0.5 * (P + P.transpose()).eval();
    return;
  }
  DiscreteBlocks<N> b;
  discreteBlocks<N>(F, Qc, dt, b, cache);
  // Only the navigation rows of Phi P are needed: (Phi P Phi^T)_nn = [Phi P]_n Phi_n^T,
  // (Phi P Phi^T)_ns = [Phi P]_ns Phi_ss, (Phi P Phi^T)_ss = Phi_ss P_ss Phi_ss.
  Eigen::Matrix<double, 9, N, Eigen::RowMajor> M;
  M.noalias() = b.Phi_n.lazyProduct(P);
  Mat9 Pnn = b.Qd_nn;
  Pnn.noalias() += M.lazyProduct(b.Phi_n.transpose());
  if constexpr (S > 0 && StateLayout<N>::kSlipOrder == 2) {
    // Phi_ss with the slip pairs' 2 x 2 blocks: small (10 x 10), so dense.
    Eigen::Matrix<double, S, S> Phi_ss = b.phi_s.asDiagonal(), Qd_ss = b.qd_s.asDiagonal();
    placeSlipPairs<N>(b, 9, Phi_ss, Qd_ss);
    const Eigen::Matrix<double, 9, S> Pns = M.template rightCols<S>() * Phi_ss.transpose() + b.Qd_ns;
    Eigen::Matrix<double, S, S> Pss = Phi_ss * P.template bottomRightCorner<S, S>() * Phi_ss.transpose() + Qd_ss;
    P.template topRightCorner<9, S>() = Pns;
    P.template bottomLeftCorner<S, 9>() = Pns.transpose();
    P.template bottomRightCorner<S, S>() = 0.5 * (Pss + Pss.transpose());
  } else if constexpr (S > 0) {
    const Eigen::Matrix<double, 9, S> Pns = M.template rightCols<S>() * b.phi_s.asDiagonal() + b.Qd_ns;
    Eigen::Matrix<double, S, S> Pss = b.phi_s.asDiagonal() * P.template bottomRightCorner<S, S>() * b.phi_s.asDiagonal();
    Pss.diagonal() += b.qd_s;
    P.template topRightCorner<9, S>() = Pns;
    P.template bottomLeftCorner<S, 9>() = Pns.transpose();
    P.template bottomRightCorner<S, S>() = 0.5 * (Pss + Pss.transpose());
  }
  P.template topLeftCorner<9, 9>() = 0.5 * (Pnn + Pnn.transpose());
}

#define NAV_ERROR_MODEL_INSTANTIATE(N)                                                                            \
  template bool hasFilterStructure<N>(const Eigen::Matrix<double, N, N>&, const Eigen::Matrix<double, N, N>&);    \
  template void discretiseStructured<N>(const Eigen::Matrix<double, N, N>&, const Eigen::Matrix<double, N, N>&,   \
                                        double, Eigen::Matrix<double, N, N>&, Eigen::Matrix<double, N, N>&,       \
                                        GaussMarkovCache*);                                                       \
  template void propagateCovariance<N>(const Eigen::Matrix<double, N, N>&, const Eigen::Matrix<double, N, N>&,    \
                                       double, Eigen::Matrix<double, N, N>&, GaussMarkovCache*);
NAV_ERROR_MODEL_INSTANTIATE(9)
NAV_ERROR_MODEL_INSTANTIATE(15)
NAV_ERROR_MODEL_INSTANTIATE(18)
NAV_ERROR_MODEL_INSTANTIATE(21)
NAV_ERROR_MODEL_INSTANTIATE(24)
NAV_ERROR_MODEL_INSTANTIATE(27)
NAV_ERROR_MODEL_INSTANTIATE(33)
NAV_ERROR_MODEL_INSTANTIATE(48)
NAV_ERROR_MODEL_INSTANTIATE(16)
NAV_ERROR_MODEL_INSTANTIATE(17)
NAV_ERROR_MODEL_INSTANTIATE(19)
#undef NAV_ERROR_MODEL_INSTANTIATE

}  // namespace nav
