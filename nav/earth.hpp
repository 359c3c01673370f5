// WGS-84 earth model for navigation in the local-level frame (l = east, north, up).
//
// Models: the WGS-84 ellipsoid (meridian radius M, prime-vertical radius N), Somigliana normal
// gravity with its second-order height dependence (NIMA TR8350.2 eq. 4-1 and 4-3), the Earth rate
// and the transport rate resolved in l. Position is geodetic latitude phi [rad], longitude lambda
// [rad] and ellipsoidal height h [m]. Everything is SI. Constants from ../shared/references.md
// (WGS-84 / GRS-80 normal gravity).
//
// The partial derivatives with respect to latitude and height are provided because the `full`
// error model (error_model.hpp) is the exact Jacobian of the mechanization's continuous dynamics.
#pragma once

#include <Eigen/Core>
#include <cmath>

namespace nav::earth {

inline constexpr double kA = 6378137.0;                  // semi-major axis [m]
inline constexpr double kF = 1.0 / 298.257223563;        // flattening [-]
inline constexpr double kB = kA * (1.0 - kF);            // semi-minor axis [m]
inline constexpr double kE2 = kF * (2.0 - kF);           // first eccentricity squared [-] (6.69437999014e-3)
inline constexpr double kOmegaIe = 7.292115e-5;          // Earth rotation rate [rad/s]
inline constexpr double kGm = 3.986004418e14;            // geocentric gravitational constant [m^3/s^2]
inline constexpr double kGammaE = 9.7803253359;          // normal gravity at the equator [m/s^2]
inline constexpr double kGammaP = 9.8321849378;          // normal gravity at the pole [m/s^2]
// Somigliana constant k = (b gamma_p - a gamma_e) / (a gamma_e).
inline constexpr double kSomiglianaK = (kB * kGammaP - kA * kGammaE) / (kA * kGammaE);
// m = omega^2 a^2 b / GM, used in the height dependence of normal gravity.
inline constexpr double kM = kOmegaIe * kOmegaIe * kA * kA * kB / kGm;

// Radii of curvature at latitude lat [rad] and their derivatives with respect to latitude.
struct Radii {
  double M;      // meridian radius of curvature [m]
  double N;      // prime-vertical radius of curvature [m]
  double dM_dlat;  // [m/rad]
  double dN_dlat;  // [m/rad]
};

// Sine and cosine of a latitude. The per-epoch quantities below (radii, gravity, Earth and
// transport rate) all need them; computing them once per latitude and sharing them is what keeps
// the mechanization and the error model cheap (each libm call costs as much as the rest of a radii
// evaluation).
struct LatTrig {
  double s;  // sin(lat)
  double c;  // cos(lat)
};

inline LatTrig latTrig(double lat) { return {std::sin(lat), std::cos(lat)}; }

// sin and cos of lat + d from those of lat. Within one IMU interval the latitude moves by well
// under 1e-3 rad; there the truncated series of cos d (to d^4) and sin d (to d^5) err by less
// than d^6 / 720 < 2e-21, far under the rounding of the angle sum itself (~1e-16); larger steps
// take libm.
inline LatTrig latTrigNear(const LatTrig& t, double lat, double d) {
  if (!(std::abs(d) < 1e-3)) return latTrig(lat + d);
  const double d2 = d * d;
  const double cd = 1.0 - d2 * (0.5 - d2 * (1.0 / 24.0));
  const double sd = d * (1.0 - d2 * ((1.0 / 6.0) - d2 * (1.0 / 120.0)));
  return {t.s * cd + t.c * sd, t.c * cd - t.s * sd};
}

inline Radii radii(const LatTrig& t) {
  const double s = t.s;
  const double c = t.c;
  const double w2 = 1.0 - kE2 * s * s;
  // One division for both radii (and their derivatives): 1/w, then powers of it.
  const double inv_w = 1.0 / std::sqrt(w2);
  const double inv_w2 = inv_w * inv_w;
  const double N = kA * inv_w;
  const double M = kA * (1.0 - kE2) * inv_w2 * inv_w;
  // d(w2)/dlat = -2 e2 s c
  const double dw2 = -2.0 * kE2 * s * c;
  const double dN = -0.5 * kA * dw2 * inv_w2 * inv_w;
  const double dM = -1.5 * kA * (1.0 - kE2) * dw2 * inv_w2 * inv_w2 * inv_w;
  return {M, N, dM, dN};
}

inline Radii radii(double lat) { return radii(latTrig(lat)); }

// Normal gravity magnitude [m/s^2] at lat [rad], h [m], with its partial derivatives.
struct Gravity {
  double g;
  double dg_dlat;  // [m/s^2/rad]
  double dg_dh;    // [1/s^2]
};

inline Gravity normalGravity(const LatTrig& t, double h) {
  const double s2 = t.s * t.s;
  const double ds2 = 2.0 * t.s * t.c;
  const double den = std::sqrt(1.0 - kE2 * s2);
  const double g0 = kGammaE * (1.0 + kSomiglianaK * s2) / den;
  const double dg0 = kGammaE * (kSomiglianaK * ds2 / den + (1.0 + kSomiglianaK * s2) * 0.5 * kE2 * ds2 / (den * den * den));
  // Height dependence to second order (TR8350.2 eq. 4-3).
  const double c1 = 2.0 / kA * (1.0 + kF + kM - 2.0 * kF * s2);
  const double c2 = 3.0 / (kA * kA);
  const double hf = 1.0 - c1 * h + c2 * h * h;
  const double dhf_dlat = 2.0 / kA * 2.0 * kF * ds2 * h;
  return {g0 * hf, dg0 * hf + g0 * dhf_dlat, g0 * (-c1 + 2.0 * c2 * h)};
}

inline Gravity normalGravity(double lat, double h) { return normalGravity(latTrig(lat), h); }

// Earth rate resolved in l: omega_ie_l = [0, w cos(lat), w sin(lat)] [rad/s].
inline Eigen::Vector3d omegaIeL(const LatTrig& t) { return {0.0, kOmegaIe * t.c, kOmegaIe * t.s}; }
inline Eigen::Vector3d omegaIeL(double lat) { return omegaIeL(latTrig(lat)); }

// Transport rate resolved in l: rotation of l with respect to the Earth caused by moving over
// the curved ellipsoid, omega_el_l = [-vN/(M+h), vE/(N+h), vE tan(lat)/(N+h)] [rad/s].
inline Eigen::Vector3d omegaElL(double lat, double h, const Radii& r, const Eigen::Vector3d& v_l) {
  return {-v_l.y() / (r.M + h), v_l.x() / (r.N + h), v_l.x() * std::tan(lat) / (r.N + h)};
}
// The same with tan(lat) = sin / cos from shared trigonometry.
inline Eigen::Vector3d omegaElL(const LatTrig& t, double h, const Radii& r, const Eigen::Vector3d& v_l) {
  const double inv_Nh = 1.0 / (r.N + h);
  return {-v_l.y() / (r.M + h), v_l.x() * inv_Nh, v_l.x() * (t.s / t.c) * inv_Nh};
}

// d(omega_el_l) / d(v_l), the transport rate's velocity Jacobian, from M + h, N + h and tan(lat)
// (the callers' own, so each keeps its arithmetic): rows E, N, U of omegaElL above.
inline Eigen::Matrix3d omegaElVelocityJacobian(double Mh, double Nh, double tan_lat) {
  Eigen::Matrix3d W_v = Eigen::Matrix3d::Zero();
  W_v(0, 1) = -1.0 / Mh;
  W_v(1, 0) = 1.0 / Nh;
  W_v(2, 0) = tan_lat / Nh;
  return W_v;
}

// Converts a small local east/north/up displacement [m] into geodetic increments
// [dlat rad, dlon rad, dh m] at the given position.
// Metres per unit of the error state's position rows lat, lon, h: (M + h, (N + h) cos lat, 1).
inline Eigen::Vector3d metresPerPositionUnit(double lat, double h, const Radii& r) {
  return {r.M + h, (r.N + h) * std::cos(lat), 1.0};
}

inline Eigen::Vector3d enuToGeodeticDelta(double lat, double h, const Radii& r, const Eigen::Vector3d& d_enu) {
  return {d_enu.y() / (r.M + h), d_enu.x() / ((r.N + h) * std::cos(lat)), d_enu.z()};
}

// Earth-centred Earth-fixed position [m] of a geodetic point.
inline Eigen::Vector3d geodeticToEcef(double lat, double lon, double h) {
  const Radii r = radii(lat);
  const double c = std::cos(lat);
  return {(r.N + h) * c * std::cos(lon), (r.N + h) * c * std::sin(lon), (r.N * (1.0 - kE2) + h) * std::sin(lat)};
}

// Rotation from the e-frame (ECEF) to the l-frame (ENU) at lat, lon: v_l = R_le * v_e.
inline Eigen::Matrix3d rotationLe(double lat, double lon) {
  const double sl = std::sin(lat), cl = std::cos(lat), so = std::sin(lon), co = std::cos(lon);
  Eigen::Matrix3d R;
  R << -so, co, 0.0,
       -sl * co, -sl * so, cl,
       cl * co, cl * so, sl;
  return R;
}

// East/north/up offset [m] of point b from point a (through ECEF, exact for any distance,
// expressed in a's l-frame).
inline Eigen::Vector3d enuOffset(double lat_a, double lon_a, double h_a, double lat_b, double lon_b, double h_b) {
  return rotationLe(lat_a, lon_a) * (geodeticToEcef(lat_b, lon_b, h_b) - geodeticToEcef(lat_a, lon_a, h_a));
}

}  // namespace nav::earth
