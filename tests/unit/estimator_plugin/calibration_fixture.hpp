// ABI calibrations and frames for the glue tests.
#pragma once

#include <crvios/types.h>

#include <vector>

namespace test {

inline crvios_camera_calibration camera(double x_offset_m) {
  crvios_camera_calibration c{};
  c.struct_size = sizeof c;
  c.camera_model = CRVIOS_CAMERA_PINHOLE;
  c.distortion_model = CRVIOS_DISTORTION_NONE;
  c.width = 64;
  c.height = 48;
  c.intrinsics[0] = c.intrinsics[1] = 50.0;
  c.intrinsics[2] = 31.5;
  c.intrinsics[3] = 23.5;
  // 90 degrees about z, then a baseline along the IMU's x.
  const double T[16] = {0, -1, 0, x_offset_m, 1, 0, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
  for (int k = 0; k < 16; ++k) c.T_i_c[k] = T[k];
  c.rate_hz = 20;
  return c;
}

inline crvios_calibration calibration(uint32_t cameras) {
  crvios_calibration c{};
  c.struct_size = sizeof c;
  c.camera_count = cameras;
  for (uint32_t k = 0; k < cameras; ++k) c.cameras[k] = camera(0.1 * k);
  c.imu.struct_size = sizeof c.imu;
  c.imu.rate_hz = 200;
  c.imu.gyro_noise_density = 1.7e-4;
  c.imu.gyro_random_walk = 1.9e-5;
  c.imu.accel_noise_density = 2.0e-3;
  c.imu.accel_random_walk = 3.0e-3;
  c.imu.gravity_magnitude = 9.81;
  return c;
}

/// Grey images of the fixture's size for the given cameras, in that order.
struct Frame {
  std::vector<uint8_t> pixels = std::vector<uint8_t>(64 * 48, 100);
  std::vector<crvios_image> images;
  crvios_frame frame{};
  Frame(int64_t t_ns, std::vector<uint32_t> cameras) {
    for (uint32_t c : cameras)
      images.push_back({sizeof(crvios_image), 64, 48, 64, CRVIOS_PIXEL_GRAY8, c, pixels.data()});
    frame = {sizeof frame, static_cast<uint32_t>(images.size()), t_ns, images.data()};
  }
};

}  // namespace test
