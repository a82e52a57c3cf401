#include "crvios/host/calibration.hpp"

#include <algorithm>
#include <stdexcept>

namespace crvios {

namespace {

Eigen::Isometry3d from_row_major(const double (&m)[16]) {
  Eigen::Matrix4d T;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) T(r, c) = m[4 * r + c];
  Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
  // Re-orthonormalize: published extrinsics carry 1e-6-level rounding.
  const Eigen::Quaterniond q(T.block<3, 3>(0, 0));
  out.linear() = q.normalized().toRotationMatrix();
  out.translation() = T.block<3, 1>(0, 3);
  return out;
}

}  // namespace

Calibration Calibration::euroc() {
  Calibration c;
  CameraCalibration cam0;
  cam0.name = "cam0";
  cam0.width = 752;
  cam0.height = 480;
  cam0.fx = 458.654;
  cam0.fy = 457.296;
  cam0.cx = 367.215;
  cam0.cy = 248.375;
  cam0.distortion = Distortion::Radtan;
  cam0.distortion_coefficients = {-0.28340811, 0.07395907, 0.00019359, 1.76187114e-05};
  cam0.T_b_c = from_row_major({0.0148655429818, -0.999880929698, 0.00414029679422, -0.0216401454975,  //
                               0.999557249008, 0.0149672133247, 0.025715529948, -0.064676986768,     //
                               -0.0257744366974, 0.00375618835797, 0.999660727178, 0.00981073058949,  //
                               0.0, 0.0, 0.0, 1.0});
  CameraCalibration cam1 = cam0;
  cam1.name = "cam1";
  cam1.fx = 457.587;
  cam1.fy = 456.134;
  cam1.cx = 379.999;
  cam1.cy = 255.238;
  cam1.distortion_coefficients = {-0.28368365, 0.07451284, -0.00010473, -3.55590700e-05};
  cam1.T_b_c = from_row_major({0.0125552670891, -0.999755099723, 0.0182237714554, -0.0198435579556,  //
                               0.999598781151, 0.0130119051815, 0.0251588363115, 0.0453689425024,     //
                               -0.0253898008918, 0.0179005838253, 0.999517347078, 0.00786212447038,   //
                               0.0, 0.0, 0.0, 1.0});
  c.cameras = {cam0, cam1};
  c.imu.rate_hz = 200.0;
  c.imu.gyro_noise_density = 1.6968e-04;
  c.imu.gyro_random_walk = 1.9393e-05;
  c.imu.accel_noise_density = 2.0000e-3;
  c.imu.accel_random_walk = 3.0000e-3;
  c.imu.gravity_magnitude = 9.81;
  return c;
}

crvios_calibration Calibration::to_abi() const {
  if (cameras.size() > CRVIOS_MAX_CAMERAS) throw std::invalid_argument("too many cameras for the ABI");
  crvios_calibration out{};
  out.struct_size = sizeof out;
  out.camera_count = static_cast<uint32_t>(cameras.size());
  for (size_t k = 0; k < cameras.size(); ++k) {
    const CameraCalibration& cam = cameras[k];
    crvios_camera_calibration& a = out.cameras[k];
    a.struct_size = sizeof a;
    a.camera_model = CRVIOS_CAMERA_PINHOLE;
    a.distortion_model = cam.distortion == Distortion::Radtan        ? CRVIOS_DISTORTION_RADTAN
                         : cam.distortion == Distortion::Equidistant ? CRVIOS_DISTORTION_EQUIDISTANT
                                                                     : CRVIOS_DISTORTION_NONE;
    a.width = static_cast<uint32_t>(cam.width);
    a.height = static_cast<uint32_t>(cam.height);
    a.intrinsics[0] = cam.fx;
    a.intrinsics[1] = cam.fy;
    a.intrinsics[2] = cam.cx;
    a.intrinsics[3] = cam.cy;
    a.distortion_count = static_cast<uint32_t>(std::min<size_t>(cam.distortion_coefficients.size(), 8));
    for (uint32_t j = 0; j < a.distortion_count; ++j) a.distortion[j] = cam.distortion_coefficients[j];
    const Eigen::Matrix4d T = T_i_c(k).matrix();
    for (int r = 0; r < 4; ++r)
      for (int cc = 0; cc < 4; ++cc) a.T_i_c[4 * r + cc] = T(r, cc);
    a.rate_hz = cam.rate_hz;
    a.time_offset_ns = 0;
  }
  out.imu.struct_size = sizeof out.imu;
  out.imu.rate_hz = imu.rate_hz;
  out.imu.gyro_noise_density = imu.gyro_noise_density;
  out.imu.gyro_random_walk = imu.gyro_random_walk;
  out.imu.accel_noise_density = imu.accel_noise_density;
  out.imu.accel_random_walk = imu.accel_random_walk;
  out.imu.gravity_magnitude = imu.gravity_magnitude;
  return out;
}

}  // namespace crvios
