// Shared math used by the MSCKF: SO(3), IMU integration, gyro prediction,
// inverse-depth triangulation, null-space projection.
#include <crvios/common/geometry/nullspace.hpp>
#include <crvios/core/geometry/so3.hpp>
#include <crvios/common/imu/propagation.hpp>
#include <crvios/common/imu/static_init.hpp>
#include <crvios/common/triangulation/inverse_depth.hpp>

#include <doctest/doctest.h>

#include <cmath>
#include <limits>
#include <random>

#include "sim_harness.hpp"

using namespace crvios::common;
using namespace crvios::core;

TEST_CASE("so3: exp and log are inverse, including tiny angles and near pi") {
  std::mt19937 rng(3);
  std::normal_distribution<double> N(0.0, 1.0);
  for (double scale : {1e-12, 1e-9, 1e-6, 1e-3, 0.5, 2.0, 3.1}) {
    for (int k = 0; k < 20; ++k) {
      Eigen::Vector3d axis(N(rng), N(rng), N(rng));
      const Eigen::Vector3d phi = axis.normalized() * scale;
      const Eigen::Vector3d back = log_so3(exp_so3(phi));
      CHECK((back - phi).norm() <= 1e-10 * std::max(1.0, scale));
      CHECK((exp_quat(phi).toRotationMatrix() - exp_so3(phi)).norm() < 1e-12);
      CHECK((exp_so3(phi) - Eigen::AngleAxisd(scale, axis.normalized()).toRotationMatrix()).norm() < 1e-12);
    }
  }
  // Exactly pi: log has norm pi.
  CHECK(log_so3(exp_so3(Eigen::Vector3d(0, 0, M_PI))).norm() == doctest::Approx(M_PI).epsilon(1e-9));
  CHECK((vee(skew(Eigen::Vector3d(1, 2, 3))) - Eigen::Vector3d(1, 2, 3)).norm() == 0.0);
}

TEST_CASE("so3: right Jacobian matches finite differences") {
  const Eigen::Vector3d phi(0.3, -0.5, 0.2);
  const Eigen::Matrix3d Jr = right_jacobian(phi);
  for (int i = 0; i < 3; ++i) {
    Eigen::Vector3d d = Eigen::Vector3d::Zero();
    d[i] = 1e-6;
    const Eigen::Vector3d col = log_so3(exp_so3(phi).transpose() * exp_so3(phi + d)) / 1e-6;
    CHECK((col - Jr.col(i)).norm() < 1e-5);
  }
  CHECK((right_jacobian_inverse(phi) * Jr - Eigen::Matrix3d::Identity()).norm() < 1e-12);
  const Eigen::Quaterniond q = gravity_aligned_rotation(Eigen::Vector3d(0.3, 9.7, -0.5));
  CHECK((q * Eigen::Vector3d(0.3, 9.7, -0.5).normalized() - Eigen::Vector3d::UnitZ()).norm() < 1e-12);
  CHECK(std::abs(yaw_of(q.toRotationMatrix())) < 1e-12);
}

TEST_CASE("imu: integrating exact IMU reproduces the trajectory") {
  const msckf_test::Trajectory traj(0.5);
  const auto imu = msckf_test::make_imu(traj, 10.5, 200.0, false, 1);
  const msckf_test::TruthSample s0 = traj.at(0.0);
  ImuKinematics k{Eigen::Quaterniond(s0.R_w_i), s0.p_w_i, s0.v_w_i};
  const Eigen::Vector3d g(0, 0, -9.81);
  for (size_t i = 1; i < imu.samples.size(); ++i) {
    const auto& a = imu.samples[i - 1];
    const auto& b = imu.samples[i];
    k = integrate_imu(k, a.gyro, a.accel, b.gyro, b.accel, 1e-9 * static_cast<double>(b.t_ns - a.t_ns), g);
  }
  const msckf_test::TruthSample s1 = traj.at(1e-9 * static_cast<double>(imu.samples.back().t_ns));
  MESSAGE("position error after 10.5 s: " << (k.p_w_i - s1.p_w_i).norm() << " m");
  CHECK((k.p_w_i - s1.p_w_i).norm() < 2e-3);
  CHECK((k.v_w_i - s1.v_w_i).norm() < 1e-3);
  CHECK(log_so3(k.q_w_i.toRotationMatrix().transpose() * s1.R_w_i).norm() < 1e-5);
}

TEST_CASE("imu: gyro integration gives the rotation between two frame times") {
  const msckf_test::Trajectory traj(0.0);
  const auto imu = msckf_test::make_imu(traj, 6.0, 200.0, false, 1);
  // Frame times that fall between samples.
  const int64_t t0 = 2'012'345'678, t1 = 2'062'345'678;
  const Eigen::Quaterniond q = integrate_gyro(imu.samples, t0, t1);
  const Eigen::Matrix3d truth = traj.rotation(1e-9 * t0).transpose() * traj.rotation(1e-9 * t1);
  CHECK(log_so3(q.toRotationMatrix().transpose() * truth).norm() < 1e-6);
  CHECK(log_so3(truth).norm() > 1e-3);  // the test actually rotates
  // A constant bias is removed.
  auto biased = imu.samples;
  for (auto& m : biased) m.gyro += Eigen::Vector3d(0.01, -0.02, 0.03);
  const Eigen::Quaterniond qb = integrate_gyro(biased, t0, t1, Eigen::Vector3d(0.01, -0.02, 0.03));
  CHECK(log_so3(qb.toRotationMatrix().transpose() * truth).norm() < 1e-6);
  CHECK(integrate_gyro(imu.samples, t1, t0).angularDistance(Eigen::Quaterniond::Identity()) == 0.0);
}

TEST_CASE("imu: static initializer finds gravity and gyro bias, refuses motion") {
  std::mt19937 rng(5);
  std::normal_distribution<double> N(0.0, 1.0);
  const Eigen::Matrix3d R_w_i = Eigen::AngleAxisd(0.2, Eigen::Vector3d(1, 2, 0.5).normalized()).toRotationMatrix();
  const Eigen::Vector3d bg(0.003, -0.002, 0.001);
  StaticInitializer init;
  for (int k = 0; k < 300; ++k) {
    ImuMeasurement m;
    m.t_ns = k * 5'000'000LL;
    m.gyro = bg + 2.4e-3 * Eigen::Vector3d(N(rng), N(rng), N(rng));
    m.accel = R_w_i.transpose() * Eigen::Vector3d(0, 0, 9.81) + 2.8e-2 * Eigen::Vector3d(N(rng), N(rng), N(rng));
    init.add(m);
  }
  const auto r = init.try_initialize();
  REQUIRE(r.has_value());
  CHECK_FALSE(r->forced);
  // Gravity direction (tilt) recovered; yaw is free.
  const Eigen::Vector3d up_est = r->q_w_i.toRotationMatrix().transpose() * Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d up_true = R_w_i.transpose() * Eigen::Vector3d::UnitZ();
  CHECK(std::acos(std::min(1.0, up_est.dot(up_true))) < 2e-3);
  CHECK((r->bias_gyro - bg).norm() < 1e-3);

  StaticInitializer moving;
  for (int k = 0; k < 300; ++k) {
    ImuMeasurement m;
    m.t_ns = k * 5'000'000LL;
    m.gyro = Eigen::Vector3d(0.5 * std::sin(0.05 * k), 0, 0);
    m.accel = Eigen::Vector3d(0, 0, 9.81) + Eigen::Vector3d(2.0 * std::sin(0.1 * k), 0, 0);
    moving.add(m);
  }
  CHECK_FALSE(moving.try_initialize().has_value());
}

namespace {

// Stereo observations of p_w from a few poses of a camera pair with an 11 cm baseline.
std::vector<BearingObservation> observe(const Eigen::Vector3d& p_w, double noise, std::mt19937& rng, int poses) {
  std::normal_distribution<double> N(0.0, 1.0);
  std::vector<BearingObservation> obs;
  // Anchor: camera 0 of pose 0 at the origin looking along +z.
  for (int k = 0; k < poses; ++k) {
    const Eigen::Matrix3d R_w_c = Eigen::AngleAxisd(0.03 * k, Eigen::Vector3d::UnitY()).toRotationMatrix();
    const Eigen::Vector3d p_w_c(0.05 * k, 0.02 * k, 0.0);
    for (int cam = 0; cam < 2; ++cam) {
      const Eigen::Vector3d centre = p_w_c + R_w_c * Eigen::Vector3d(0.11 * cam, 0, 0);
      BearingObservation o;
      o.R_c_a = R_w_c.transpose();  // anchor frame == world here
      o.t_c_a = -R_w_c.transpose() * centre;
      const Eigen::Vector3d p_c = o.R_c_a * p_w + o.t_c_a;
      o.xy = p_c.head<2>() / p_c.z() + noise * Eigen::Vector2d(N(rng), N(rng));
      obs.push_back(o);
    }
  }
  return obs;
}

}  // namespace

TEST_CASE("triangulation: exact data is recovered, noisy data converges, bad geometry is refused") {
  std::mt19937 rng(11);
  const Eigen::Vector3d p(0.4, -0.3, 4.0);
  TriangulationResult exact = triangulate_inverse_depth(observe(p, 0.0, rng, 4));
  REQUIRE(exact.ok());
  CHECK((exact.p_a - p).norm() < 1e-8);

  // 1 px noise at f = 460: depth error within a few percent at 4 m with 15 cm of motion plus stereo.
  // The default gate (3 px) must accept every such point: 1 px per axis over
  // ten observations gives an RMS of about 1.3 px at the optimum.
  double worst = 0, mean_sq_rms_px = 0;
  for (int trial = 0; trial < 50; ++trial) {
    const TriangulationResult r = triangulate_inverse_depth(observe(p, 1.0 / 460.0, rng, 5));
    INFO("status: " << static_cast<int>(r.status) << " rms " << r.rms_error * 460.0 << " px, iterations " << r.iterations);
    REQUIRE(r.ok());
    worst = std::max(worst, (r.p_a - p).norm());
    mean_sq_rms_px += std::pow(r.rms_error * 460.0, 2) / 50.0;
    CHECK(r.iterations <= 10);
    CHECK(r.rms_error < 3.0 / 460.0);
  }
  MESSAGE("worst triangulation error over 50 noisy trials: " << worst << " m at 4 m depth; mean squared RMS "
                                                             << mean_sq_rms_px << " px^2");
  CHECK(worst < 0.5);
  // At the least-squares optimum the residual has 20 - 3 degrees of freedom:
  // E[rms^2] = 2 * 17 / 20 px^2 = 1.7 px^2 (the sample mean has ~5 % spread).
  // A solver that stops short of the optimum leaves more.
  CHECK(mean_sq_rms_px == doctest::Approx(1.7).epsilon(0.2));

  // A point behind the cameras.
  TriangulationOptions opt;
  const TriangulationResult behind = triangulate_inverse_depth(observe(Eigen::Vector3d(0, 0, -3), 0.0, rng, 3), opt);
  CHECK_FALSE(behind.ok());
  // A gross outlier in one view breaks the reprojection check.
  auto obs = observe(p, 0.0, rng, 4);
  obs[3].xy += Eigen::Vector2d(0.05, -0.04);
  CHECK(triangulate_inverse_depth(obs, opt).status == TriangulationStatus::LargeError);
  // One observation is not enough.
  obs.resize(1);
  CHECK(triangulate_inverse_depth(obs, opt).status == TriangulationStatus::TooFewObservations);
  // The iteration cap is honoured.
  opt.max_iterations = 1;
  CHECK(triangulate_inverse_depth(observe(p, 1.0 / 460.0, rng, 5), opt).iterations <= 1);
}

TEST_CASE("null space: the projected system no longer depends on the feature") {
  std::mt19937 rng(2);
  std::normal_distribution<double> N(0.0, 1.0);
  const int m = 16, n = 24;
  Eigen::MatrixXd Hf(m, 3), Hx(m, n);
  Eigen::VectorXd r(m);
  for (int i = 0; i < m; ++i) {
    for (int j = 0; j < 3; ++j) Hf(i, j) = N(rng);
    for (int j = 0; j < n; ++j) Hx(i, j) = N(rng);
    r(i) = N(rng);
  }
  Eigen::MatrixXd Hf_proj = Hf;
  Eigen::VectorXd dummy = r;
  project_left_nullspace(Hf, Hf_proj, dummy);
  CHECK(Hf_proj.rows() == m - 3);
  CHECK(Hf_proj.norm() < 1e-12 * Hf.norm());
  // The projected residual keeps exactly the part of r orthogonal to range(H_f).
  Eigen::MatrixXd Hx2 = Hx;
  Eigen::VectorXd r2 = r;
  project_left_nullspace(Hf, Hx2, r2);
  const Eigen::VectorXd r_perp = r - Hf * Hf.colPivHouseholderQr().solve(r);
  CHECK(r2.norm() == doctest::Approx(r_perp.norm()).epsilon(1e-10));
  // H^T H of the projected system equals Hx^T (I - Pf) Hx.
  const Eigen::MatrixXd Pf = Hf * (Hf.transpose() * Hf).inverse() * Hf.transpose();
  CHECK((Hx2.transpose() * Hx2 - Hx.transpose() * (Eigen::MatrixXd::Identity(m, m) - Pf) * Hx).norm() < 1e-9);

  // Compression keeps the normal equations.
  Eigen::MatrixXd Ht(60, 10);
  Eigen::VectorXd rt(60);
  for (int i = 0; i < 60; ++i) {
    for (int j = 0; j < 10; ++j) Ht(i, j) = N(rng);
    rt(i) = N(rng);
  }
  Eigen::MatrixXd Hc = Ht;
  Eigen::VectorXd rc = rt;
  compress_measurement(Hc, rc);
  CHECK(Hc.rows() == 10);
  CHECK((Hc.transpose() * Hc - Ht.transpose() * Ht).norm() < 1e-9);
  CHECK((Hc.transpose() * rc - Ht.transpose() * rt).norm() < 1e-9);
}

TEST_CASE("normal-equations update equals the standard Kalman update for a block-sparse H") {
  std::mt19937 rng(8);
  std::normal_distribution<double> N(0.0, 1.0);
  const int n = 27, c0 = 15, nc = 12, m = 40;
  Eigen::MatrixXd L(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) L(i, j) = 0.1 * N(rng);
  Eigen::MatrixXd P = L * L.transpose() + 1e-4 * Eigen::MatrixXd::Identity(n, n);
  Eigen::MatrixXd H = Eigen::MatrixXd::Zero(m, n);
  Eigen::VectorXd r(m);
  for (int i = 0; i < m; ++i) {
    for (int j = c0; j < n; ++j) H(i, j) = N(rng);
    r(i) = 0.01 * N(rng);
  }
  const double sigma = 0.02;
  // Reference: K = P H^T (H P H^T + s^2 I)^-1.
  Eigen::MatrixXd S = H * P * H.transpose();
  S.diagonal().array() += sigma * sigma;
  const Eigen::MatrixXd K = P * H.transpose() * S.inverse();
  const Eigen::VectorXd dx_ref = K * r;
  const Eigen::MatrixXd P_ref = P - K * H * P;

  const Eigen::MatrixXd Hc = H.rightCols(nc);
  const Eigen::MatrixXd A = Hc.transpose() * Hc / (sigma * sigma);
  const Eigen::VectorXd b = Hc.transpose() * r / (sigma * sigma);
  Eigen::MatrixXd P_upd = P;
  Eigen::VectorXd dx;
  REQUIRE(normal_equations_update(P_upd, c0, A, b, &dx));
  CHECK((dx - dx_ref).norm() < 1e-9 * dx_ref.norm());
  CHECK((P_upd - P_ref).norm() < 1e-9 * P_ref.norm());
  CHECK((P_upd - P_upd.transpose()).norm() == 0.0);
  // A non-finite measurement is refused and P left as it was.
  Eigen::VectorXd b_bad = b;
  b_bad(3) = std::numeric_limits<double>::quiet_NaN();
  Eigen::MatrixXd P_keep = P;
  CHECK_FALSE(normal_equations_update(P_keep, c0, A, b_bad, &dx));
  CHECK((P_keep - P).norm() == 0.0);
}
