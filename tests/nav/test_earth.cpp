// Given the WGS-84 model, when evaluated at reference points, then it matches the published values.
#include <gtest/gtest.h>

#include <numbers>

#include "nav/earth.hpp"

namespace {
constexpr double kDeg = std::numbers::pi / 180.0;
}

TEST(Earth, NormalGravityAtEquatorAndPoleMatchesSomigliana) {
  // NIMA TR8350.2 table 3.4: gamma_e = 9.7803253359, gamma_p = 9.8321849378 m/s^2.
  EXPECT_NEAR(nav::earth::normalGravity(0.0, 0.0).g, 9.7803253359, 1e-10);
  EXPECT_NEAR(nav::earth::normalGravity(90.0 * kDeg, 0.0).g, 9.8321849378, 1e-9);
}

TEST(Earth, NormalGravityAt45DegAndHeightDecreasesAsFreeAirGradient) {
  // Somigliana closed form with the WGS-84 constants at 45 deg: 9.8061977693 m/s^2 (evaluated
  // independently in double precision); free-air gradient at 45 deg ~ -3.086e-6 s^-2.
  EXPECT_NEAR(nav::earth::normalGravity(45.0 * kDeg, 0.0).g, 9.8061977693, 1e-9);
  const auto g = nav::earth::normalGravity(45.0 * kDeg, 0.0);
  EXPECT_NEAR(g.dg_dh, -3.086e-6, 0.005e-6);
  const double dg1000 = nav::earth::normalGravity(45.0 * kDeg, 1000.0).g - g.g;
  EXPECT_NEAR(dg1000, -3.086e-3, 0.005e-3);
}

TEST(Earth, RadiiAtThePapersLatitude) {
  // At 30.093283 deg: N = a / sqrt(1 - e2 sin^2) = 6383511.123 m, M = a (1 - e2) / w^3 = 6351467.265 m
  // (evaluated independently from the WGS-84 defining constants).
  const auto r = nav::earth::radii(30.093283 * kDeg);
  EXPECT_NEAR(r.N, 6383511.123, 1e-3);
  EXPECT_NEAR(r.M, 6351467.265, 1e-3);
  // Equator and pole: N(0) = a, M(0) = a (1 - e2), N(90) = M(90) = a^2 / b.
  EXPECT_NEAR(nav::earth::radii(0.0).N, 6378137.0, 1e-6);
  EXPECT_NEAR(nav::earth::radii(0.0).M, 6335439.327, 1e-3);
  EXPECT_NEAR(nav::earth::radii(90.0 * kDeg).N, 6399593.626, 1e-3);
  EXPECT_NEAR(nav::earth::radii(90.0 * kDeg).M, 6399593.626, 1e-3);
}

TEST(Earth, RadiusAndGravityDerivativesMatchCentralDifferences) {
  const double lat = 30.09 * kDeg, h = 100.0, d = 1e-6;
  const auto r = nav::earth::radii(lat);
  EXPECT_NEAR(r.dM_dlat, (nav::earth::radii(lat + d).M - nav::earth::radii(lat - d).M) / (2 * d), 1e-3);
  EXPECT_NEAR(r.dN_dlat, (nav::earth::radii(lat + d).N - nav::earth::radii(lat - d).N) / (2 * d), 1e-3);
  const auto g = nav::earth::normalGravity(lat, h);
  EXPECT_NEAR(g.dg_dlat, (nav::earth::normalGravity(lat + d, h).g - nav::earth::normalGravity(lat - d, h).g) / (2 * d), 1e-7);
  EXPECT_NEAR(g.dg_dh, (nav::earth::normalGravity(lat, h + 1).g - nav::earth::normalGravity(lat, h - 1).g) / 2, 1e-10);
}

TEST(Earth, EarthRateInLocalLevel) {
  const auto w = nav::earth::omegaIeL(30.0 * kDeg);
  EXPECT_DOUBLE_EQ(w.x(), 0.0);
  EXPECT_NEAR(w.y(), 7.292115e-5 * std::sqrt(3.0) / 2.0, 1e-18);
  EXPECT_NEAR(w.z(), 7.292115e-5 * 0.5, 1e-18);
}
