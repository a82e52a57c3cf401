// The vins initializer (SfM + visual-inertial alignment) on synthetic
// windows of the shared test motion: the EuRoC cam0 rig looking at the
// walls of the test room, features by landmark, exact or noisy IMU.
#include <crvios/core/geometry/so3.hpp>
#include <crvios/optimization/imu_preintegration.hpp>
#include <crvios/test_support/motion.hpp>
#include <crvios/vins/initialization/initializer.hpp>

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <ctime>
#include <random>
#include <stdexcept>
#include <crvios/test_support/draws.hpp>

using namespace crvios;
using vins::InitFrame;
using vins::InitOptions;
using vins::InitResult;

namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;
constexpr double kFx = 458.654, kFy = 457.296, kCx = 367.215, kCy = 248.375, kWidth = 752, kHeight = 480;

// EuRoC's cam0 extrinsic (T_BS of cam0/sensor.yaml).
Eigen::Isometry3d euroc_T_i_c() {
  Eigen::Matrix4d m;
  m << 0.0148655429818, -0.999880929698, 0.00414029679422, -0.0216401454975,  //
      0.999557249008, 0.0149672133247, 0.025715529948, -0.064676986768,      //
      -0.0257744366974, 0.00375618835797, 0.999660727178, 0.00981073058949,  //
      0.0, 0.0, 0.0, 1.0;
  Eigen::Isometry3d T(m);
  T.linear() = core::orthonormalize(T.linear());
  return T;
}

struct WindowSpec {
  double t0 = 3.0;        ///< s; the motion ramps in from 1.5 s
  int frame_count = 11;   ///< 1 s at 10 Hz
  double rate_hz = 10.0;
  double pixel_noise = 0.0;
  bool imu_noise = false;
  /// True gyro bias of the exact IMU (the noisy one brings its own).
  Eigen::Vector3d b_g = Eigen::Vector3d::Constant(0.01);
  int max_features = 1000;
  int landmark_count = 800;
  double amplitude = 1.0;  ///< of the test motion
  uint32_t seed = 7;
};

struct Window {
  std::vector<InitFrame> frames;
  std::vector<test_support::TruthSample> truth;
  std::vector<Eigen::Vector3d> landmarks;  ///< track id k + 1 is landmark k
  Eigen::Vector3d true_b_g;
  Eigen::Isometry3d T_i_c = euroc_T_i_c();
};

Window make_window(const WindowSpec& spec) {
  const test_support::Trajectory trajectory(1.5, spec.amplitude);
  const double t_end = spec.t0 + (spec.frame_count - 1) / spec.rate_hz;
  test_support::ImuStream imu = test_support::make_imu(trajectory, t_end + 0.1, 200.0, spec.imu_noise, spec.seed);
  Window w;
  const std::size_t i0 = static_cast<std::size_t>(std::llround(spec.t0 * 200.0));
  w.true_b_g = spec.imu_noise ? imu.bias_g[i0] : spec.b_g;
  if (!spec.imu_noise) {
    for (common::ImuMeasurement& m : imu.samples) m.gyro += spec.b_g;
  }
  w.landmarks = test_support::make_room(spec.landmark_count, spec.seed);
  optimization::ImuNoise noise;
  const test_support::ImuNoise n;
  noise.gyro_noise_density = n.gyro_nd;
  noise.accel_noise_density = n.accel_nd;
  noise.gyro_random_walk = n.gyro_rw;
  noise.accel_random_walk = n.accel_rw;

  std::mt19937 rng(spec.seed + 1);
  std::normal_distribution<double> N(0.0, 1.0);
  const Eigen::Isometry3d T_c_i = w.T_i_c.inverse();
  for (int k = 0; k < spec.frame_count; ++k) {
    const double t = spec.t0 + k / spec.rate_hz;
    const test_support::TruthSample s = trajectory.at(t);
    InitFrame frame;
    frame.t_ns = static_cast<int64_t>(std::llround(t * 1e9));
    for (std::size_t j = 0; j < w.landmarks.size(); ++j) {
      if (static_cast<int>(frame.features.size()) >= spec.max_features) break;
      const Eigen::Vector3d p_c = T_c_i * (s.R_w_i.transpose() * (w.landmarks[j] - s.p_w_i));
      if (p_c.z() < 0.3) continue;
      vins::FeaturePoint f;
      f.n = p_c.head<2>() / p_c.z() + spec.pixel_noise * crvios::test_support::draw2(N, rng).cwiseQuotient(Eigen::Vector2d(kFx, kFy));
      f.uv = Eigen::Vector2d(kFx * f.n.x() + kCx, kFy * f.n.y() + kCy);
      if (f.uv.x() < 5 || f.uv.x() > kWidth - 5 || f.uv.y() < 5 || f.uv.y() > kHeight - 5) continue;
      frame.features[j + 1] = f;
    }
    if (k > 0) {
      frame.imu_from_previous = std::make_shared<optimization::ImuPreintegration>(
          optimization::preintegrate(imu.samples, w.frames.back().t_ns, frame.t_ns, noise, optimization::ImuBias{}));
    }
    w.frames.push_back(std::move(frame));
    w.truth.push_back(s);
  }
  return w;
}

double thread_cpu_ms() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec * 1e3 + ts.tv_nsec * 1e-6;
}

double angle_deg(const Eigen::Matrix3d& R) { return core::log_so3(R).norm() / kDeg; }

struct Errors {
  double relative_rotation_deg = 0, scale = 0, gravity_deg = 0, velocity = 0, position = 0, landmark = 0, b_g = 0;
  double median_landmark = 0;
  std::size_t landmarks = 0;
};

// Errors of a result against the truth, after aligning it by frame 0's
// position and by the yaw of R_true0 R_est0^T (well defined even though the
// IMU's x axis points up, where yaw_of of either rotation alone is not).
Errors score(const Window& w, const InitResult& r) {
  Errors e;
  const std::size_t n = w.frames.size();
  const auto R_est = [&](std::size_t k) { return r.states[k].q_w_i.toRotationMatrix(); };
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = i + 1; j < n; ++j) {
      const Eigen::Matrix3d est = R_est(i).transpose() * R_est(j);
      const Eigen::Matrix3d truth = w.truth[i].R_w_i.transpose() * w.truth[j].R_w_i;
      e.relative_rotation_deg = std::max(e.relative_rotation_deg, angle_deg(est.transpose() * truth));
    }
  }
  // The SfM scale gauge is the distance of the cameras of l and the newest frame.
  const auto centre = [&](std::size_t k) { return w.truth[k].p_w_i + w.truth[k].R_w_i * w.T_i_c.translation(); };
  const double true_scale = (centre(n - 1) - centre(r.reference_frame)).norm();
  e.scale = std::abs(r.scale / true_scale - 1.0);
  const Eigen::Vector3d up = Eigen::Vector3d::UnitZ();
  for (std::size_t k = 0; k < n; ++k) {
    const Eigen::Vector3d up_est = R_est(k).transpose() * up, up_true = w.truth[k].R_w_i.transpose() * up;
    e.gravity_deg = std::max(e.gravity_deg, std::acos(std::clamp(up_est.dot(up_true), -1.0, 1.0)) / kDeg);
  }
  const Eigen::Matrix3d R_yaw =
      Eigen::AngleAxisd(core::yaw_of(w.truth[0].R_w_i * R_est(0).transpose()), up).toRotationMatrix();
  const Eigen::Vector3d p0 = w.truth[0].p_w_i;
  for (std::size_t k = 0; k < n; ++k) {
    e.velocity = std::max(e.velocity, (R_yaw * r.states[k].v_w_i - w.truth[k].v_w_i).norm());
    e.position = std::max(e.position, (R_yaw * r.states[k].p_w_i + p0 - w.truth[k].p_w_i).norm());
  }
  std::vector<double> landmark_errors;
  for (const auto& [id, p_w] : r.p_w_landmarks) {
    landmark_errors.push_back((R_yaw * p_w + p0 - w.landmarks[id - 1]).norm());
    e.landmark = std::max(e.landmark, landmark_errors.back());
  }
  if (!landmark_errors.empty()) {
    std::nth_element(landmark_errors.begin(), landmark_errors.begin() + landmark_errors.size() / 2, landmark_errors.end());
    e.median_landmark = landmark_errors[landmark_errors.size() / 2];
  }
  e.landmarks = r.p_w_landmarks.size();
  e.b_g = (r.states[0].b_g - w.true_b_g).norm();
  return e;
}

void check_well_formed(const Window& w, const InitResult& r) {
  REQUIRE(r.states.size() == w.frames.size());
  for (std::size_t k = 0; k < w.frames.size(); ++k) {
    CHECK(r.states[k].t_ns == w.frames[k].t_ns);
    CHECK(r.states[k].b_a.isZero());
    CHECK(std::abs(r.states[k].q_w_i.norm() - 1.0) < 1e-9);
  }
  CHECK(r.states[0].p_w_i.norm() < 1e-9);
  CHECK(std::abs(core::yaw_of(r.states[0].q_w_i.toRotationMatrix())) < 1e-9);
  CHECK(std::abs(r.gravity_c0.norm() - InitOptions{}.gravity) < 1e-9);
  // The preintegrations are left at the estimated bias.
  for (std::size_t k = 1; k < w.frames.size(); ++k) {
    CHECK((w.frames[k].imu_from_previous->linearization_bias().gyro - r.states[0].b_g).norm() < 1e-12);
  }
}

}  // namespace

TEST_CASE("vins init: exact window recovers rotations, scale, gravity, velocities, bias and landmarks") {
  WindowSpec spec;
  spec.frame_count = 10;  // 0.9 s at 10 Hz
  Window w = make_window(spec);
  std::string reason;
  const double t_start = thread_cpu_ms();
  const std::optional<InitResult> r = vins::initialize(w.frames, w.T_i_c, InitOptions{}, reason);
  const double cpu_ms = thread_cpu_ms() - t_start;
  REQUIRE_MESSAGE(r, reason);
  check_well_formed(w, *r);
  const Errors e = score(w, *r);
  MESSAGE("exact: l " << r->reference_frame << ", rot " << e.relative_rotation_deg << " deg, scale " << e.scale
                      << ", gravity " << e.gravity_deg << " deg, v " << e.velocity << " m/s, p " << e.position
                      << " m, b_g " << e.b_g << " rad/s, landmarks " << e.landmark << " m over " << e.landmarks
                      << ", sfm rms " << r->sfm_reprojection_rms * 460.0 << " px, cpu " << cpu_ms << " ms");
  CHECK(e.relative_rotation_deg < 0.1);
  CHECK(e.scale < 0.01);
  CHECK(e.gravity_deg < 0.5);
  CHECK(e.velocity < 0.02);
  CHECK(e.b_g < 1e-3);
  CHECK(e.landmark < 0.01);
  CHECK(e.landmarks > 100);
}

// The scale comes from the curvature of the path (IMU accelerations against
// the SfM's second differences), so its error is that of the SfM positions
// over the acceleration signal: with the default motion (about 0.5 m/s^2)
// and 0.5 px noise it is 0.2 to 9 % over these seeds; at 1.5 times the
// amplitude (about 0.8 m/s^2, a lively hand-held camera) it stays below 2 %.
TEST_CASE("vins init: pixel and IMU noise keep scale within 5 % and gravity within 2 deg") {
  for (uint32_t seed : {11u, 12u, 13u, 14u, 15u, 16u}) {
    WindowSpec spec;
    spec.pixel_noise = 0.5;
    spec.imu_noise = true;
    spec.amplitude = 1.5;
    spec.seed = seed;
    Window w = make_window(spec);
    std::string reason;
    const std::optional<InitResult> r = vins::initialize(w.frames, w.T_i_c, InitOptions{}, reason);
    REQUIRE_MESSAGE(r, reason);
    check_well_formed(w, *r);
    const Errors e = score(w, *r);
    MESSAGE("noisy seed " << seed << ": rot " << e.relative_rotation_deg << " deg, scale " << e.scale << ", gravity "
                          << e.gravity_deg << " deg, v " << e.velocity << " m/s, b_g " << e.b_g
                          << " rad/s, landmarks max " << e.landmark << " median " << e.median_landmark
                          << " m, sfm rms " << r->sfm_reprojection_rms * 460.0
                          << " px");
    CHECK(e.scale < 0.05);
    CHECK(e.gravity_deg < 2.0);
  }
}

namespace {

// Runs the initializer on a window it must refuse: no throw, no result,
// and a reason that names `cause`.
void check_refused(Window& w, const InitOptions& options, const std::string& cause) {
  std::string reason;
  std::optional<InitResult> r;
  CHECK_NOTHROW(r = vins::initialize(w.frames, w.T_i_c, options, reason));
  CHECK(!r);
  CHECK_MESSAGE(reason.find(cause) != std::string::npos, reason);
}

}  // namespace

TEST_CASE("vins init: a window at rest fails with a reason") {
  WindowSpec spec;
  spec.t0 = 0.2;
  spec.pixel_noise = 0.5;
  spec.imu_noise = true;
  Window w = make_window(spec);
  check_refused(w, InitOptions{}, "motion");
  // Past the excitation test, the SfM itself refuses the zero baseline.
  InitOptions no_excitation;
  no_excitation.min_accel_excitation = 0.0;
  check_refused(w, no_excitation, "parallax");
}

TEST_CASE("vins init: too few features fails with a reason") {
  WindowSpec spec;
  spec.max_features = 8;
  Window w = make_window(spec);
  check_refused(w, InitOptions{}, "correspondences");
}

TEST_CASE("vins init: a refused alignment leaves the preintegrations as they were") {
  Window w = make_window({});
  InitOptions strict;
  strict.max_gravity_error = 1e-12;  // no estimate is that close
  std::string reason;
  CHECK(!vins::initialize(w.frames, w.T_i_c, strict, reason));
  CHECK(reason.find("alignment") != std::string::npos);
  for (std::size_t k = 1; k < w.frames.size(); ++k) {
    CHECK(w.frames[k].imu_from_previous->linearization_bias().gyro.isZero());
  }
}

TEST_CASE("vins init: malformed calls throw") {
  Window w = make_window({});
  std::string reason;
  std::vector<InitFrame> two(w.frames.begin(), w.frames.begin() + 2);
  CHECK_THROWS_AS(vins::initialize(two, w.T_i_c, InitOptions{}, reason), std::invalid_argument);
  std::vector<InitFrame> missing = w.frames;
  missing[3].imu_from_previous.reset();
  CHECK_THROWS_AS(vins::initialize(missing, w.T_i_c, InitOptions{}, reason), std::invalid_argument);
  Eigen::Isometry3d bad = w.T_i_c;
  bad.translation().x() = NAN;
  CHECK_THROWS_AS(vins::initialize(w.frames, bad, InitOptions{}, reason), std::invalid_argument);
}
