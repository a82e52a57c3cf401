#include "crvios/host/dataset/euroc.hpp"

#include "crvios/host/dataset/kalibr.hpp"
#include "crvios/host/error.hpp"
#include "dataset/euroc_index.hpp"
#include "dataset/png_header.hpp"
#include "dataset/sensor_yaml.hpp"

#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>

namespace crvios::dataset {

namespace fs = std::filesystem;

namespace {

void require_dir(const fs::path& p, const std::string& what) {
  std::error_code ec;
  if (!fs::is_directory(p, ec)) throw InputError::at(p.string(), 0, "missing folder (expected " + what + ")");
}

void require_file(const fs::path& p, const std::string& what) {
  std::error_code ec;
  if (!fs::is_regular_file(p, ec)) throw InputError::at(p.string(), 0, "missing file (expected " + what + ")");
}

void check_cameras(int cameras) {
  if (cameras != 1 && cameras != 2)
    throw InputError("dataset cameras must be 1 (mono) or 2 (stereo), got " + std::to_string(cameras));
}

// root may be the folder holding mav0/ or mav0 itself.
fs::path resolve_mav0(const std::string& root) {
  fs::path dir(root);
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw InputError::at(root, 0, "missing folder (expected a EuRoC ASL dataset folder)");
  if (fs::is_directory(dir / "mav0", ec)) return dir / "mav0";
  if (dir.filename() == "mav0" || (dir.filename().empty() && dir.parent_path().filename() == "mav0")) return dir;
  throw InputError::at((dir / "mav0").string(), 0,
                       "missing folder (expected a EuRoC ASL dataset: <dir>/mav0/cam0, cam1, imu0)");
}

Calibration read_calibration_files(const fs::path& dir, int cameras) {
  Calibration calibration;
  for (int k = 0; k < cameras; ++k) {
    const std::string name = "cam" + std::to_string(k);
    const fs::path cam = dir / name;
    require_dir(cam, "the " + name + " folder of a EuRoC ASL dataset: data.csv, data/*.png, sensor.yaml");
    require_file(cam / "sensor.yaml", name + " calibration (T_BS, intrinsics, distortion)");
    calibration.cameras.push_back(detail::read_camera_yaml((cam / "sensor.yaml").string(), name));
  }
  const fs::path imu = dir / "imu0";
  require_dir(imu, "the imu0 folder of a EuRoC ASL dataset: data.csv, sensor.yaml");
  require_file(imu / "sensor.yaml", "imu0 calibration (T_BS, rate, noise densities, random walks)");
  calibration.imu = detail::read_imu_yaml((imu / "sensor.yaml").string());
  return calibration;
}

}  // namespace

Calibration read_euroc_calibration(const std::string& root, int cameras) {
  check_cameras(cameras);
  return read_calibration_files(resolve_mav0(root), cameras);
}


Calibration read_calibration_folder(const std::string& dir, int cameras, std::vector<std::string>* camera_sources) {
  check_cameras(cameras);
  fs::path base(dir);
  std::error_code ec;
  if (!fs::is_directory(base, ec)) throw InputError::at(dir, 0, "missing folder (expected a folder of EuRoC sensor.yaml files)");
  if (fs::is_directory(base / "mav0", ec)) base /= "mav0";
  Calibration calibration = read_calibration_files(base, cameras);
  if (camera_sources != nullptr)
    for (const CameraCalibration& cam : calibration.cameras)
      camera_sources->push_back((base / cam.name / "sensor.yaml").string());
  return calibration;
}

void read_sequence_calibration(const std::string& own_dir, SequenceParts& parts) {
  const OpenOptions& options = parts.options;
  // A bag carries no calibration: it comes from files given beside it.
  const std::string no_own = parts.name + ": has no calibration of its own: give Kalibr's camchain-imucam.yaml "
                                          "and imu.yaml (crvios run --calib FILE --imu FILE) or a folder with "
                                          "EuRoC sensor.yaml files (--calib DIR)";
  if (options.kalibr_camchain.empty()) {
    if (!options.kalibr_imu.empty())
      throw InputError::at(options.kalibr_imu, 0,
                           "a Kalibr imu.yaml is read only with the Kalibr camchain-imucam.yaml of the same "
                           "calibration (its camera extrinsics are relative to that IMU)");
    if (!options.calibration_dir.empty()) {
      parts.calibration = read_calibration_folder(options.calibration_dir, options.cameras, &parts.calibration_sources);
      return;
    }
    if (own_dir.empty()) throw InputError(no_own);
    parts.calibration = read_calibration_files(own_dir, options.cameras);
    for (const CameraCalibration& cam : parts.calibration.cameras)
      parts.calibration_sources.push_back(cam.name + "/sensor.yaml");
    return;
  }

  const std::string& camchain = options.kalibr_camchain;
  KalibrCameras chain = read_kalibr_camchain(camchain, options.cameras);
  Calibration& calibration = parts.calibration;
  if (!options.kalibr_imu.empty()) {
    calibration.imu = read_kalibr_imu(options.kalibr_imu);
  } else {
    std::string imu_dir = own_dir;
    if (!options.calibration_dir.empty()) {
      fs::path base(options.calibration_dir);
      std::error_code ec;
      imu_dir = (fs::is_directory(base / "mav0", ec) ? base / "mav0" : base).string();
    }
    if (imu_dir.empty()) throw InputError(no_own);
    const fs::path yaml = fs::path(imu_dir) / "imu0" / "sensor.yaml";
    std::error_code ec;
    if (!fs::is_regular_file(yaml, ec))
      throw InputError::at(yaml.string(), 0,
                           "missing file: with the Kalibr camchain " + camchain +
                               " and no Kalibr imu.yaml, the IMU noise densities, random walks and rate come from "
                               "this file; give Kalibr's imu.yaml (crvios run --imu FILE)");
    calibration.imu = detail::read_imu_yaml(yaml.string());
    parts.warnings.push_back("IMU noise model and rate from " + yaml.string() + " (no Kalibr imu.yaml given)");
  }
  for (size_t k = 0; k < chain.cameras.size(); ++k) {
    CameraCalibration cam = std::move(chain.cameras[k]);
    // Kalibr's extrinsics are relative to the IMU; the body frame is the one
    // the IMU's own calibration names (identity with a Kalibr imu.yaml).
    cam.T_b_c = calibration.imu.T_b_i * cam.T_b_c;
    parts.calibration_sources.push_back(camchain + " (" + cam.name + ")");
    calibration.cameras.push_back(std::move(cam));
  }
  parts.rate_from_stamps = true;
  const int64_t shift = chain.timeshift_cam_imu_ns.front();
  parts.camera_time_shift_ns = shift;
  for (size_t k = 1; k < chain.timeshift_cam_imu_ns.size(); ++k)
    if (chain.timeshift_cam_imu_ns[k] != shift)
      parts.warnings.push_back(camchain + ": cam" + std::to_string(k) + ".timeshift_cam_imu (" +
                               std::to_string(chain.timeshift_cam_imu_ns[k]) + " ns) differs from cam0's (" +
                               std::to_string(shift) +
                               " ns); stereo frames are paired on their recorded stamps and take cam0's shift");
  for (std::string& note : chain.notes) parts.warnings.push_back(std::move(note));
  if (shift != 0)
    parts.warnings.push_back(camchain + ": camera stamps shifted by cam0.timeshift_cam_imu = " + std::to_string(shift) +
                             " ns onto the IMU clock (t_imu = t_cam + shift)");
}

namespace {

/// The PNG files of an ASL folder; handle = index into paths[camera].
class PngStore : public ImageStore {
 public:
  std::vector<std::vector<std::string>> paths;

  bool exists(size_t camera, size_t handle) override {
    std::error_code ec;
    return fs::is_regular_file(paths[camera][handle], ec);
  }

  std::optional<ImageHeader> header(size_t camera, size_t handle) override {
    const auto png = detail::read_png_header(paths[camera][handle]);
    if (!png) return std::nullopt;
    ImageHeader out;
    out.width = png->width;
    out.height = png->height;
    if (png->bit_depth == 16) out.not_8bit = "16-bit PNG";
    if (png->colour_type != 0) out.colour = "PNG colour type " + std::to_string(png->colour_type);
    return out;
  }

  cv::Mat decode(size_t camera, size_t handle, std::string& reason, bool& exists) override {
    const std::string& path = paths[camera][handle];
    std::error_code ec;
    exists = fs::is_regular_file(path, ec);
    if (!exists) {
      reason = "is missing (removed after the dataset was opened)";
      return {};
    }
    try {
      return cv::imread(path, cv::IMREAD_GRAYSCALE);
    } catch (const cv::Exception& e) {
      // OpenCV throws rather than returns empty for some damage (e.g. an
      // absurd size in a non-PNG header).
      reason += std::string(" (") + e.err + ")";
      return {};
    }
  }
};

}  // namespace

EurocDataset EurocDataset::open(const std::string& root, const OpenOptions& options) {
  check_cameras(options.cameras);
  if (options.pair_tolerance_ns < 0)
    throw InputError("dataset pair tolerance must be >= 0 ns, got " + std::to_string(options.pair_tolerance_ns));
  if (std::isnan(options.imu_lead_s)) throw InputError("dataset IMU lead must be a number of seconds, got NaN");
  const fs::path dir = resolve_mav0(root);

  SequenceParts parts;
  parts.options = options;
  parts.name = dir.string();
  read_sequence_calibration(dir.string(), parts);

  auto store = std::make_unique<PngStore>();
  for (int k = 0; k < options.cameras; ++k) {
    const fs::path cam = dir / ("cam" + std::to_string(k));
    require_file(cam / "data.csv", "the image index: #timestamp [ns],filename");
    require_dir(cam / "data", "the folder of the PNG images listed in data.csv");
    CameraIndex index;
    index.source = (cam / "data.csv").string();
    const std::vector<detail::CameraEntry> rows = detail::read_camera_csv(index.source);
    if (rows.empty()) throw InputError::at(index.source, 0, "lists no image (expected rows t_ns,filename)");
    std::vector<std::string> paths;
    for (const detail::CameraEntry& row : rows) {
      CameraIndexEntry e;
      e.t_ns = row.t_ns;
      e.position = row.line;
      e.image = (cam / "data" / row.filename).string();
      e.handle = paths.size();
      paths.push_back(e.image);
      index.entries.push_back(std::move(e));
    }
    store->paths.push_back(std::move(paths));
    parts.cameras.push_back(std::move(index));
  }

  const fs::path csv = dir / "imu0" / "data.csv";
  require_file(csv, "the IMU samples: #timestamp [ns],w_x,w_y,w_z [rad/s],a_x,a_y,a_z [m/s^2]");
  parts.imu.source = csv.string();
  parts.imu.samples = detail::read_imu_csv(parts.imu.source, &parts.imu.positions);

  const fs::path gt = dir / "state_groundtruth_estimate0" / "data.csv";
  std::error_code ec;
  if (fs::is_regular_file(gt, ec)) parts.groundtruth_path = gt.string();
  const std::string mav0 = dir.lexically_normal().string();
  return EurocDataset(Sequence(std::move(parts), std::move(store)), mav0);
}

}  // namespace crvios::dataset
