// The rendered image agrees with the calibrated camera model: a marker at a
// known 3D point appears where the forward projection (with distortion)
// puts it, in both cameras, and the two views satisfy the epipolar
// constraint of the calibrated extrinsics.
#include <doctest/doctest.h>

#include "crvios/host/calibration.hpp"
#include "crvios/host/error.hpp"
#include "crvios/host/sim/renderer.hpp"
#include "crvios/host/sim/scene.hpp"
#include "sim_test_util.hpp"

#include <opencv2/core.hpp>

#include <cmath>

using namespace crvios::sim;
using crvios::core::CameraModel;

namespace {

struct Setup {
  crvios::Calibration calib = crvios::Calibration::euroc();
  Eigen::AlignedBox3d room{Eigen::Vector3d(-4, -4, 0), Eigen::Vector3d(4, 4, 4)};
  Scene scene = Scene::uniform(room, {}, 0.3f);
  crvios::core::Trajectory traj;
  std::vector<Eigen::Vector3d> markers;
  Eigen::Isometry3d T_w_c0;
};

/// Body placed so that cam0 looks at the +x wall from 2.6 m, slightly
/// rolled and pitched; markers on that wall spread over the whole image,
/// corners included, where the distortion is strongest.
Setup make_setup() {
  Setup s;
  Eigen::Matrix3d R_w_c;  // camera z along +x, x along -y, y down
  R_w_c.col(2) = Eigen::Vector3d(1, 0, 0);
  R_w_c.col(0) = Eigen::Vector3d(0, -1, 0);
  R_w_c.col(1) = Eigen::Vector3d(0, 0, -1);
  R_w_c = R_w_c * Eigen::AngleAxisd(0.1, Eigen::Vector3d::UnitX()).toRotationMatrix() *
          Eigen::AngleAxisd(0.05, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const Eigen::Matrix3d R_w_b = R_w_c * s.calib.cameras[0].T_b_c.linear().transpose();
  const Eigen::Vector3d p_w_b(1.4, 0.1, 1.8);
  s.traj = test::stationary(p_w_b, Eigen::Quaterniond(R_w_b), 3);
  Eigen::Isometry3d T_w_b = Eigen::Isometry3d::Identity();
  T_w_b.linear() = R_w_b;
  T_w_b.translation() = p_w_b;
  s.T_w_c0 = T_w_b * s.calib.cameras[0].T_b_c;
  const CameraModel cam0 = camera_model(s.calib.cameras[0]);
  // Markers where image points (u, v) look at the wall x = 4.
  for (double u : {60.0, 250.0, 376.0, 520.0, 690.0})
    for (double v : {50.0, 240.0, 430.0}) {
      const Eigen::Vector3d d = s.T_w_c0.linear() * cam0.unproject({u, v});
      const Eigen::Vector3d o = s.T_w_c0.translation();
      const double t = (4.0 - o.x()) / d.x();
      s.markers.push_back(o + t * d);
    }
  for (const auto& m : s.markers) REQUIRE(s.scene.paint_disc(m, 0.03, 0.95f));
  return s;
}

/// Intensity-weighted centroid of the bright blob near `guess`.
bool centroid(const cv::Mat& img, const Eigen::Vector2d& guess, double background, Eigen::Vector2d& out) {
  const int r = 14;
  const int u0 = static_cast<int>(std::lround(guess.x())), v0 = static_cast<int>(std::lround(guess.y()));
  double sw = 0, su = 0, sv = 0;
  for (int v = v0 - r; v <= v0 + r; ++v)
    for (int u = u0 - r; u <= u0 + r; ++u) {
      if (u < 0 || v < 0 || u >= img.cols || v >= img.rows) return false;
      const double w = std::max(0.0, img.at<uint8_t>(v, u) - background);
      sw += w;
      su += w * u;
      sv += w * v;
    }
  if (sw <= 0) return false;
  out = {su / sw, sv / sw};
  return true;
}

}  // namespace

TEST_CASE("a marker at a known 3D point is rendered where the calibrated projection puts it (both cameras)") {
  Setup s = make_setup();
  ImageEffects fx;
  const FrameRenderer renderer(s.scene, s.calib, s.traj, fx, 1);
  const double background = 0.3 * 255 * fx.base_gain;
  for (size_t cam = 0; cam < 2; ++cam) {
    const cv::Mat img = renderer.render(cam, 1.0, 0);
    const CameraModel model = camera_model(s.calib.cameras[cam]);
    const Eigen::Isometry3d T_c_w = renderer.camera_pose(cam, 1.0).inverse();
    double worst = 0, sum2 = 0;
    int found = 0;
    for (const auto& m : s.markers) {
      Eigen::Vector2d c;
      const Eigen::Vector2d uv = model.project(T_c_w * m);  // NaN behind the camera: not in the image
      if (!model.in_image(uv, 16)) continue;
      REQUIRE(centroid(img, uv, background + 5, c));
      const double e = (c - uv).norm();
      worst = std::max(worst, e);
      sum2 += e * e;
      ++found;
    }
    MESSAGE("cam" << cam << ": " << found << " markers, centroid vs projection RMS "
                  << std::sqrt(sum2 / std::max(found, 1)) << " px, max " << worst << " px");
    CHECK(found >= (cam == 0 ? 15 : 12));
    CHECK(worst < 0.15);
  }
}

TEST_CASE("stereo views of the markers satisfy the epipolar constraint of the calibration") {
  Setup s = make_setup();
  ImageEffects fx;
  const FrameRenderer renderer(s.scene, s.calib, s.traj, fx, 1);
  const double background = 0.3 * 255 * fx.base_gain + 5;
  const cv::Mat img0 = renderer.render(0, 1.0, 0), img1 = renderer.render(1, 1.0, 0);
  const CameraModel cam0 = camera_model(s.calib.cameras[0]), cam1 = camera_model(s.calib.cameras[1]);
  const Eigen::Isometry3d T_c1_c0 = s.calib.cameras[1].T_b_c.inverse() * s.calib.cameras[0].T_b_c;
  Eigen::Matrix3d tx;
  const Eigen::Vector3d t = T_c1_c0.translation();
  tx << 0, -t.z(), t.y(), t.z(), 0, -t.x(), -t.y(), t.x(), 0;
  const Eigen::Matrix3d E = tx * T_c1_c0.linear();
  const Eigen::Isometry3d T_c0_w = s.T_w_c0.inverse();
  const Eigen::Isometry3d T_c1_w = T_c1_c0 * T_c0_w;
  double worst = 0;
  int pairs = 0;
  for (const auto& m : s.markers) {
    Eigen::Vector2d c0, c1;
    const Eigen::Vector2d g0 = cam0.project(T_c0_w * m), g1 = cam1.project(T_c1_w * m);
    if (!cam0.in_image(g0, 16) || !cam1.in_image(g1, 16)) continue;
    // Centroids are measured in the images; only the search window comes
    // from the model.
    REQUIRE(centroid(img0, g0, background, c0));
    REQUIRE(centroid(img1, g1, background, c1));
    const Eigen::Vector3d x0 = cam0.unproject(c0), x1 = cam1.unproject(c1);
    const Eigen::Vector3d line = E * x0;  // in cam1's normalized plane
    const Eigen::Vector3d x1n = x1 / x1.z();
    const double dist_px = std::abs(line.dot(x1n)) / line.head<2>().norm() * s.calib.cameras[1].fx;
    worst = std::max(worst, dist_px);
    ++pairs;
  }
  MESSAGE(pairs << " stereo marker pairs, worst epipolar distance " << worst << " px");
  CHECK(pairs >= 10);
  CHECK(worst < 0.2);
}

// The renderer's rays come from unproject() at pixel corners half a pixel
// outside the image too; the shared model must invert exactly there.
TEST_CASE("the shared camera model of the built-in rig inverts its distortion over the whole image, borders included") {
  const crvios::Calibration calib = crvios::Calibration::euroc();
  for (const auto& cam : calib.cameras) {
    const CameraModel model = camera_model(cam);
    CHECK(model.width() == cam.width);
    CHECK(model.fx() == cam.fx);
    CHECK(model.distortion_model() == crvios::core::DistortionModel::Radtan);
    double worst = 0;
    for (double u = -0.5; u <= 751.5; u += 75.2)
      for (double v = -0.5; v <= 479.5; v += 48.0) {
        const Eigen::Vector2d back = model.project(model.unproject({u, v}));
        worst = std::max(worst, (back - Eigen::Vector2d(u, v)).norm());
      }
    CHECK(worst < 1e-6);
  }
}

TEST_CASE("a calibration the camera model refuses is an input error naming the camera") {
  crvios::CameraCalibration cam = crvios::Calibration::euroc().cameras[1];
  cam.distortion_coefficients.resize(3);
  CHECK_THROWS_WITH_AS(camera_model(cam), doctest::Contains("cam1"), crvios::InputError);
}
