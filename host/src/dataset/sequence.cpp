#include "crvios/host/dataset/sequence.hpp"

#include "crvios/host/dataset/euroc.hpp"
#include "crvios/host/error.hpp"

#include <algorithm>
#include <cmath>
#include <mutex>

namespace crvios::dataset {

namespace {

struct FrameEntry {
  int64_t t_ns = 0;
  std::vector<std::string> paths;    // one image per camera
  std::vector<std::string> sources;  // "<source>:<position>" per camera, for messages
  std::vector<size_t> handles;       // the store's keys
  bool bad = false;                  // found undecodable; skipped from then on (guarded by Impl::mutex)
};

std::string where(const std::string& source, long position) { return source + ":" + std::to_string(position); }

std::string size_text(int w, int h) { return std::to_string(w) + "x" + std::to_string(h); }

// Kalibr gives no frame rate: the median interval of the stamps, which a
// dropped frame or two does not move.
double stamp_rate_hz(const CameraIndex& camera) {
  if (camera.entries.size() < 2)
    throw InputError::at(camera.source, 0,
                         "lists one image only: the frame rate cannot be derived from the stamps (Kalibr's camchain "
                         "has no rate)");
  std::vector<int64_t> intervals;
  for (size_t k = 1; k < camera.entries.size(); ++k)
    intervals.push_back(camera.entries[k].t_ns - camera.entries[k - 1].t_ns);
  const auto middle = intervals.begin() + static_cast<std::ptrdiff_t>(intervals.size() / 2);
  std::nth_element(intervals.begin(), middle, intervals.end());
  return 1e9 / static_cast<double>(*middle);
}

BagReader& bag_reader() {
  static BagReader reader = nullptr;
  return reader;
}

}  // namespace

struct Sequence::Impl {
  SequenceParts parts;
  std::unique_ptr<ImageStore> store;
  std::vector<ImuSample> imu;  // the streamed span
  size_t imu_in_source = 0;
  std::vector<FrameEntry> frames;
  std::vector<int64_t> frame_times;
  size_t imu_pos = 0;
  size_t frame_pos = 0;
  SkipCounts skips;
  std::vector<std::string> warnings;
  // Deferred decoding (load_images) may run on a consumer thread while
  // next() runs on the reader's: guards FrameEntry::bad, skips, warnings.
  std::mutex mutex;

  const OpenOptions& options() const { return parts.options; }
  Calibration& calibration() { return parts.calibration; }
  void build_frames();
  void check_header(const FrameEntry& f, size_t k);
  void build_imu();
  void drop_implausible_imu(std::vector<ImuSample>& all, std::vector<long>& positions);
  void warn_saturated_imu(const std::vector<ImuSample>& all, const std::vector<long>& positions);
  /// Frames before the first or after the last IMU sample: counted, logged, not streamed.
  void drop_frames_outside(int64_t first_imu, int64_t last_imu);
  bool load(FrameEntry& entry, Frame& frame, std::string* error);
};

void Sequence::Impl::build_frames() {
  const std::vector<CameraIndex>& lists = parts.cameras;
  if (lists.size() != static_cast<size_t>(options().cameras) ||
      parts.calibration.cameras.size() != lists.size() || parts.calibration_sources.size() != lists.size())
    throw InputError(parts.name + ": " + std::to_string(lists.size()) + " camera indexes and " +
                     std::to_string(parts.calibration.cameras.size()) + " calibrated cameras for " +
                     std::to_string(options().cameras) + " cameras");
  for (size_t k = 0; k < lists.size(); ++k) {
    if (lists[k].entries.empty()) throw InputError::at(lists[k].source, 0, "lists no image");
    if (parts.rate_from_stamps) calibration().cameras[k].rate_hz = stamp_rate_hz(lists[k]);
  }

  // Stereo pairs by timestamp: a merge of the two sorted lists; an entry
  // with no partner within the tolerance costs that frame.
  std::vector<std::vector<const CameraIndexEntry*>> tuples;
  if (lists.size() == 1) {
    for (const CameraIndexEntry& e : lists[0].entries) tuples.push_back({&e});
  } else {
    const std::vector<CameraIndexEntry>& a = lists[0].entries;
    const std::vector<CameraIndexEntry>& b = lists[1].entries;
    size_t i = 0, j = 0;
    auto unpaired = [&](int cam, const CameraIndexEntry& e) {
      ++skips.unpaired_frames;
      warnings.push_back(where(lists[static_cast<size_t>(cam)].source, e.position) + ": cam" + std::to_string(cam) +
                         " frame " + std::to_string(e.t_ns) + " has no cam" + std::to_string(1 - cam) +
                         " frame within " + std::to_string(options().pair_tolerance_ns) +
                         " ns; stereo frame skipped");
    };
    while (i < a.size() || j < b.size()) {
      if (i < a.size() && j < b.size() && std::llabs(a[i].t_ns - b[j].t_ns) <= options().pair_tolerance_ns) {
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
    f.t_ns = tuple[0]->t_ns + parts.camera_time_shift_ns;
    bool present = true;
    for (size_t k = 0; k < tuple.size(); ++k) {
      f.paths.push_back(tuple[k]->image);
      f.sources.push_back(where(lists[k].source, tuple[k]->position));
      f.handles.push_back(tuple[k]->handle);
      if (!store->exists(k, tuple[k]->handle)) {
        ++skips.missing_images;
        warnings.push_back(f.sources.back() + ": image " + f.paths.back() + " is listed but missing; frame " +
                           std::to_string(f.t_ns) + " skipped");
        present = false;
        continue;
      }
      check_header(f, k);
    }
    if (present) {
      frame_times.push_back(f.t_ns);
      frames.push_back(std::move(f));
    }
  }
  if (frames.empty())
    throw InputError::at(parts.name, 0,
                         "no usable frame: every image is unpaired or missing (see the cameras' indexes " +
                             lists[0].source + (lists.size() > 1 ? " and " + lists[1].source : std::string()) + ")");
}

void Sequence::Impl::check_header(const FrameEntry& f, size_t k) {
  // A wrong size or depth is a wrong calibration or a wrong input, not
  // damage: caught here, before a run starts, where the format tells.
  const auto header = store->header(k, f.handles[k]);
  if (!header) return;
  const CameraCalibration& cal = parts.calibration.cameras[k];
  if (header->width != cal.width || header->height != cal.height)
    throw InputError::at(f.paths[k], 0,
                         "image is " + size_text(header->width, header->height) + " but " +
                             parts.calibration_sources[k] + " gives resolution " + size_text(cal.width, cal.height) +
                             " (listed at " + f.sources[k] + ")");
  // Decoding to 8 bits would divide by 256: a 10- or 12-bit camera's
  // frames would come out nearly black, with nothing said.
  if (!header->not_8bit.empty())
    throw InputError::at(f.paths[k], 0,
                         header->not_8bit + " (listed at " + f.sources[k] +
                             "); the estimators take 8-bit grey images: convert the sequence to 8 bits, scaling by "
                             "the camera's real bit depth");
  if (!header->colour.empty() && ++skips.colour_images <= 10)
    warnings.push_back(f.sources[k] + ": image " + f.paths[k] + " is in colour (" + header->colour +
                       "); decoded to grey");
}

void Sequence::Impl::build_imu() {
  const std::string& source = parts.imu.source;
  std::vector<ImuSample>& all = parts.imu.samples;
  std::vector<long>& positions = parts.imu.positions;
  if (all.empty()) throw InputError::at(source, 0, "lists no IMU sample");
  imu_in_source = all.size();
  if (positions.size() != all.size()) positions.assign(all.size(), 0);
  drop_implausible_imu(all, positions);
  if (all.empty()) throw InputError::at(source, 0, "no plausible IMU sample (see the rows listed in log.txt)");
  warn_saturated_imu(all, positions);
  drop_frames_outside(all.front().t_ns, all.back().t_ns);

  const int64_t first_frame = frames.front().t_ns, last_frame = frames.back().t_ns;

  auto begin = all.begin();
  if (options().imu_lead_s >= 0 && options().imu_lead_s < 1e6) {
    const int64_t from = first_frame - static_cast<int64_t>(std::llround(options().imu_lead_s * 1e9));
    begin = std::lower_bound(all.begin(), all.end(), from, [](const ImuSample& s, int64_t t) { return s.t_ns < t; });
  }
  auto end = all.end();
  if (options().trim_imu_after_last_frame) {
    end = std::lower_bound(begin, all.end(), last_frame, [](const ImuSample& s, int64_t t) { return s.t_ns < t; });
    if (end != all.end()) ++end;
  }
  imu.assign(begin, end);
  // The index is no longer needed: a long sequence keeps one copy.
  std::vector<ImuSample>().swap(all);
  std::vector<long>().swap(positions);

  // A gap in the IMU stream silently stretches one propagation step; say so.
  const double period_ns = 1e9 / parts.calibration.imu.rate_hz;
  size_t gaps = 0;
  for (size_t k = 1; k < imu.size(); ++k) {
    const int64_t dt = imu[k].t_ns - imu[k - 1].t_ns;
    if (static_cast<double>(dt) > 4.0 * period_ns && ++gaps <= 10)
      warnings.push_back(source + ": gap of " + std::to_string(static_cast<double>(dt) * 1e-6) +
                         " ms in the IMU samples after " + std::to_string(imu[k - 1].t_ns) + " ns (rate_hz " +
                         std::to_string(parts.calibration.imu.rate_hz) + ")");
  }
  if (gaps > 10) warnings.push_back(source + ": " + std::to_string(gaps - 10) + " more IMU gaps not listed");
  skips.imu_gaps = gaps;
}

void Sequence::Impl::drop_implausible_imu(std::vector<ImuSample>& all, std::vector<long>& positions) {
  const std::string& source = parts.imu.source;
  size_t kept = 0;
  for (size_t k = 0; k < all.size(); ++k) {
    const bool plausible = all[k].gyro_i.cwiseAbs().maxCoeff() <= kMaxGyroRadPerS &&
                           all[k].accel_i.cwiseAbs().maxCoeff() <= kMaxAccelMPerS2;
    if (!plausible) {
      if (++skips.imu_implausible <= 10)
        warnings.push_back(where(source, positions[k]) + ": IMU sample at " + std::to_string(all[k].t_ns) +
                           " ns has a component beyond what an IMU measures (|w| <= " +
                           std::to_string(static_cast<int>(kMaxGyroRadPerS)) + " rad/s, |a| <= " +
                           std::to_string(static_cast<int>(kMaxAccelMPerS2)) + " m/s^2); sample skipped");
      continue;
    }
    all[kept] = all[k];
    positions[kept] = positions[k];
    ++kept;
  }
  if (skips.imu_implausible > 10)
    warnings.push_back(source + ": " + std::to_string(skips.imu_implausible - 10) +
                       " more implausible IMU samples skipped");
  all.resize(kept);
  positions.resize(kept);
}

void Sequence::Impl::warn_saturated_imu(const std::vector<ImuSample>& all, const std::vector<long>& positions) {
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
        warnings.push_back(parts.imu.source + ":" + std::to_string(positions[k]) + "-" +
                           std::to_string(positions[end - 1]) + ": " + kAxis[axis] +
                           " stays at its largest magnitude " + std::to_string(peak) + " for " +
                           std::to_string(end - k) + " samples: the IMU saturated (clipped at its range); the "
                           "estimate over this span is unreliable");
      }
      k = std::max(end, k + 1);
    }
  }
  skips.imu_saturated = static_cast<size_t>(std::count(saturated.begin(), saturated.end(), true));
}

void Sequence::Impl::drop_frames_outside(int64_t first_imu, int64_t last_imu) {
  const std::string& source = parts.imu.source;
  std::vector<FrameEntry> inside;
  for (FrameEntry& f : frames) {
    if (f.t_ns >= first_imu && f.t_ns <= last_imu) {
      inside.push_back(std::move(f));
      continue;
    }
    if (++skips.frames_outside_imu <= 10)
      warnings.push_back(f.sources.front() + ": frame " + std::to_string(f.t_ns) + " lies " +
                         (f.t_ns < first_imu ? "before the first" : "after the last") + " IMU sample of " + source +
                         " (" + std::to_string(first_imu) + ".." + std::to_string(last_imu) +
                         " ns): no inertial data reaches it; frame skipped");
  }
  if (skips.frames_outside_imu > 10)
    warnings.push_back(source + ": " + std::to_string(skips.frames_outside_imu - 10) +
                       " more frames outside the IMU's time span skipped");
  if (inside.empty())
    throw InputError::at(source, 0,
                         "no frame lies within the IMU samples' time span (" + std::to_string(first_imu) + ".." +
                             std::to_string(last_imu) + " ns; the frames span " + std::to_string(frames.front().t_ns) +
                             ".." + std::to_string(frames.back().t_ns) + " ns from " + frames.front().sources.front() +
                             "): the camera and IMU clocks disagree");
  frames = std::move(inside);
  frame_times.clear();
  for (const FrameEntry& f : frames) frame_times.push_back(f.t_ns);
}

bool Sequence::Impl::load(FrameEntry& entry, Frame& frame, std::string* error) {
  // Decoding runs unlocked (it is the expensive part and touches only this
  // frame); the bookkeeping is locked.
  frame.images.resize(entry.paths.size());
  for (size_t k = 0; k < entry.paths.size(); ++k) {
    std::string reason = "cannot be decoded";
    bool exists = true;
    cv::Mat image = store->decode(k, entry.handles[k], reason, exists);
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
    const CameraCalibration& cal = parts.calibration.cameras[k];
    if (image.cols != cal.width || image.rows != cal.height)
      throw InputError::at(entry.paths[k], 0,
                           "image is " + size_text(image.cols, image.rows) + " but " + parts.calibration_sources[k] +
                               " gives resolution " + size_text(cal.width, cal.height));
    frame.images[k] = std::move(image);
  }
  frame.t_ns = entry.t_ns;
  frame.paths = entry.paths;
  return true;
}

Sequence::Sequence(SequenceParts parts, std::unique_ptr<ImageStore> store) : impl_(std::make_unique<Impl>()) {
  Impl& s = *impl_;
  s.parts = std::move(parts);
  s.store = std::move(store);
  s.warnings = std::move(s.parts.warnings);
  s.build_frames();
  s.build_imu();
}

Sequence::Sequence(Sequence&&) noexcept = default;
Sequence& Sequence::operator=(Sequence&&) noexcept = default;
Sequence::~Sequence() = default;

const std::string& Sequence::name() const { return impl_->parts.name; }
const Calibration& Sequence::calibration() const { return impl_->parts.calibration; }
std::optional<std::string> Sequence::groundtruth_path() const { return impl_->parts.groundtruth_path; }
const std::vector<GroundTruthPose>& Sequence::groundtruth() const { return impl_->parts.groundtruth; }
size_t Sequence::frame_count() const { return impl_->frames.size(); }
size_t Sequence::imu_count() const { return impl_->imu.size(); }
size_t Sequence::imu_count_in_file() const { return impl_->imu_in_source; }

int64_t Sequence::start_ns() const {
  const int64_t f = impl_->frames.front().t_ns;
  return impl_->imu.empty() ? f : std::min(f, impl_->imu.front().t_ns);
}

int64_t Sequence::end_ns() const {
  const int64_t f = impl_->frames.back().t_ns;
  return impl_->imu.empty() ? f : std::max(f, impl_->imu.back().t_ns);
}

double Sequence::duration_s() const { return static_cast<double>(end_ns() - start_ns()) * 1e-9; }
double Sequence::camera_rate_hz() const { return impl_->parts.calibration.cameras.front().rate_hz; }
const std::vector<int64_t>& Sequence::frame_times_ns() const { return impl_->frame_times; }

bool Sequence::next(Event& out) { return next(out, true); }

bool Sequence::next(Event& out, bool load_images) {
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

bool Sequence::load_images(Frame& frame, std::string* error) {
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

void Sequence::rewind() {
  impl_->imu_pos = 0;
  impl_->frame_pos = 0;
}

const SkipCounts& Sequence::skips() const { return impl_->skips; }
const std::vector<std::string>& Sequence::warnings() const { return impl_->warnings; }

void register_bag_reader(BagReader reader) { bag_reader() = reader; }

std::unique_ptr<Sequence> open_sequence(const std::string& path, const OpenOptions& options) {
  const bool bag = path.size() > 4 && path.compare(path.size() - 4, 4, ".bag") == 0;
  if (!bag) return std::make_unique<EurocDataset>(EurocDataset::open(path, options));
  if (bag_reader() == nullptr)
    throw InputError::at(path, 0,
                         "a ROS bag, and this crvios was built without ROS (CMake found no rosbag_storage): install "
                         "ROS 1 as the README says and rebuild, or convert the bag to an ASL folder");
  return bag_reader()(path, options);
}

}  // namespace crvios::dataset
