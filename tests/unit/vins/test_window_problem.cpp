// One window solve with a point behind one of the window's cameras. Ceres
// ends a solve before its first iteration when a residual cannot be
// evaluated at the initial point; the window leaves such an observation out
// so that the rest of the window is still solved.
#include "window_problem.hpp"

#include <doctest/doctest.h>

#include <cmath>
#include <memory>
#include <random>
#include <vector>

namespace {

using crvios::vins::FeaturePoint;
using crvios::vins::backend::FeatureTracks;
using crvios::vins::backend::Slot;
using crvios::vins::backend::Track;
using crvios::vins::backend::WindowProblem;

constexpr int kSlots = 4;
constexpr double kStepZ = 0.2;  // the camera moves forward along its own z

Eigen::Vector3d true_p_w_c(int k) { return Eigen::Vector3d(0.03 * k, 0.0, kStepZ * k); }

struct Scene {
  std::shared_ptr<const crvios::core::CameraModel> camera = std::make_shared<crvios::core::CameraModel>(
      752, 480, 458.0, 457.0, 367.0, 248.0, crvios::core::DistortionModel::None, std::vector<double>{});
  std::vector<Slot> slots = std::vector<Slot>(kSlots);
  std::array<double, 7> T_i_c{0, 0, 0, 0, 0, 0, 1};
  FeatureTracks tracks;

  Scene() {
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> x(-1.5, 1.5), y(-1.0, 1.0), z(3.0, 6.0);
    uint64_t id = 1;
    for (int i = 0; i < 60; ++i) {
      const Eigen::Vector3d p_w(x(rng), y(rng), z(rng));
      Track t;
      t.anchor = 0;
      for (int k = 0; k < kSlots; ++k) {
        const Eigen::Vector3d p_c = p_w - true_p_w_c(k);
        const Eigen::Vector2d n = p_c.head<2>() / p_c.z();
        t.observations.push_back(FeaturePoint{n, camera->normalized_to_pixel(n)});
      }
      t.inverse_depth = 1.0 / p_w.z();
      tracks.tracks().emplace(id++, t);
    }
    // 0.25 m ahead of slot 0's camera: in front of slot 1 (0.2 m ahead),
    // behind slots 2 and 3, as a wrong depth or a wrong predicted pose
    // leaves a point.
    Track behind;
    behind.anchor = 0;
    for (int k = 0; k < kSlots; ++k) {
      behind.observations.push_back(FeaturePoint{Eigen::Vector2d::Zero(), camera->normalized_to_pixel(Eigen::Vector2d::Zero())});
    }
    behind.inverse_depth = 4.0;
    tracks.tracks().emplace(id++, behind);

    for (int k = 0; k < kSlots; ++k) {
      const Eigen::Vector3d p = true_p_w_c(k);
      slots[static_cast<size_t>(k)].pose = {p.x(), p.y(), p.z(), 0, 0, 0, 1};
    }
    // Slot 2 starts 2 cm off to the side: something to solve.
    slots[2].pose[0] += 0.02;
  }
};

}  // namespace

TEST_CASE("window problem: a point behind a camera sits out the solve, the rest is solved") {
  Scene scene;
  crvios::vins::backend::ProblemSettings settings;
  settings.estimate_extrinsic = false;
  double td_s = 0.0;  // not estimated: not in the problem
  WindowProblem problem(settings, scene.camera, scene.T_i_c, td_s);
  problem.build(scene.slots, kSlots, scene.tracks);
  const double error_before = std::abs(scene.slots[2].pose[0] - true_p_w_c(2).x());
  const crvios::vins::backend::SolveResult result = problem.solve(scene.slots, kSlots, nullptr);

  CHECK(result.observations_behind == 2);
  CHECK(result.features_used == 61);  // the point still has slot 1's observation
  CHECK(result.usable);
  CHECK(result.iterations >= 1);
  const double error_after = std::abs(scene.slots[2].pose[0] - true_p_w_c(2).x());
  INFO("slot 2 x error before ", error_before, " m, after ", error_after, " m");
  CHECK(error_after < 0.5 * error_before);
}
