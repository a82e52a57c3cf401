// Camera models: round trips over the whole image, Jacobians, agreement with
// OpenCV, scaling and input checks.
#include <doctest/doctest.h>

#include <crvios/core/camera/camera_model.hpp>
#include <crvios/host/calibration.hpp>

#include <cmath>
#include <opencv2/calib3d.hpp>
#include <stdexcept>
#include <vector>

using crvios::core::CameraModel;
using crvios::core::DistortionModel;

namespace {

CameraModel euroc_cam0() {
  return CameraModel(752, 480, 458.654, 457.296, 367.215, 248.375, DistortionModel::Radtan,
                     {-0.28340811, 0.07395907, 0.00019359, 1.76187114e-05});
}

// TUM-VI cam0 (Kannala-Brandt), a real fisheye calibration.
CameraModel tumvi_fisheye() {
  return CameraModel(512, 512, 190.97847715128717, 190.9733070521226, 254.93170605935475, 256.8974428996504,
                     DistortionModel::Equidistant,
                     {0.0034823894022493434, 0.0007150348452162257, -0.0020532361418706202, 0.00020293673591811182});
}

// Every 4th pixel over the image, and exactly the four corners.
std::vector<Eigen::Vector2d> image_grid(const CameraModel& cam) {
  std::vector<Eigen::Vector2d> uv;
  for (int y = 0; y < cam.height(); y += 4)
    for (int x = 0; x < cam.width(); x += 4) uv.emplace_back(x, y);
  const double W = cam.width() - 1, H = cam.height() - 1;
  for (const auto& c : {Eigen::Vector2d(0, 0), Eigen::Vector2d(W, 0), Eigen::Vector2d(0, H), Eigen::Vector2d(W, H)})
    uv.push_back(c);
  return uv;
}

// max_theta: pixels whose ray is further than this from the optical axis
// have no point on z = 1 (a fisheye sees beyond 90 degrees): undistortion
// must report them as not converged instead of returning a wrong point.
void check_round_trip(const CameraModel& cam, double max_theta = M_PI / 2) {
  double worst_px = 0.0, worst_dist = 0.0;
  int not_converged = 0, beyond = 0, checked = 0;
  for (const Eigen::Vector2d& uv : image_grid(cam)) {
    const Eigen::Vector2d xd((uv.x() - cam.cx()) / cam.fx(), (uv.y() - cam.cy()) / cam.fy());
    if (max_theta < M_PI / 2) {
      const std::vector<double>& k = cam.coefficients();
      auto theta_d = [&](double t) {
        const double t2 = t * t;
        return t * (1 + t2 * (k[0] + t2 * (k[1] + t2 * (k[2] + t2 * k[3]))));
      };
      if (xd.norm() > theta_d(M_PI / 2)) {
        bool ok = true;
        const Eigen::Vector2d xn = cam.undistort(xd, &ok);
        CHECK_FALSE(ok);
        CHECK_FALSE(xn.allFinite());
        ++beyond;
        continue;
      }
      if (xd.norm() > theta_d(max_theta)) continue;  // too close to 90 degrees for z = 1
    }
    ++checked;
    bool ok = false;
    const Eigen::Vector2d xn = cam.undistort(xd, &ok);
    not_converged += ok ? 0 : 1;
    const double dist = (cam.distort(xn) - xd).norm();
    worst_dist = std::isfinite(dist) ? std::max(worst_dist, dist) : INFINITY;
    const Eigen::Vector3d ray = cam.unproject(uv);
    CHECK(ray.z() == 1.0);
    // A point at some depth along the ray projects back onto the pixel.
    const double px = (cam.project(2.7 * ray) - uv).norm();
    worst_px = std::isfinite(px) ? std::max(worst_px, px) : INFINITY;
  }
  MESSAGE("round trip over ", checked, " pixels (", beyond, " beyond 90 deg): worst reprojection ", worst_px,
          " px, worst distortion residual ", worst_dist);
  CHECK(checked > 1000);
  CHECK(not_converged == 0);
  CHECK(worst_dist < 1e-10);
  CHECK(worst_px < 1e-6);
}

template <typename F>
Eigen::MatrixXd numeric_jacobian(F f, const Eigen::VectorXd& x, int rows) {
  Eigen::MatrixXd J(rows, x.size());
  const double h = 1e-6;
  for (int k = 0; k < x.size(); ++k) {
    Eigen::VectorXd a = x, b = x;
    a[k] += h;
    b[k] -= h;
    J.col(k) = (f(a) - f(b)) / (2 * h);
  }
  return J;
}

void check_jacobians(const CameraModel& cam) {
  const std::vector<Eigen::Vector3d> points = {
      {0.0, 0.0, 1.0}, {0.3, -0.2, 1.5}, {-0.6, 0.35, 1.1}, {0.7, 0.5, 1.0}, {-0.2, -0.45, 0.9}, {1e-9, 2e-9, 3.0}};
  for (const Eigen::Vector3d& p : points) {
    Eigen::Matrix<double, 2, 3> J;
    cam.project(p, &J);
    const Eigen::MatrixXd Jn = numeric_jacobian(
        [&](const Eigen::VectorXd& q) -> Eigen::VectorXd { return cam.project(Eigen::Vector3d(q)); }, p, 2);
    CHECK((J - Jn).norm() < 1e-5 * (1.0 + J.norm()));

    const Eigen::Vector2d xn = p.head<2>() / p.z();
    Eigen::Matrix2d Jd;
    cam.distort(xn, &Jd);
    const Eigen::MatrixXd Jdn = numeric_jacobian(
        [&](const Eigen::VectorXd& q) -> Eigen::VectorXd { return cam.distort(Eigen::Vector2d(q)); }, xn, 2);
    CHECK((Jd - Jdn).norm() < 1e-7);
  }
}

}  // namespace

TEST_CASE("radtan: unproject/project round trip over the whole EuRoC image") { check_round_trip(euroc_cam0()); }

TEST_CASE("radtan with k3: round trip") {
  check_round_trip(CameraModel(640, 480, 500, 505, 320.5, 241.2, DistortionModel::Radtan,
                               {-0.25, 0.09, 0.0005, -0.0003, -0.015}));
}

TEST_CASE("equidistant: unproject/project round trip over the whole fisheye image") {
  // TUM-VI's lens sees ~195 degrees: the corners lie beyond 90 degrees.
  check_round_trip(tumvi_fisheye(), 89.9 * M_PI / 180);
}

TEST_CASE("pinhole without distortion: round trip") {
  check_round_trip(CameraModel(752, 480, 450, 450, 375.5, 239.5, DistortionModel::None, {}));
}

TEST_CASE("projection and distortion Jacobians match central differences") {
  SUBCASE("radtan") { check_jacobians(euroc_cam0()); }
  SUBCASE("radtan k3") {
    check_jacobians(CameraModel(640, 480, 500, 505, 320.5, 241.2, DistortionModel::Radtan,
                                {-0.25, 0.09, 0.0005, -0.0003, -0.015}));
  }
  SUBCASE("equidistant") { check_jacobians(tumvi_fisheye()); }
  SUBCASE("none") { check_jacobians(CameraModel(752, 480, 450, 450, 375.5, 239.5, DistortionModel::None, {})); }
}

TEST_CASE("radtan agrees with cv::projectPoints and cv::undistortPoints") {
  const std::vector<double> D = {-0.25, 0.09, 0.0005, -0.0003, -0.015};
  const CameraModel cam(640, 480, 500, 505, 320.5, 241.2, DistortionModel::Radtan, D);
  const cv::Matx33d K(500, 0, 320.5, 0, 505, 241.2, 0, 0, 1);
  std::vector<cv::Point3d> pts;
  for (double x = -0.6; x <= 0.6; x += 0.1)
    for (double y = -0.45; y <= 0.45; y += 0.09) pts.emplace_back(x * 2.0, y * 2.0, 2.0);
  std::vector<cv::Point2d> uv_cv;
  cv::projectPoints(pts, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), K, D, uv_cv);
  double worst_proj = 0.0;
  for (size_t i = 0; i < pts.size(); ++i) {
    const Eigen::Vector2d uv = cam.project({pts[i].x, pts[i].y, pts[i].z});
    worst_proj = std::max(worst_proj, (uv - Eigen::Vector2d(uv_cv[i].x, uv_cv[i].y)).norm());
  }
  CHECK(worst_proj < 1e-9);

  // OpenCV's fixed-point undistortion, run to convergence.
  std::vector<cv::Point2d> und_cv;
  cv::undistortPoints(uv_cv, und_cv, K, D, cv::noArray(), cv::noArray(),
                      cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 500, 1e-14));
  double worst_und = 0.0, worst_truth = 0.0;
  for (size_t i = 0; i < pts.size(); ++i) {
    const Eigen::Vector2d n = cam.pixel_to_normalized({uv_cv[i].x, uv_cv[i].y});
    worst_und = std::max(worst_und, (n - Eigen::Vector2d(und_cv[i].x, und_cv[i].y)).norm());
    worst_truth = std::max(worst_truth, (n - Eigen::Vector2d(pts[i].x / pts[i].z, pts[i].y / pts[i].z)).norm());
  }
  MESSAGE("vs OpenCV: projection ", worst_proj, " px, undistortion ", worst_und, " (normalized)");
  CHECK(worst_und < 1e-8);
  CHECK(worst_truth < 1e-10);
}

TEST_CASE("equidistant agrees with cv::fisheye::distortPoints") {
  const CameraModel cam = tumvi_fisheye();
  const cv::Matx33d K(cam.fx(), 0, cam.cx(), 0, cam.fy(), cam.cy(), 0, 0, 1);
  const cv::Vec4d D(cam.coefficients()[0], cam.coefficients()[1], cam.coefficients()[2], cam.coefficients()[3]);
  std::vector<cv::Point2d> xn;
  for (double x = -1.5; x <= 1.5; x += 0.25)
    for (double y = -1.5; y <= 1.5; y += 0.25) xn.emplace_back(x, y);
  std::vector<cv::Point2d> uv_cv;
  cv::fisheye::distortPoints(xn, uv_cv, K, D);
  double worst = 0.0;
  for (size_t i = 0; i < xn.size(); ++i) {
    const Eigen::Vector2d uv = cam.normalized_to_pixel({xn[i].x, xn[i].y});
    worst = std::max(worst, (uv - Eigen::Vector2d(uv_cv[i].x, uv_cv[i].y)).norm());
  }
  CHECK(worst < 1e-8);
}

TEST_CASE("scaled camera maps pixels with the pixel-centre convention") {
  const CameraModel cam = euroc_cam0();
  const CameraModel half = cam.scaled(0.5);
  CHECK(half.width() == 376);
  CHECK(half.height() == 240);
  for (const Eigen::Vector3d& p : {Eigen::Vector3d(0.1, 0.2, 1.0), Eigen::Vector3d(-0.5, 0.3, 1.2)}) {
    const Eigen::Vector2d uv = cam.project(p);
    const Eigen::Vector2d uv_half = half.project(p);
    CHECK((uv_half - (0.5 * (uv + Eigen::Vector2d(0.5, 0.5)) - Eigen::Vector2d(0.5, 0.5))).norm() < 1e-9);
    // Normalized coordinates do not depend on the scale.
    CHECK((half.pixel_to_normalized(uv_half) - cam.pixel_to_normalized(uv)).norm() < 1e-9);
  }
  CHECK_THROWS_AS(cam.scaled(0.0), std::invalid_argument);
  CHECK_THROWS_AS(cam.scaled(std::nan("")), std::invalid_argument);
}

TEST_CASE("in_image and behind-camera points") {
  const CameraModel cam = euroc_cam0();
  CHECK(cam.in_image({0, 0}));
  CHECK(cam.in_image({751, 479}));
  CHECK_FALSE(cam.in_image({751.5, 100}));
  CHECK_FALSE(cam.in_image({-0.1, 100}));
  CHECK_FALSE(cam.in_image({5, 100}, 10));
  CHECK(cam.in_image({10, 100}, 10));
  CHECK_FALSE(cam.in_image(cam.project({0.0, 0.0, -1.0})));
  CHECK_FALSE(cam.in_image({std::nan(""), 3.0}));
}

TEST_CASE("from_abi builds the EuRoC cameras and refuses bad records") {
  const crvios_calibration abi = crvios::Calibration::euroc().to_abi();
  REQUIRE(abi.camera_count == 2);
  const CameraModel cam0 = CameraModel::from_abi(abi.cameras[0]);
  CHECK(cam0.width() == 752);
  CHECK(cam0.fx() == doctest::Approx(458.654));
  CHECK(cam0.distortion_model() == DistortionModel::Radtan);
  const Eigen::Vector2d uv(100.0, 50.0);
  CHECK((cam0.project(cam0.unproject(uv)) - euroc_cam0().project(euroc_cam0().unproject(uv))).norm() < 1e-12);

  crvios_camera_calibration bad = abi.cameras[0];
  bad.distortion_count = 3;
  CHECK_THROWS_WITH_AS(CameraModel::from_abi(bad), doctest::Contains("3 distortion coefficients"),
                       std::invalid_argument);
  bad = abi.cameras[0];
  bad.distortion_model = 7;
  CHECK_THROWS_AS(CameraModel::from_abi(bad), std::invalid_argument);
  bad = abi.cameras[0];
  bad.intrinsics[0] = -1.0;
  CHECK_THROWS_WITH_AS(CameraModel::from_abi(bad), doctest::Contains("focal"), std::invalid_argument);
  bad = abi.cameras[0];
  bad.width = 0;
  CHECK_THROWS_AS(CameraModel::from_abi(bad), std::invalid_argument);
  bad = abi.cameras[0];
  bad.struct_size = 8;
  CHECK_THROWS_AS(CameraModel::from_abi(bad), std::invalid_argument);
  CHECK_THROWS_AS(CameraModel(10, 10, 1, 1, 5, 5, DistortionModel::Equidistant, {0.1, 0.2}), std::invalid_argument);
}
