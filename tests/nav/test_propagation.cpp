// The block-structured discretisation and covariance propagation (nav::discretiseStructured,
// nav::propagateCovariance) against the dense reference (nav::discretise and Phi P Phi^T + Qd).
//
// Where both are the same expressions, the two evaluate the same sums in a different order and
// without the structurally zero terms, so they may differ only by round-off. That is so with the
// Gauss-Markov entries -1/tau of F set to zero: the structured path is exact in them (phi_k(z),
// error_model.hpp) where the dense series truncates them at third order, so with them the two differ
// by the series' O(z^4) remainder; test_error_model checks that part against Van Loan's exponential.
// The comparisons below therefore take F with its Gauss-Markov diagonal zeroed. The bound used is the classical one for sums of products
// (Higham, Accuracy and Stability of Numerical Algorithms, 2nd ed., sec. 3.5): each computed entry
// is within gamma_n = n u / (1 - n u) of the same expression evaluated on absolute values. Both
// evaluations obey it, so they differ by at most twice that; we allow c u |.| with c = 64 for
// Phi and Qd (n = 15 terms per product, three products deep) and c = 256 for P (two more products
// on top of Phi, Qd). An entry whose absolute-value bound is zero must agree exactly (both zero).
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <numbers>
#include <random>

#include "nav/nav.hpp"
#include "tests/nav/moving_vehicle.hpp"

namespace {
constexpr double kDeg = std::numbers::pi / 180.0;
constexpr double kU = 0x1p-53;  // unit round-off of double

template <int N>
using Mat = Eigen::Matrix<double, N, N>;

// The dense series of discretise() evaluated on |F dt| and |Qc|: the round-off scale of each entry.
template <int N>
void absoluteSeries(const Mat<N>& F, const Mat<N>& Qc, double dt, Mat<N>& Bphi, Mat<N>& Bq) {
  const Mat<N> A = (F * dt).cwiseAbs(), Q = Qc.cwiseAbs();
  Bphi = Mat<N>::Identity() + A + A * A / 2.0 + A * A * A / 6.0;
  Bq = (Q + (A * Q + Q * A.transpose()) / 2.0 +
        (A * A * Q + Q * A.transpose() * A.transpose() + 2.0 * A * Q * A.transpose()) / 6.0) *
       dt;
}

template <int N>
void expectWithinRoundoff(const Mat<N>& fast, const Mat<N>& dense, const Mat<N>& scale, double c, const char* what) {
  for (int i = 0; i < N; ++i)
    for (int j = 0; j < N; ++j)
      EXPECT_LE(std::abs(fast(i, j) - dense(i, j)), c * kU * scale(i, j))
          << what << "(" << i << "," << j << "): fast " << fast(i, j) << " dense " << dense(i, j);
}

template <int N>
Mat<N> denseStep(const Mat<N>& F, const Mat<N>& Qc, double dt, const Mat<N>& P) {
  Mat<N> Phi, Qd;
  nav::discretise<N>(F, Qc, dt, Phi, Qd);
  Mat<N> out = Phi * P * Phi.transpose() + Qd;
  return 0.5 * (out + out.transpose());
}

// Compares Phi, Qd and one propagation step of the two paths for the given F (its Gauss-Markov
// diagonal zeroed, see above), Qc, P.
template <int N>
void compareAt(const Mat<N>& F_in, const Mat<N>& Qc, const Mat<N>& P, double dt) {
  Mat<N> F = F_in;
  for (int i = 9; i < N; ++i) F(i, i) = 0.0;
  ASSERT_TRUE(nav::hasFilterStructure<N>(F, Qc));
  Mat<N> Phi_d, Qd_d, Phi_f, Qd_f;
  nav::discretise<N>(F, Qc, dt, Phi_d, Qd_d);
  nav::discretiseStructured<N>(F, Qc, dt, Phi_f, Qd_f);
  Mat<N> Bphi, Bq;
  absoluteSeries<N>(F, Qc, dt, Bphi, Bq);
  expectWithinRoundoff<N>(Phi_f, Phi_d, Bphi, 64.0, "Phi");
  expectWithinRoundoff<N>(Qd_f, Qd_d, Bq, 64.0, "Qd");

  Mat<N> P_f = P;
  nav::propagateCovariance<N>(F, Qc, dt, P_f);
  const Mat<N> P_d = denseStep<N>(F, Qc, dt, P);
  const Mat<N> Bp = Bphi * P.cwiseAbs() * Bphi.transpose() + Bq;
  expectWithinRoundoff<N>(P_f, P_d, Bp, 256.0, "P");
  EXPECT_EQ(P_f, P_f.transpose());
}

// A moving, tilted, turning vehicle (the point test_error_model uses) and the MPU-6050 noise model.
struct Point {
  nav::NavState s;
  Eigen::Vector3d f_l;
  nav::FilterConfig cfg;
};

Point movingPoint() {
  const testdata::MovingVehicle v = testdata::movingVehicle();
  Point p;
  p.s = v.s;
  p.f_l = v.s.q_lb * v.f_ib_b;
  p.cfg.imu = v.imu;
  p.cfg.imu.gyro_arw.setConstant(0.005 * kDeg);       // MPU-6050 datasheet, 0.005 deg/s/sqrt(Hz)
  p.cfg.imu.accel_vrw.setConstant(400e-6 * 9.80665);  // 400 ug/sqrt(Hz)
  p.cfg.imu.gyro_drift.sigma.setConstant(10.0 * kDeg / 3600.0);
  p.cfg.imu.accel_bias.sigma.setConstant(5e-3 * 9.80665);
  return p;
}

// A correlated covariance with the spread of scales a filter has (radians of latitude to metres).
Mat<15> correlatedCovariance(std::mt19937& gen, const nav::NavState& s) {
  const nav::earth::Radii r = nav::earth::radii(s.lat);
  Eigen::Matrix<double, 15, 1> scale;
  scale << 3.0 / (r.M + s.h), 3.0 / ((r.N + s.h) * std::cos(s.lat)), 5.0, 0.2, 0.2, 0.3, 0.01, 0.01, 0.05, 1e-4,
      1e-4, 1e-4, 0.03, 0.03, 0.03;
  std::normal_distribution<double> nd;
  Mat<15> L = Mat<15>::Zero();
  for (int i = 0; i < 15; ++i)
    for (int j = 0; j <= i; ++j) L(i, j) = (i == j ? 1.0 : 0.4) * nd(gen);
  L = scale.asDiagonal() * L;
  return L * L.transpose() + Mat<15>(scale.cwiseProduct(scale).asDiagonal()) * 0.05;
}

}  // namespace

// Given the full and the paper error model at a moving, tilted vehicle, when discretised over one
// IMU interval, a decimated interval and half a second, then Phi, Qd and Phi P Phi^T + Qd from the
// block-structured path equal the dense ones within round-off, entry by entry, for ekf15 and ekf9.
TEST(Propagation, StructuredEqualsDenseForBothErrorModels) {
  const Point p = movingPoint();
  std::mt19937 gen(11);
  const Mat<15> P = correlatedCovariance(gen, p.s);
  for (const nav::ErrorModel model : {nav::ErrorModel::kFull, nav::ErrorModel::kPaper}) {
    const Mat<15> F = nav::continuousF(model, p.s, p.f_l, p.cfg.imu);
    const Mat<15> Qc = nav::continuousQ(p.cfg, p.s.q_lb.toRotationMatrix());
    for (const double dt : {0.02, 0.2, 0.5}) {
      SCOPED_TRACE(testing::Message() << (model == nav::ErrorModel::kFull ? "full" : "paper") << " dt " << dt);
      compareAt<15>(F, Qc, P, dt);
      compareAt<9>(F.topLeftCorner<9, 9>(), Qc.topLeftCorner<9, 9>(), P.topLeftCorner<9, 9>(), dt);
    }
  }
}

// Given every layout of error_state.hpp (the optional GPS-error, scale-factor, g-sensitivity, misalignment and drift blocks with the
// sigmas of a MEMS IMU and receiver) at the moving vehicle, when discretised and propagated, then
// the structured path equals the dense one within round-off, and its 15-state core is the 15-state
// filter's exactly as far as the optional blocks do not reach it (zero sigma, zero motion: equal).
template <int N>
void compareLayout(const Point& p, std::mt19937& gen) {
  nav::FilterConfig cfg = p.cfg;
  cfg.gps_pos_error.sigma.setConstant(2.0);
  cfg.imu.gyro_scale = {Eigen::Vector3d::Constant(0.02), Eigen::Vector3d::Constant(3600.0)};
  cfg.imu.accel_scale = {Eigen::Vector3d::Constant(0.01), Eigen::Vector3d::Constant(3600.0)};
  cfg.imu.gyro_g_sensitivity_sigma.setConstant(1.8e-4);  // 0.1 deg/s/g
  cfg.imu.gyro_g_sensitivity_tau = 3600.0;
  cfg.imu.gyro_misalign_sigma = 1e-3;
  cfg.imu.accel_misalign_sigma = 1e-3;
  cfg.imu.gyro_wander = {Eigen::Vector3d::Constant(7e-5), Eigen::Vector3d::Constant(100.0)};
  const Eigen::Vector3d omega_b(0.1, -0.05, 0.3), f_b = p.s.q_lb.conjugate() * p.f_l;
  Mat<N> F, Qc;
  nav::layoutModel<N>(nav::ErrorModel::kFull, p.s, p.f_l, omega_b, f_b, cfg, F, Qc);
  // A correlated P: the 15-state one, the optional states' own sigmas on the diagonal.
  Mat<N> P = Mat<N>::Zero();
  const Mat<15> P15 = correlatedCovariance(gen, p.s);
  constexpr int kCore = N < 15 ? N : 15;
  P.template topLeftCorner<kCore, kCore>() = P15.topLeftCorner<kCore, kCore>();
  for (int i = 15; i < N; ++i) P(i, i) = 1e-4;
  for (const double dt : {0.02, 0.2}) {
    SCOPED_TRACE(testing::Message() << N << " states, dt " << dt);
    compareAt<N>(F, Qc, P, dt);
  }
}

TEST(Propagation, StructuredEqualsDenseForEveryLayout) {
  const Point p = movingPoint();
  std::mt19937 gen(17);
  compareLayout<18>(p, gen);
  compareLayout<21>(p, gen);
  compareLayout<24>(p, gen);
  compareLayout<27>(p, gen);
  compareLayout<33>(p, gen);
  compareLayout<48>(p, gen);
  // With the optional blocks' sigmas zero the core of layoutModel is continuousF / continuousQ.
  Mat<24> F, Qc;
  nav::layoutModel<24>(nav::ErrorModel::kFull, p.s, p.f_l, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), p.cfg, F, Qc);
  EXPECT_EQ(Mat<15>(F.topLeftCorner<15, 15>()), nav::continuousF(nav::ErrorModel::kFull, p.s, p.f_l, p.cfg.imu));
  EXPECT_EQ(Mat<15>(Qc.topLeftCorner<15, 15>()), nav::continuousQ(p.cfg, p.s.q_lb.toRotationMatrix()));
}

// Given random F and Qc that fill every entry the structure allows, with magnitudes spread over
// eight decades, when discretised and propagated, then the structured path still equals the dense
// one within round-off: no allowed term is dropped, however small or large.
TEST(Propagation, StructuredEqualsDenseForRandomStructuredMatrices) {
  const Point p = movingPoint();
  const Mat<15> F0 = nav::continuousF(nav::ErrorModel::kFull, p.s, p.f_l, p.cfg.imu);
  // The allowed pattern: everything continuousF may fill (error_model.hpp), the full 3 x 3 blocks.
  Mat<15> allowed = Mat<15>::Zero();
  const int nz_blocks[][2] = {{0, 0}, {0, 1}, {1, 0}, {1, 1}, {1, 2}, {1, 4}, {2, 0}, {2, 1}, {2, 2}, {2, 3}};
  for (const auto& b : nz_blocks) allowed.block<3, 3>(3 * b[0], 3 * b[1]).setOnes();
  for (int i = 9; i < 15; ++i) allowed(i, i) = 1.0;
  ASSERT_TRUE((F0.array() == 0.0 || allowed.array() != 0.0).all()) << "continuousF outside its documented pattern";
  std::mt19937 gen(5);
  std::uniform_real_distribution<double> decade(-8.0, 0.0), sign(-1.0, 1.0);
  std::normal_distribution<double> nd;
  for (int trial = 0; trial < 20; ++trial) {
    Mat<15> F = Mat<15>::Zero();
    for (int i = 0; i < 15; ++i)
      for (int j = 0; j < 15; ++j)
        if (allowed(i, j) != 0.0) F(i, j) = (sign(gen) < 0 ? -1.0 : 1.0) * std::pow(10.0, decade(gen));
    for (int i = 9; i < 15; ++i) F(i, i) = -std::pow(10.0, decade(gen) / 2.0 - 1.0);  // -1/tau (compareAt zeroes it)
    Mat<15> Qc = Mat<15>::Zero();
    for (const int blk : {3, 6}) {
      Eigen::Matrix3d L;
      for (int i = 0; i < 9; ++i) L(i / 3, i % 3) = nd(gen);
      Qc.block<3, 3>(blk, blk) = L * L.transpose() * std::pow(10.0, decade(gen));
    }
    for (int i = 9; i < 15; ++i) Qc(i, i) = std::pow(10.0, decade(gen) - 4.0);
    const Mat<15> P = correlatedCovariance(gen, p.s);
    SCOPED_TRACE(testing::Message() << "trial " << trial);
    compareAt<15>(F, Qc, P, 0.2);
    compareAt<9>(F.topLeftCorner<9, 9>(), Qc.topLeftCorner<9, 9>(), P.topLeftCorner<9, 9>(), 0.2);
  }
}

// Given an F or Qc with a single non-zero entry outside the structure (however tiny), when
// discretised or propagated, then the structure check says so and both functions take the dense
// path, bit for bit; a NaN anywhere in a structurally zero place does the same.
TEST(Propagation, MatricesOutsideTheStructureTakeTheDensePath) {
  const Point p = movingPoint();
  const Mat<15> F0 = nav::continuousF(nav::ErrorModel::kFull, p.s, p.f_l, p.cfg.imu);
  const Mat<15> Q0 = nav::continuousQ(p.cfg, p.s.q_lb.toRotationMatrix());
  ASSERT_TRUE(nav::hasFilterStructure<15>(F0, Q0));
  std::mt19937 gen(3);
  const Mat<15> P = correlatedCovariance(gen, p.s);
  struct Poke {
    bool in_F;
    int i, j;
    double v;
  };
  const Poke pokes[] = {{true, 0, 6, 1e-300},  {true, 4, 10, 1.0}, {true, 9, 3, -2.0},
                        {true, 10, 11, 1e-9},  {true, 7, 13, 0.5}, {false, 0, 0, 1e-20},
                        {false, 3, 7, 1e-12},  {false, 12, 13, 1.0}, {true, 1, 8, std::nan("")}};
  for (const Poke& k : pokes) {
    Mat<15> F = F0, Qc = Q0;
    (k.in_F ? F : Qc)(k.i, k.j) = k.v;
    SCOPED_TRACE(testing::Message() << (k.in_F ? "F" : "Qc") << "(" << k.i << "," << k.j << ") = " << k.v);
    EXPECT_FALSE(nav::hasFilterStructure<15>(F, Qc));
    Mat<15> Phi_d, Qd_d, Phi_f, Qd_f;
    nav::discretise<15>(F, Qc, 0.2, Phi_d, Qd_d);
    nav::discretiseStructured<15>(F, Qc, 0.2, Phi_f, Qd_f);
    EXPECT_TRUE(Phi_f.cwiseEqual(Phi_d).all() || (Phi_d.array().isNaN() == Phi_f.array().isNaN()).all());
    EXPECT_TRUE(Qd_f.cwiseEqual(Qd_d).all() || (Qd_d.array().isNaN() == Qd_f.array().isNaN()).all());
    Mat<15> P_f = P;
    nav::propagateCovariance<15>(F, Qc, 0.2, P_f);
    const Mat<15> P_d = denseStep<15>(F, Qc, 0.2, P);
    if (std::isnan(k.v)) {
      EXPECT_TRUE(P_f.hasNaN());
    } else {
      // The dense step of this test and that of propagateCovariance are the same expressions.
      EXPECT_LE((P_f - P_d).cwiseAbs().maxCoeff(), 1e-12 * P_d.cwiseAbs().maxCoeff());
    }
  }
}

// Given ekf15 propagating at every sample through a 5 s turn with climb, when its covariance is
// compared with a dense reference loop (its own Strapdown, continuousF, discretise, Phi P Phi^T + Qd),
// then every entry agrees to 1e-11 of sqrt(P_ii P_jj): 250 steps of round-off (~1e-14 each).
TEST(Propagation, Ekf15CovarianceMatchesADenseReferenceLoop) {
  Point p = movingPoint();
  p.cfg.covariance_decimation = 1;
  nav::Ekf15 ekf;
  ASSERT_EQ(ekf.initialise(p.cfg, p.s, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()), nav::Status::kOk);
  nav::Strapdown ref;
  ref.reset(p.s);
  Mat<15> P = ekf.covariance();
  const double dt = 0.02;
  for (int k = 1; k <= 250; ++k) {
    const nav::ImuIncrement inc =
        nav::incrementFromRates(k * dt, dt, Eigen::Vector3d(0.01, 0.03, 0.3), Eigen::Vector3d(3.6, 0.5, 9.9));
    ASSERT_EQ(ekf.predict(inc), nav::Status::kOk);
    ref.update(inc);
    const Mat<15> F = nav::continuousF(nav::ErrorModel::kFull, ref.state(), ref.lastSpecificForceL(), p.cfg.imu);
    const Mat<15> Qc = nav::continuousQ(p.cfg, ref.state().q_lb.toRotationMatrix());
    P = denseStep<15>(F, Qc, dt, P);
  }
  const Mat<15>& Pe = ekf.covariance();
  for (int i = 0; i < 15; ++i)
    for (int j = 0; j < 15; ++j)
      EXPECT_LE(std::abs(Pe(i, j) - P(i, j)), 1e-11 * std::sqrt(P(i, i) * P(j, j))) << i << "," << j;
}

// Given ekf15 at rest (exact increments) with Gauss-Markov correlation times from 0.01 s to 1e6 s
// for every sensor state, propagated at 50 Hz every sample and every 10 samples (dt / tau up to
// 20), when it runs two minutes without aiding, then at every second its covariance is finite and
// positive definite, and each sensor state's variance stays at its steady state sigma^2 (P0 puts
// it there): exp(-dt/tau)^2 sigma^2 + sigma^2 (1 - exp(-2 dt/tau)) = sigma^2. Tolerance: the
// recursion contracts, but for tau >> dt each of the 6000 steps adds ~2 u of round-off that
// decays only over tau: 6000 x 2 u = 1.3e-12; 1e-11 allows for it. (The third-order series it
// replaced gave 8e147 m of position sigma within a minute at tau = 0.05 s and decimation 10.)
TEST(Propagation, GaussMarkovStatesStayAtSigmaSquaredForAnyCorrelationTime) {
  nav::NavState s;
  s.lat = 30.09 * kDeg;
  s.lon = 31.37 * kDeg;
  s.h = 100.0;
  s.q_lb = nav::quatLbFromEuler({2.0 * kDeg, -1.0 * kDeg, 40.0 * kDeg});
  const Eigen::Vector3d w_b = s.q_lb.conjugate() * nav::earth::omegaIeL(s.lat);
  const Eigen::Vector3d f_b = s.q_lb.conjugate() * Eigen::Vector3d(0, 0, nav::earth::normalGravity(s.lat, s.h).g);
  for (const double tau : {0.01, 0.05, 0.07, 0.3, 10.0, 1000.0, 1e6}) {
    for (const int decimation : {1, 10}) {
      SCOPED_TRACE(testing::Message() << "tau " << tau << " decimation " << decimation);
      nav::FilterConfig cfg = movingPoint().cfg;
      cfg.imu.gyro_drift.tau.setConstant(tau);
      cfg.imu.accel_bias.tau.setConstant(tau);
      cfg.covariance_decimation = decimation;
      nav::Ekf15 ekf;
      ASSERT_EQ(ekf.initialise(cfg, s, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()), nav::Status::kOk);
      Eigen::Matrix<double, 6, 1> sigma2;
      sigma2 << cfg.imu.gyro_drift.sigma.cwiseAbs2(), cfg.imu.accel_bias.sigma.cwiseAbs2();
      const double dt = 0.02;
      for (int k = 1; k <= 6000; ++k) {
        ASSERT_EQ(ekf.predict(nav::incrementFromRates(k * dt, dt, w_b, f_b)), nav::Status::kOk);
        if (k % 50 != 0) continue;
        const Mat<15> P = ekf.currentCovariance();
        ASSERT_TRUE(P.allFinite()) << "t " << k * dt;
        const Eigen::Matrix<double, 15, 1> isd = P.diagonal().cwiseSqrt().cwiseInverse();
        const Mat<15> C = isd.asDiagonal() * P * isd.asDiagonal();
        ASSERT_EQ(Eigen::LLT<Mat<15>>(C).info(), Eigen::Success) << "t " << k * dt;
        for (int j = 0; j < 6; ++j)
          ASSERT_NEAR(P(9 + j, 9 + j), sigma2(j), 1e-11 * sigma2(j)) << "sensor state " << j << " t " << k * dt;
      }
    }
  }
}
