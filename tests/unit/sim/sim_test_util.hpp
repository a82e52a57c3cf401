// Helpers shared by the sim tests.
#pragma once

#include "crvios/host/sim/imu_simulator.hpp"
#include <crvios/core/spline/trajectory.hpp>

#include <Eigen/Geometry>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

namespace crvios::sim::test {

/// A body at rest at (p, q) over [0, seconds].
inline crvios::core::Trajectory stationary(const Eigen::Vector3d& p, const Eigen::Quaterniond& q, double seconds) {
  const auto n = static_cast<size_t>(seconds) + 4;
  std::vector<Eigen::Vector3d> cp(n, p);
  std::vector<Eigen::Vector4d> cq(n, Eigen::Vector4d(q.w(), q.x(), q.y(), q.z()));
  return crvios::core::Trajectory(crvios::core::UniformBSpline<3>(0.0, 1.0, cp), crvios::core::UniformBSpline<4>(0.0, 1.0, cq));
}

struct NavState {
  Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
  Eigen::Vector3d v = Eigen::Vector3d::Zero(), p = Eigen::Vector3d::Zero();
};

/// RK4 strapdown integration of IMU samples (in the IMU frame, no bias), in
/// steps of two sample periods: sample k+1 is the midpoint value RK4 needs.
inline NavState integrate_rk4(NavState x, const std::vector<ImuRecord>& imu, size_t begin, size_t end,
                              double gravity) {
  const Eigen::Vector3d g(0, 0, -gravity);
  using Vec10 = Eigen::Matrix<double, 10, 1>;
  auto pack = [](const NavState& s) {
    Vec10 y;
    y << s.q.w(), s.q.x(), s.q.y(), s.q.z(), s.v, s.p;
    return y;
  };
  auto deriv = [&](const Vec10& y, const Eigen::Vector3d& w, const Eigen::Vector3d& f) {
    const Eigen::Quaterniond q(y[0], y[1], y[2], y[3]);
    const Eigen::Quaterniond dq = q * Eigen::Quaterniond(0, w.x(), w.y(), w.z());
    Vec10 d;
    // Norm drift is removed after each step; the derivative uses q as is.
    const Eigen::Matrix3d R = q.normalized().toRotationMatrix();
    d << 0.5 * dq.w(), 0.5 * dq.x(), 0.5 * dq.y(), 0.5 * dq.z(), R * f + g, y.segment<3>(4);
    return d;
  };
  for (size_t k = begin; k + 2 <= end; k += 2) {
    const double h = static_cast<double>(imu[k + 2].t_ns - imu[k].t_ns) * 1e-9;
    const Vec10 y = pack(x);
    const Vec10 k1 = deriv(y, imu[k].gyro_i, imu[k].accel_i);
    const Vec10 k2 = deriv(y + 0.5 * h * k1, imu[k + 1].gyro_i, imu[k + 1].accel_i);
    const Vec10 k3 = deriv(y + 0.5 * h * k2, imu[k + 1].gyro_i, imu[k + 1].accel_i);
    const Vec10 k4 = deriv(y + h * k3, imu[k + 2].gyro_i, imu[k + 2].accel_i);
    const Vec10 y1 = y + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4);
    x.q = Eigen::Quaterniond(y1[0], y1[1], y1[2], y1[3]).normalized();
    x.v = y1.segment<3>(4);
    x.p = y1.segment<3>(7);
  }
  return x;
}

inline std::string read_bytes(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

inline std::string tmp_dir(const std::string& name) {
  const std::filesystem::path p = std::filesystem::path(CRVIOS_TEST_TMP_DIR) / "sim" / name;
  std::filesystem::remove_all(p);
  std::filesystem::create_directories(p);
  return p.string();
}

}  // namespace crvios::sim::test
