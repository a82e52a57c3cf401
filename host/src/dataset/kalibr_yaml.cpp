#include "crvios/host/dataset/kalibr.hpp"

#include "crvios/host/error.hpp"
#include "dataset/yaml_reader.hpp"

#include <cmath>
#include <cstdio>

namespace crvios::dataset {

namespace {

using detail::YamlMap;

// Kalibr prints its estimates in full double precision, so two transforms
// written from one estimate agree far below this; more is a hand edit.
constexpr double kChainTolerance = 1e-6;

double max_abs_difference(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  return (a.matrix() - b.matrix()).cwiseAbs().maxCoeff();
}

std::string scientific(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g", v);
  return buf;
}

// T_cam_imu of camera k: its own, or the chain from the previous camera.
Eigen::Isometry3d camera_from_imu(const YamlMap& cam, size_t k, const std::string& name,
                                  const std::vector<Eigen::Isometry3d>& T_cam_imu_before,
                                  std::vector<std::string>& notes) {
  const bool direct = cam.has("T_cam_imu");
  const bool chained = k > 0 && cam.has("T_cn_cnm1");
  if (!direct && !chained) {
    const std::string expected = k == 0 ? "a 4x4 matrix: IMU frame -> cam0 frame"
                                        : "a 4x4 matrix T_cam_imu (IMU -> " + name + ") or T_cn_cnm1 (cam" +
                                              std::to_string(k - 1) + " -> " + name + ")";
    cam.node("T_cam_imu", expected);  // throws: names the key and its mapping's line
  }
  if (!chained) return cam.transform_rows("T_cam_imu");
  const Eigen::Isometry3d via_chain = cam.transform_rows("T_cn_cnm1") * T_cam_imu_before.back();
  if (!direct) {
    notes.push_back(cam.path() + ": " + name + " has no T_cam_imu; " + cam.key_path("T_cn_cnm1") + " * cam" +
                    std::to_string(k - 1) + ".T_cam_imu used");
    return via_chain;
  }
  const Eigen::Isometry3d own = cam.transform_rows("T_cam_imu");
  const double difference = max_abs_difference(own, via_chain);
  if (difference > kChainTolerance)
    cam.fail(cam.node("T_cn_cnm1", ""), "T_cn_cnm1",
             "disagrees with " + cam.key_path("T_cam_imu") + ": T_cn_cnm1 * cam" + std::to_string(k - 1) +
                 ".T_cam_imu differs from it by up to " + scientific(difference) + " (tolerance " +
                 scientific(kChainTolerance) + "); the file is inconsistent: remove one of the two keys");
  notes.push_back(cam.path() + ": " + cam.key_path("T_cam_imu") + " used; " + cam.key_path("T_cn_cnm1") +
                  " agrees with it (difference " + scientific(difference) + ")");
  return own;
}

template <class F>
auto reading(const std::string& path, F&& f) {
  try {
    return f();
  } catch (const YAML::Exception& e) {
    throw InputError::at(path, e.mark.line + 1, "unexpected YAML structure: " + e.msg);
  }
}

}  // namespace

KalibrCameras read_kalibr_camchain(const std::string& path, int cameras) {
  if (cameras < 1) throw InputError(path + ": at least one camera must be read, got " + std::to_string(cameras));
  return reading(path, [&] {
    const YamlMap root(path, detail::load_yaml_map(path));
    KalibrCameras out;
    std::vector<Eigen::Isometry3d> T_cam_imu;
    for (int k = 0; k < cameras; ++k) {
      const std::string name = "cam" + std::to_string(k);
      const YamlMap cam = root.child(
          name.c_str(), "the calibration of " + name +
                            (k > 0 ? " (the profile runs " + std::to_string(cameras) + " cameras)" : std::string()));
      CameraCalibration c;
      c.name = name;
      c.rate_hz = 0;
      cam.read_pinhole(c, "distortion_coeffs");
      T_cam_imu.push_back(camera_from_imu(cam, static_cast<size_t>(k), name, T_cam_imu, out.notes));
      c.T_b_c = T_cam_imu.back().inverse();
      double shift_s = 0;
      if (cam.has("timeshift_cam_imu")) {
        const char* expected = "seconds, t_imu = t_cam + timeshift_cam_imu";
        shift_s = cam.number("timeshift_cam_imu", expected);
        if (std::abs(shift_s) > kMaxTimeshiftS)
          cam.fail(cam.node("timeshift_cam_imu", expected), "timeshift_cam_imu",
                   "expected " + std::string(expected) + " with |timeshift| <= " + scientific(kMaxTimeshiftS) +
                       " s, found " + cam.node("timeshift_cam_imu", expected).Scalar() +
                       " (a camera-IMU clock offset is milliseconds: is it in the wrong unit?)");
      }
      out.timeshift_cam_imu_ns.push_back(static_cast<int64_t>(std::llround(shift_s * 1e9)));
      out.cameras.push_back(std::move(c));
    }
    return out;
  });
}

ImuCalibration read_kalibr_imu(const std::string& path) {
  return reading(path, [&] {
    const YamlMap root(path, detail::load_yaml_map(path));
    // Kalibr reads a flat file and writes its results under imu0.
    const bool nested = root.has("imu0") && !root.has("update_rate");
    const YamlMap r = nested ? root.child("imu0", "the IMU's noise model") : root;
    ImuCalibration imu;
    imu.T_b_i = Eigen::Isometry3d::Identity();
    imu.rate_hz = r.positive("update_rate", "the IMU sample rate in Hz");
    detail::read_imu_noise(r, imu);
    return imu;
  });
}

}  // namespace crvios::dataset
