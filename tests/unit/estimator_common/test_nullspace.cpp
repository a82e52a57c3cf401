// Left null-space projection and the normal-equations (information form)
// EKF update of the shared estimator code.
#include <crvios/common/geometry/nullspace.hpp>

#include <doctest/doctest.h>

#include <cmath>
#include <limits>
#include <random>

using namespace crvios::common;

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
