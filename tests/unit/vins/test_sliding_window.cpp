// The vins back-end on image-free synthetic data: landmarks of a room seen
// by a EuRoC-like cam0 along a smooth trajectory that starts at rest, with
// the EuRoC IMU noise model. Checks that the window initializes once the
// motion starts and then tracks with a bounded error, without resets.
#include <crvios/test_support/motion.hpp>
#include <crvios/test_support/scoring.hpp>
#include <crvios/vins/backend/sliding_window.hpp>

#include <doctest/doctest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <crvios/test_support/draws.hpp>

namespace {

using crvios::test_support::Trajectory;

Eigen::Isometry3d euroc_T_i_c0() {
  Eigen::Matrix4d m;
  m << 0.0148655429818, -0.999880929698, 0.00414029679422, -0.0216401454975, 0.999557249008, 0.0149672133247,
      0.025715529948, -0.064676986768, -0.0257744366974, 0.00375618835797, 0.999660727178, 0.00981073058949, 0, 0,
      0, 1;
  Eigen::Isometry3d T(m);
  T.linear() = Eigen::Quaterniond(T.linear()).normalized().toRotationMatrix();
  return T;
}

struct RunResult {
  double init_time_s = -1.0;  ///< time of the first initialized frame
  double rmse = -1.0;         ///< posyaw RMSE over the initialized frames
  int resets = 0;
  bool finite = true;
  int frames_initialized = 0;
};

RunResult run_window(double duration_s, double pixel_noise, uint32_t seed) {
  const Trajectory trajectory(1.0, 1.0);
  const crvios::test_support::ImuStream imu =
      crvios::test_support::make_imu(trajectory, duration_s + 0.1, 200.0, true, seed);
  const std::vector<Eigen::Vector3d> landmarks = crvios::test_support::make_room(2000, seed);
  auto camera = std::make_shared<crvios::core::CameraModel>(752, 480, 458.654, 457.296, 367.215, 248.375,
                                                            crvios::core::DistortionModel::None, std::vector<double>{});
  const Eigen::Isometry3d T_i_c = euroc_T_i_c0();

  crvios::vins::WindowOptions options;
  options.imu_noise = {1.6968e-4 * 2, 2.0e-3 * 2, 1.9393e-5, 3.0e-3};
  options.sigma_px = std::max(pixel_noise, 0.5);
  options.init.min_parallax = 30.0 / camera->focal();
  options.keyframe_parallax = 10.0 / camera->focal();
  crvios::vins::SlidingWindow window(options, camera, T_i_c);

  std::mt19937 rng(seed + 7);
  std::normal_distribution<double> noise(0.0, 1.0);
  size_t next_imu = 0;
  RunResult out;
  std::vector<Eigen::Vector3d> est, gt;
  for (int k = 0; k * 0.05 <= duration_s; ++k) {
    const int64_t t_ns = static_cast<int64_t>(k) * 50'000'000;
    while (next_imu < imu.samples.size() && imu.samples[next_imu].t_ns <= t_ns) window.add_imu(imu.samples[next_imu++]);
    const crvios::test_support::TruthSample truth = trajectory.at(t_ns * 1e-9);
    Eigen::Isometry3d T_w_i = Eigen::Isometry3d::Identity();
    T_w_i.linear() = truth.R_w_i;
    T_w_i.translation() = truth.p_w_i;
    const Eigen::Isometry3d T_c_w = (T_w_i * T_i_c).inverse();
    crvios::vins::FrameFeatures features;
    for (size_t id = 0; id < landmarks.size() && features.size() < 150; ++id) {
      const Eigen::Vector3d p_c = T_c_w * landmarks[id];
      if (p_c.z() < 0.3) continue;
      Eigen::Vector2d uv = camera->project(p_c);
      if (!camera->in_image(uv, 5.0)) continue;
      uv += pixel_noise * crvios::test_support::draw2(noise, rng);
      features[id] = {camera->pixel_to_normalized(uv), uv};
    }
    const crvios::vins::WindowReport report = window.process_frame(t_ns, features);
    if (report.reset) ++out.resets;
    if (!window.initialized()) continue;
    if (out.init_time_s < 0.0) out.init_time_s = t_ns * 1e-9;
    const crvios::common::NavState s = window.newest_state();
    out.finite = out.finite && s.p_w_i.allFinite() && s.q_w_i.coeffs().allFinite();
    est.push_back(s.p_w_i);
    gt.push_back(truth.p_w_i);
    ++out.frames_initialized;
  }
  if (est.size() >= 3) out.rmse = crvios::test_support::posyaw_rmse(est, gt);
  return out;
}

}  // namespace

TEST_CASE("vins window: initializes after the motion starts and tracks a synthetic room") {
  const RunResult r = run_window(12.0, 0.5, 3);
  std::printf("vins window (synthetic, 0.5 px): init at %.2f s (motion from 1.0 s), %d frames, posyaw RMSE %.4f m, "
              "%d resets\n",
              r.init_time_s, r.frames_initialized, r.rmse, r.resets);
  CHECK(r.init_time_s > 1.0);  // not at rest: the scale is unobservable there
  CHECK(r.init_time_s < 4.0);
  CHECK(r.finite);
  CHECK(r.resets == 0);
  CHECK(r.rmse >= 0.0);
  CHECK(r.rmse < 0.10);
}

TEST_CASE("vins window: refuses bad construction arguments") {
  auto camera = std::make_shared<crvios::core::CameraModel>(752, 480, 458.0, 457.0, 367.0, 248.0,
                                                            crvios::core::DistortionModel::None, std::vector<double>{});
  crvios::vins::WindowOptions options;
  options.imu_noise = {1e-4, 1e-3, 1e-5, 1e-3};
  options.window_size = 3;
  CHECK_THROWS_AS(crvios::vins::SlidingWindow(options, camera, Eigen::Isometry3d::Identity()), std::invalid_argument);
  options.window_size = 10;
  options.imu_noise.gyro_noise_density = 0.0;
  CHECK_THROWS_AS(crvios::vins::SlidingWindow(options, camera, Eigen::Isometry3d::Identity()), std::invalid_argument);
}
