// Pinhole camera with radial-tangential (OpenCV k1 k2 p1 p2 [k3]) or
// equidistant (Kannala-Brandt k1..k4) distortion, shared by the estimator
// plugins and the simulator, which renders through it.
//
// Coordinates:
//  - p_c: a 3D point in the camera frame (z forward);
//  - normalized undistorted x_n = (X/Z, Y/Z): the ideal pinhole image plane at
//    z = 1, the space the filters work in (independent of image_scale);
//  - normalized distorted x_d = distort(x_n);
//  - pixel uv = (fx * x_d.x + cx, fy * x_d.y + cy), OpenCV convention: the
//    centre of the top-left pixel is (0, 0).
#pragma once

#include <crvios/types.h>

#include <Eigen/Core>
#include <vector>

namespace crvios::core {

enum class DistortionModel { None, Radtan, Equidistant };

class CameraModel {
 public:
  /// Throws std::invalid_argument (naming the offending value) on a
  /// non-positive size or focal length, a non-finite value, or a
  /// coefficient count that does not fit the model (radtan 4 or 5,
  /// equidistant 4, none 0).
  CameraModel(int width, int height, double fx, double fy, double cx, double cy, DistortionModel model,
              std::vector<double> coefficients);

  /// From the ABI calibration of one camera (T_i_c is not used here).
  /// Throws std::invalid_argument as above, or for an unknown camera or
  /// distortion model code.
  static CameraModel from_abi(const crvios_camera_calibration& calibration);

  int width() const { return width_; }
  int height() const { return height_; }
  double fx() const { return fx_; }
  double fy() const { return fy_; }
  double cx() const { return cx_; }
  double cy() const { return cy_; }
  DistortionModel distortion_model() const { return model_; }
  const std::vector<double>& coefficients() const { return coeffs_; }
  Eigen::Matrix3d K() const;
  /// Mean focal length in pixels: turns thresholds in pixels into normalized units.
  double focal() const { return 0.5 * (fx_ + fy_); }

  /// Pixel of a point in the camera frame. Requires p_c.z() > 0 (the result
  /// is NaN otherwise, which in_image() rejects). J_uv_p: d uv / d p_c.
  Eigen::Vector2d project(const Eigen::Vector3d& p_c, Eigen::Matrix<double, 2, 3>* J_uv_p = nullptr) const;

  /// Normalized undistorted -> normalized distorted; J: d x_d / d x_n.
  Eigen::Vector2d distort(const Eigen::Vector2d& x_n, Eigen::Matrix2d* J = nullptr) const;
  /// Inverse of distort() by Gauss-Newton on the distortion function (radtan)
  /// or Newton on theta (equidistant); converges to ~1e-12 over the image of
  /// the EuRoC cameras. *converged (optional) is false if the residual stayed
  /// above 1e-10 (e.g. a point far outside the calibrated field of view).
  Eigen::Vector2d undistort(const Eigen::Vector2d& x_d, bool* converged = nullptr) const;

  /// Normalized undistorted -> pixel.
  Eigen::Vector2d normalized_to_pixel(const Eigen::Vector2d& x_n) const;
  /// Pixel -> normalized undistorted (x, y).
  Eigen::Vector2d pixel_to_normalized(const Eigen::Vector2d& uv) const;
  /// Pixel -> normalized undistorted (x, y, 1) (a ray, not unit length).
  Eigen::Vector3d unproject(const Eigen::Vector2d& uv) const;

  /// The same camera for an image resized by `factor` (> 0): size rounded
  /// like cv::resize, fx, fy scaled, principal point mapped with the
  /// pixel-centre convention (c' = factor * (c + 0.5) - 0.5). Distortion is
  /// unchanged (it acts on normalized coordinates).
  CameraModel scaled(double factor) const;

  /// True if uv is finite and at least `border` pixels inside the image.
  bool in_image(const Eigen::Vector2d& uv, double border = 0.0) const;

 private:
  int width_, height_;
  double fx_, fy_, cx_, cy_;
  DistortionModel model_;
  std::vector<double> coeffs_;
};

}  // namespace crvios::core
