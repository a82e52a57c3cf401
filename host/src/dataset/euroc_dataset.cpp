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
#include <mutex>

namespace crvios::dataset {

namespace fs = std::filesystem;
using detail::CameraEntry;

namespace {

struct FrameEntry {
  int64_t t_ns = 0;
  std::vector<std::string> paths;    // one PNG per camera
  std::vector<std::string> sources;  // "<data.csv>:<line>" per camera, for messages
  bool bad = false;                  // found undecodable; skipped from then on (guarded by Impl::mutex)
};

std::string where(const std::string& csv, long line) { return csv + ":" + std::to_string(line); }

void require_dir(const fs::path& p, const std::string& what) {
  std::error_code ec;
  if (!fs::is_directory(p, ec)) throw InputError::at(p.string(), 0, "missing folder (expected " + what + ")");
}

void require_file(const fs::path& p, const std::string& what) {
  std::error_code ec;
  if (!fs::is_regular_file(p, ec)) throw InputError::at(p.string(), 0, "missing file (expected " + what + ")");
}

std::string size_text(int w, int h) { return std::to_string(w) + "x" + std::to_string(h); }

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

// Kalibr gives no frame rate: the median interval of the stamps, which a
// dropped frame or two does not move.
double stamp_rate_hz(const std::vector<CameraEntry>& entries, const std::string& csv) {
  if (entries.size() < 2)
    throw InputError::at(csv, 0,
                         "lists one image only: the frame rate cannot be derived from the stamps (Kalibr's camchain "
                         "has no rate)");
  std::vector<int64_t> intervals;
  for (size_t k = 1; k < entries.size(); ++k) intervals.push_back(entries[k].t_ns - entries[k - 1].t_ns);
  const auto middle = intervals.begin() + static_cast<std::ptrdiff_t>(intervals.size() / 2);
  std::nth_element(intervals.begin(), middle, intervals.end());
  return 1e9 / static_cast<double>(*middle);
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

struct EurocDataset::Impl {
  std::string mav0;
  OpenOptions options;
  Calibration calibration;
  /// Where camera k's calibration was read, for messages.
  std::vector<std::string> calibration_sources;
  /// Added to the cameras' data.csv stamps (Kalibr's timeshift_cam_imu).
  int64_t camera_time_shift_ns = 0;
  std::optional<std::string> groundtruth;
  std::vector<ImuSample> imu;  // the streamed span
  size_t imu_in_file = 0;
  std::vector<FrameEntry> frames;
  std::vector<int64_t> frame_times;
  size_t imu_pos = 0;
  size_t frame_pos = 0;
  SkipCounts skips;
  std::vector<std::string> warnings;
  // Deferred decoding (load_images) may run on a consumer thread while
  // next() runs on the reader's: guards FrameEntry::bad, skips, warnings.
  std::mutex mutex;

  void read_calibration(const fs::path& dir);
  void read_kalibr_calibration(const fs::path& dir);
  void build_frames(const fs::path& dir);
  void read_imu(const fs::path& dir);
  void drop_implausible_imu(const std::string& csv, std::vector<ImuSample>& all, std::vector<long>& lines);
  void warn_saturated_imu(const std::string& csv, const std::vector<ImuSample>& all, const std::vector<long>& lines);
  /// Frames before the first or after the last IMU sample: counted, logged, not streamed.
  void drop_frames_outside(const std::string& csv, int64_t first_imu, int64_t last_imu);
  bool load(FrameEntry& entry, Frame& frame, std::string* error);
};

void EurocDataset::Impl::read_calibration(const fs::path& dir) {
  if (!options.kalibr_camchain.empty()) {
    read_kalibr_calibration(dir);
    return;
  }
  if (!options.kalibr_imu.empty())
    throw InputError::at(options.kalibr_imu, 0,
                         "a Kalibr imu.yaml is read only with the Kalibr camchain-imucam.yaml of the same "
                         "calibration (its camera extrinsics are relative to that IMU)");
  calibration = read_calibration_files(dir, options.cameras);
  for (const CameraCalibration& cam : calibration.cameras) calibration_sources.push_back(cam.name + "/sensor.yaml");
}

void EurocDataset::Impl::read_kalibr_calibration(const fs::path& dir) {
  const std::string& camchain = options.kalibr_camchain;
  KalibrCameras chain = read_kalibr_camchain(camchain, options.cameras);
  if (!options.kalibr_imu.empty()) {
    calibration.imu = read_kalibr_imu(options.kalibr_imu);
  } else {
    const fs::path yaml = dir / "imu0" / "sensor.yaml";
    std::error_code ec;
    if (!fs::is_regular_file(yaml, ec))
      throw InputError::at(yaml.string(), 0,
                           "missing file: with the Kalibr camchain " + camchain +
                               " and no Kalibr imu.yaml, the IMU noise densities, random walks and rate come from "
                               "this file; give Kalibr's imu.yaml (crvios run --imu FILE)");
    calibration.imu = detail::read_imu_yaml(yaml.string());
    warnings.push_back("IMU noise model and rate from " + yaml.string() + " (no Kalibr imu.yaml given)");
  }
  for (size_t k = 0; k < chain.cameras.size(); ++k) {
    CameraCalibration cam = std::move(chain.cameras[k]);
    // Kalibr's extrinsics are relative to the IMU; the body frame is the one
    // the IMU's own calibration names (identity with a Kalibr imu.yaml).
    cam.T_b_c = calibration.imu.T_b_i * cam.T_b_c;
    calibration_sources.push_back(camchain + " (" + cam.name + ")");
    calibration.cameras.push_back(std::move(cam));
  }
  camera_time_shift_ns = chain.timeshift_cam_imu_ns.front();
  for (size_t k = 1; k < chain.timeshift_cam_imu_ns.size(); ++k)
    if (chain.timeshift_cam_imu_ns[k] != camera_time_shift_ns)
      warnings.push_back(camchain + ": cam" + std::to_string(k) + ".timeshift_cam_imu (" +
                         std::to_string(chain.timeshift_cam_imu_ns[k]) + " ns) differs from cam0's (" +
                         std::to_string(camera_time_shift_ns) +
                         " ns); stereo frames are paired on their data.csv stamps and take cam0's shift");
  for (std::string& note : chain.notes) warnings.push_back(std::move(note));
  if (camera_time_shift_ns != 0)
    warnings.push_back(camchain + ": camera stamps shifted by cam0.timeshift_cam_imu = " +
                       std::to_string(camera_time_shift_ns) + " ns onto the IMU clock (t_imu = t_cam + shift)");
}

void EurocDataset::Impl::build_frames(const fs::path& dir) {
  std::vector<std::vector<CameraEntry>> lists;
  std::vector<std::string> csvs;
  for (int k = 0; k < options.cameras; ++k) {
    const fs::path cam = dir / ("cam" + std::to_string(k));
    require_file(cam / "data.csv", "the image index: #timestamp [ns],filename");
    require_dir(cam / "data", "the folder of the PNG images listed in data.csv");
    csvs.push_back((cam / "data.csv").string());
    lists.push_back(detail::read_camera_csv(csvs.back()));
    if (lists.back().empty()) throw InputError::at(csvs.back(), 0, "lists no image (expected rows t_ns,filename)");
    if (!options.kalibr_camchain.empty())
      calibration.cameras[static_cast<size_t>(k)].rate_hz = stamp_rate_hz(lists.back(), csvs.back());
  }

  // Stereo pairs by timestamp: a merge of the two sorted lists; an entry
  // with no partner within the tolerance costs that frame.
  std::vector<std::vector<const CameraEntry*>> tuples;
  if (options.cameras == 1) {
    for (const CameraEntry& e : lists[0]) tuples.push_back({&e});
  } else {
    const std::vector<CameraEntry>& a = lists[0];
    const std::vector<CameraEntry>& b = lists[1];
    size_t i = 0, j = 0;
    auto unpaired = [&](int cam, const CameraEntry& e) {
      ++skips.unpaired_frames;
      warnings.push_back(where(csvs[static_cast<size_t>(cam)], e.line) + ": cam" + std::to_string(cam) + " frame " +
                         std::to_string(e.t_ns) + " has no cam" + std::to_string(1 - cam) + " frame within " +
                         std::to_string(options.pair_tolerance_ns) + " ns; stereo frame skipped");
    };
    while (i < a.size() || j < b.size()) {
      if (i < a.size() && j < b.size() && std::llabs(a[i].t_ns - b[j].t_ns) <= options.pair_tolerance_ns) {
        tuples.push_back({&a[i++], &b[j++]});
      } else if (j >= b.size() || (i < a.size() && a[i].t_ns < b[j].t_ns)) {
        unpaired(0, a[i++]);
      } else {
        unpaired(1, b[j++]);
      }
    }
  }

  for (const auto& tuple : tuples) {
    FrameEntry f;
    f.t_ns = tuple[0]->t_ns + camera_time_shift_ns;
    bool present = true;
    for (size_t k = 0; k < tuple.size(); ++k) {
      const fs::path png = dir / ("cam" + std::to_string(k)) / "data" / tuple[k]->filename;
      f.paths.push_back(png.string());
      f.sources.push_back(where(csvs[k], tuple[k]->line));
      std::error_code ec;
      if (!fs::is_regular_file(png, ec)) {
        ++skips.missing_images;
        warnings.push_back(f.sources.back() + ": image " + png.string() + " is listed but missing; frame " +
                           std::to_string(f.t_ns) + " skipped");
        present = false;
        continue;
      }
      // A wrong size or depth is a wrong calibration or a wrong folder, not
      // damage: caught here, before a run starts.
      const CameraCalibration& cal = calibration.cameras[k];
      const auto header = detail::read_png_header(png.string());
      if (!header) continue;
      if (header->width != cal.width || header->height != cal.height)
        throw InputError::at(png.string(), 0,
                             "image is " + size_text(header->width, header->height) + " but " + calibration_sources[k] +
                                 " gives resolution " + size_text(cal.width, cal.height) +
                                 " (listed at " + f.sources.back() + ")");
      // Decoding to 8 bits would divide by 256: a 10- or 12-bit camera's
      // frames would come out nearly black, with nothing said.
      if (header->bit_depth == 16)
        throw InputError::at(png.string(), 0,
                             "16-bit PNG (listed at " + f.sources.back() +
                                 "); the estimators take 8-bit grey images: convert the sequence to 8 bits, "
                                 "scaling by the camera's real bit depth");
      if (header->colour_type != 0 && ++skips.colour_images <= 10)
        warnings.push_back(f.sources.back() + ": image " + png.string() +
                           " is in colour (PNG colour type " + std::to_string(header->colour_type) +
                           "); decoded to grey");
    }
    if (present) {
      frame_times.push_back(f.t_ns);
      frames.push_back(std::move(f));
    }
  }
  if (frames.empty())
    throw InputError::at(dir.string(), 0,
                         "no usable frame: every image is unpaired or missing (see the data.csv files of the cameras)");
}

void EurocDataset::Impl::read_imu(const fs::path& dir) {
  const fs::path csv = dir / "imu0" / "data.csv";
  require_file(csv, "the IMU samples: #timestamp [ns],w_x,w_y,w_z [rad/s],a_x,a_y,a_z [m/s^2]");
  std::vector<long> lines;
  std::vector<ImuSample> all = detail::read_imu_csv(csv.string(), &lines);
  imu_in_file = all.size();
  if (all.empty()) throw InputError::at(csv.string(), 0, "lists no IMU sample");
  drop_implausible_imu(csv.string(), all, lines);
  if (all.empty()) throw InputError::at(csv.string(), 0, "no plausible IMU sample (see the rows listed in log.txt)");
  warn_saturated_imu(csv.string(), all, lines);
  drop_frames_outside(csv.string(), all.front().t_ns, all.back().t_ns);

  const int64_t first_frame = frames.front().t_ns, last_frame = frames.back().t_ns;

  auto begin = all.begin();
  if (options.imu_lead_s >= 0 && options.imu_lead_s < 1e6) {
    const int64_t from = first_frame - static_cast<int64_t>(std::llround(options.imu_lead_s * 1e9));
    begin = std::lower_bound(all.begin(), all.end(), from, [](const ImuSample& s, int64_t t) { return s.t_ns < t; });
  }
  auto end = all.end();
  if (options.trim_imu_after_last_frame) {
    end = std::lower_bound(begin, all.end(), last_frame, [](const ImuSample& s, int64_t t) { return s.t_ns < t; });
    if (end != all.end()) ++end;
  }
  imu.assign(begin, end);

  // A gap in the IMU stream silently stretches one propagation step; say so.
  const double period_ns = 1e9 / calibration.imu.rate_hz;
  size_t gaps = 0;
  for (size_t k = 1; k < imu.size(); ++k) {
    const int64_t dt = imu[k].t_ns - imu[k - 1].t_ns;
    if (static_cast<double>(dt) > 4.0 * period_ns && ++gaps <= 10)
      warnings.push_back(csv.string() + ": gap of " + std::to_string(static_cast<double>(dt) * 1e-6) +
                         " ms in the IMU samples after " + std::to_string(imu[k - 1].t_ns) + " ns (rate_hz " +
                         std::to_string(calibration.imu.rate_hz) + ")");
  }
  if (gaps > 10) warnings.push_back(csv.string() + ": " + std::to_string(gaps - 10) + " more IMU gaps not listed");
  skips.imu_gaps = gaps;
}

void EurocDataset::Impl::drop_implausible_imu(const std::string& csv, std::vector<ImuSample>& all,
                                              std::vector<long>& lines) {
  size_t kept = 0;
  for (size_t k = 0; k < all.size(); ++k) {
    const bool plausible = all[k].gyro_i.cwiseAbs().maxCoeff() <= kMaxGyroRadPerS &&
                           all[k].accel_i.cwiseAbs().maxCoeff() <= kMaxAccelMPerS2;
    if (!plausible) {
      if (++skips.imu_implausible <= 10)
        warnings.push_back(where(csv, lines[k]) + ": IMU sample at " + std::to_string(all[k].t_ns) +
                           " ns has a component beyond what an IMU measures (|w| <= " +
                           std::to_string(static_cast<int>(kMaxGyroRadPerS)) + " rad/s, |a| <= " +
                           std::to_string(static_cast<int>(kMaxAccelMPerS2)) + " m/s^2); sample skipped");
      continue;
    }
    all[kept] = all[k];
    lines[kept] = lines[k];
    ++kept;
  }
  if (skips.imu_implausible > 10)
    warnings.push_back(csv + ": " + std::to_string(skips.imu_implausible - 10) + " more implausible IMU samples skipped");
  all.resize(kept);
  lines.resize(kept);
}

void EurocDataset::Impl::warn_saturated_imu(const std::string& csv, const std::vector<ImuSample>& all,
                                            const std::vector<long>& lines) {
  // A clipped axis sits at exactly its range for many samples in a row;
  // noise makes that improbable for a true reading. Only magnitudes no
  // vehicle at rest shows count (quantized data repeats small values).
  constexpr size_t kMinRun = 5;
  const char* const kAxis[6] = {"gyro x", "gyro y", "gyro z", "accel x", "accel y", "accel z"};
  auto value = [&](size_t k, int axis) { return axis < 3 ? all[k].gyro_i[axis] : all[k].accel_i[axis - 3]; };
  std::vector<bool> saturated(all.size(), false);
  for (int axis = 0; axis < 6; ++axis) {
    double peak = 0;
    for (size_t k = 0; k < all.size(); ++k) peak = std::max(peak, std::abs(value(k, axis)));
    if (peak < (axis < 3 ? 2.0 : 19.6)) continue;
    for (size_t k = 0; k < all.size();) {
      size_t end = k;
      while (end < all.size() && std::abs(value(end, axis)) == peak) ++end;
      if (end - k >= kMinRun) {
        for (size_t i = k; i < end; ++i) saturated[i] = true;
        warnings.push_back(csv + ":" + std::to_string(lines[k]) + "-" + std::to_string(lines[end - 1]) + ": " +
                           kAxis[axis] + " stays at its largest magnitude " + std::to_string(peak) + " for " +
                           std::to_string(end - k) + " samples: the IMU saturated (clipped at its range); the "
                           "estimate over this span is unreliable");
      }
      k = std::max(end, k + 1);
    }
  }
  skips.imu_saturated = static_cast<size_t>(std::count(saturated.begin(), saturated.end(), true));
}

void EurocDataset::Impl::drop_frames_outside(const std::string& csv, int64_t first_imu, int64_t last_imu) {
  std::vector<FrameEntry> inside;
  for (FrameEntry& f : frames) {
    if (f.t_ns >= first_imu && f.t_ns <= last_imu) {
      inside.push_back(std::move(f));
      continue;
    }
    if (++skips.frames_outside_imu <= 10)
      warnings.push_back(f.sources.front() + ": frame " + std::to_string(f.t_ns) + " lies " +
                         (f.t_ns < first_imu ? "before the first" : "after the last") + " IMU sample of " + csv +
                         " (" + std::to_string(first_imu) + ".." + std::to_string(last_imu) +
                         " ns): no inertial data reaches it; frame skipped");
  }
  if (skips.frames_outside_imu > 10)
    warnings.push_back(csv + ": " + std::to_string(skips.frames_outside_imu - 10) +
                       " more frames outside the IMU's time span skipped");
  if (inside.empty())
    throw InputError::at(csv, 0,
                         "no frame lies within the IMU samples' time span (" + std::to_string(first_imu) + ".." +
                             std::to_string(last_imu) + " ns; the frames span " + std::to_string(frames.front().t_ns) + ".." +
                             std::to_string(frames.back().t_ns) + " ns from " + frames.front().sources.front() +
                             "): the camera and IMU clocks disagree");
  frames = std::move(inside);
  frame_times.clear();
  for (const FrameEntry& f : frames) frame_times.push_back(f.t_ns);
}

bool EurocDataset::Impl::load(FrameEntry& entry, Frame& frame, std::string* error) {
  // Decoding runs unlocked (it is the expensive part and touches only this
  // frame); the bookkeeping of a failure is locked.
  frame.images.resize(entry.paths.size());
  for (size_t k = 0; k < entry.paths.size(); ++k) {
    cv::Mat image;
    std::string reason = "cannot be decoded";
    std::error_code ec;
    const bool exists = fs::is_regular_file(entry.paths[k], ec);
    if (!exists) {
      reason = "is missing (removed after the dataset was opened)";
    } else {
      try {
        image = cv::imread(entry.paths[k], cv::IMREAD_GRAYSCALE);
      } catch (const cv::Exception& e) {
        // OpenCV throws rather than returns empty for some damage (e.g. an
        // absurd size in a non-PNG header).
        reason += std::string(" (") + e.err + ")";
      }
    }
    if (image.empty()) {
      const std::string message = entry.sources[k] + ": image " + entry.paths[k] + " " + reason + "; frame " +
                                  std::to_string(entry.t_ns) + " skipped";
      std::lock_guard<std::mutex> lock(mutex);
      ++(exists ? skips.unreadable_images : skips.missing_images);
      warnings.push_back(message);
      entry.bad = true;
      if (error != nullptr) *error = message;
      frame.images.clear();
      return false;
    }
    const CameraCalibration& cal = calibration.cameras[k];
    if (image.cols != cal.width || image.rows != cal.height)
      throw InputError::at(entry.paths[k], 0,
                           "image is " + size_text(image.cols, image.rows) + " but " + calibration_sources[k] +
                               " gives resolution " + size_text(cal.width, cal.height));
    frame.images[k] = std::move(image);
  }
  frame.t_ns = entry.t_ns;
  frame.paths = entry.paths;
  return true;
}

EurocDataset EurocDataset::open(const std::string& root, const OpenOptions& options) {
  check_cameras(options.cameras);
  if (options.pair_tolerance_ns < 0)
    throw InputError("dataset pair tolerance must be >= 0 ns, got " + std::to_string(options.pair_tolerance_ns));
  if (std::isnan(options.imu_lead_s)) throw InputError("dataset IMU lead must be a number of seconds, got NaN");
  const fs::path dir = resolve_mav0(root);
  std::error_code ec;

  auto impl = std::make_unique<Impl>();
  impl->mav0 = dir.lexically_normal().string();
  impl->options = options;
  impl->read_calibration(dir);
  impl->build_frames(dir);
  impl->read_imu(dir);
  const fs::path gt = dir / "state_groundtruth_estimate0" / "data.csv";
  if (fs::is_regular_file(gt, ec)) impl->groundtruth = gt.string();
  return EurocDataset(std::move(impl));
}

EurocDataset::EurocDataset(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
EurocDataset::EurocDataset(EurocDataset&&) noexcept = default;
EurocDataset& EurocDataset::operator=(EurocDataset&&) noexcept = default;
EurocDataset::~EurocDataset() = default;

const std::string& EurocDataset::mav0_path() const { return impl_->mav0; }
const Calibration& EurocDataset::calibration() const { return impl_->calibration; }
std::optional<std::string> EurocDataset::groundtruth_path() const { return impl_->groundtruth; }
size_t EurocDataset::frame_count() const { return impl_->frames.size(); }
size_t EurocDataset::imu_count() const { return impl_->imu.size(); }
size_t EurocDataset::imu_count_in_file() const { return impl_->imu_in_file; }

int64_t EurocDataset::start_ns() const {
  const int64_t f = impl_->frames.front().t_ns;
  return impl_->imu.empty() ? f : std::min(f, impl_->imu.front().t_ns);
}

int64_t EurocDataset::end_ns() const {
  const int64_t f = impl_->frames.back().t_ns;
  return impl_->imu.empty() ? f : std::max(f, impl_->imu.back().t_ns);
}

double EurocDataset::duration_s() const { return static_cast<double>(end_ns() - start_ns()) * 1e-9; }
double EurocDataset::camera_rate_hz() const { return impl_->calibration.cameras.front().rate_hz; }
const std::vector<int64_t>& EurocDataset::frame_times_ns() const { return impl_->frame_times; }

bool EurocDataset::next(Event& out) { return next(out, true); }

bool EurocDataset::next(Event& out, bool load_images) {
  Impl& s = *impl_;
  for (;;) {
    const bool has_imu = s.imu_pos < s.imu.size();
    const bool has_frame = s.frame_pos < s.frames.size();
    if (!has_imu && !has_frame) return false;
    if (has_imu && (!has_frame || s.imu[s.imu_pos].t_ns <= s.frames[s.frame_pos].t_ns)) {
      out.kind = Event::Kind::Imu;
      out.imu = s.imu[s.imu_pos++];
      return true;
    }
    const size_t index = s.frame_pos++;
    FrameEntry& entry = s.frames[index];
    bool bad = false;
    {
      std::lock_guard<std::mutex> lock(s.mutex);
      bad = entry.bad;
    }
    if (bad) continue;
    if (load_images) {
      if (!s.load(entry, out.frame, nullptr)) continue;
    } else {
      out.frame.images.clear();
      out.frame.t_ns = entry.t_ns;
      out.frame.paths = entry.paths;
    }
    out.kind = Event::Kind::Frame;
    out.frame.index = index;
    return true;
  }
}

bool EurocDataset::load_images(Frame& frame, std::string* error) {
  Impl& s = *impl_;
  if (frame.index >= s.frames.size()) {
    if (error != nullptr) *error = "frame index " + std::to_string(frame.index) + " is not in the dataset";
    return false;
  }
  FrameEntry& entry = s.frames[frame.index];
  {
    std::lock_guard<std::mutex> lock(s.mutex);
    if (entry.bad) {
      if (error != nullptr) *error = "frame " + std::to_string(entry.t_ns) + " was found undecodable before";
      return false;
    }
  }
  return s.load(entry, frame, error);
}

void EurocDataset::rewind() {
  impl_->imu_pos = 0;
  impl_->frame_pos = 0;
}

const SkipCounts& EurocDataset::skips() const { return impl_->skips; }
const std::vector<std::string>& EurocDataset::warnings() const { return impl_->warnings; }

}  // namespace crvios::dataset
