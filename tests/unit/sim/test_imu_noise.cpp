// The simulated IMU noise has the configured continuous-time densities:
// an Allan-variance fit sigma^2(tau) = N^2/tau + K^2 tau/3 on a long
// stationary record recovers the white-noise density N and the bias random
// walk K of the calibration.
#include <doctest/doctest.h>

#include "crvios/host/calibration.hpp"
#include "crvios/host/sim/imu_simulator.hpp"
#include "sim_test_util.hpp"

#include <Eigen/Dense>

#include <cmath>

using namespace crvios::sim;

namespace {

/// Overlapping Allan variance of x at cluster size m (samples).
double allan_variance(const std::vector<double>& x, size_t m) {
  std::vector<double> c(x.size() + 1, 0.0);
  for (size_t i = 0; i < x.size(); ++i) c[i + 1] = c[i] + x[i];
  double sum = 0;
  size_t n = 0;
  for (size_t k = 0; k + 2 * m <= x.size(); ++k) {
    const double a = (c[k + m] - c[k]) / static_cast<double>(m);
    const double b = (c[k + 2 * m] - c[k + m]) / static_cast<double>(m);
    sum += (b - a) * (b - a);
    ++n;
  }
  return 0.5 * sum / static_cast<double>(n);
}

/// Least-squares (relative error) fit of N and K.
void fit_allan(const std::vector<double>& x, double dt, double& N, double& K) {
  Eigen::MatrixXd A;
  Eigen::VectorXd b;
  std::vector<std::pair<double, double>> rows;
  for (size_t m = 1; m <= x.size() / 20; m *= 2) rows.emplace_back(m * dt, allan_variance(x, m));
  A.resize(static_cast<Eigen::Index>(rows.size()), 2);
  b.resize(static_cast<Eigen::Index>(rows.size()));
  for (size_t i = 0; i < rows.size(); ++i) {
    const auto [tau, var] = rows[i];
    const auto r = static_cast<Eigen::Index>(i);
    A(r, 0) = 1.0 / tau / var;
    A(r, 1) = tau / 3.0 / var;
    b(r) = 1.0;
  }
  const Eigen::Vector2d s = A.colPivHouseholderQr().solve(b);
  N = std::sqrt(std::max(s[0], 0.0));
  K = std::sqrt(std::max(s[1], 0.0));
}

}  // namespace

TEST_CASE("Allan deviation of a stationary simulated IMU matches the EuRoC noise densities") {
  const crvios::ImuCalibration imu = crvios::Calibration::euroc().imu;
  const double seconds = 3000;
  const crvios::core::Trajectory still = test::stationary(Eigen::Vector3d(0, 0, 1), Eigen::Quaterniond::Identity(), seconds + 1);
  std::vector<int64_t> t;
  for (int64_t k = 0; k <= static_cast<int64_t>(seconds * imu.rate_hz); ++k) t.push_back(k * 5'000'000);
  ImuNoiseOptions noise;
  noise.seed = 42;
  const auto rec = simulate_imu(still, imu, t, 0, noise);
  const double dt = 1.0 / imu.rate_hz;
  for (int sensor = 0; sensor < 2; ++sensor) {
    double N_mean = 0, K_mean = 0;
    for (int axis = 0; axis < 3; ++axis) {
      std::vector<double> x(rec.size());
      for (size_t k = 0; k < rec.size(); ++k) x[k] = sensor == 0 ? rec[k].gyro_i[axis] : rec[k].accel_i[axis];
      double N = 0, K = 0;
      fit_allan(x, dt, N, K);
      N_mean += N / 3;
      K_mean += K / 3;
    }
    const double N_true = sensor == 0 ? imu.gyro_noise_density : imu.accel_noise_density;
    const double K_true = sensor == 0 ? imu.gyro_random_walk : imu.accel_random_walk;
    MESSAGE(std::string(sensor == 0 ? "gyro" : "accel") << ": white noise density " << N_mean << " (configured " << N_true
                                             << "), random walk " << K_mean << " (configured " << K_true << ")");
    CHECK(N_mean == doctest::Approx(N_true).epsilon(0.05));
    CHECK(K_mean == doctest::Approx(K_true).epsilon(0.25));
  }
}

TEST_CASE("noise switches: off means exact ideal readings plus the constant initial bias") {
  const crvios::ImuCalibration imu = crvios::Calibration::euroc().imu;
  const Eigen::Quaterniond q(Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitY()));
  const crvios::core::Trajectory still = test::stationary(Eigen::Vector3d(0, 0, 1), q, 3);
  std::vector<int64_t> t;
  for (int64_t k = 0; k < 200; ++k) t.push_back(k * 5'000'000);
  ImuNoiseOptions off;
  off.white_noise = off.bias_random_walk = false;
  off.bias_gyro0 = Eigen::Vector3d(0.01, -0.02, 0.03);
  off.bias_accel0 = Eigen::Vector3d(0.1, 0.2, -0.1);
  const auto rec = simulate_imu(still, imu, t, 0, off);
  Eigen::Vector3d w, f;
  ideal_imu(still.state(0.5), imu, w, f);
  for (const auto& r : rec) {
    CHECK((r.gyro_i - w - off.bias_gyro0).norm() < 1e-12);
    CHECK((r.accel_i - f - off.bias_accel0).norm() < 1e-12);
    CHECK((r.bias_gyro - off.bias_gyro0).norm() == 0);
  }
  ImuNoiseOptions on = off;
  on.white_noise = on.bias_random_walk = true;
  const auto noisy = simulate_imu(still, imu, t, 0, on);
  CHECK((noisy[100].gyro_i - rec[100].gyro_i).norm() > 0);
  CHECK((noisy[199].bias_accel - off.bias_accel0).norm() > 0);
}
