// Estimator checks: lifecycle, replay of the synthetic stream, bad inputs.
#include <cmath>
#include <cstring>
#include <limits>

#include "subject.hpp"

namespace crvios::conformance {

using plugin_host::status_name;

namespace {

constexpr double kReplaySeconds = 3.0;
static_assert(kReplaySeconds <= kLongestImageStreamSeconds, "frames the suite does not prerender");
constexpr double kPrefixSeconds = 1.5;  // valid data before a bad input
constexpr double kSuffixSeconds = 0.5;  // valid data after it

// First item index at or after t0 + seconds.
size_t item_at(const SyntheticStream& s, double seconds) {
  const int64_t t = s.t0_ns() + static_cast<int64_t>(seconds * 1e9);
  for (size_t k = 0; k < s.items().size(); ++k) {
    const auto& it = s.items()[k];
    const int64_t tk = it.is_frame ? s.frame_times()[it.index] : s.imu()[it.index].t_ns;
    if (tk >= t) return k;
  }
  return s.items().size();
}

plugin_host::EstimatorInstance started(const plugin_host::PluginLibrary& lib, const PluginRef& ref, Findings& f) {
  auto e = make_estimator(lib, ref.id);
  f.expect_status("start", e.start(), CRVIOS_OK);
  return e;
}

// Index of the next item of the given kind at or after k.
size_t next_of_kind(const SyntheticStream& s, size_t k, bool frame) {
  while (k < s.items().size() && s.items()[k].is_frame != frame) ++k;
  return k;
}

}  // namespace

Verdict check_estimator_lifecycle(const PluginRef& ref, const Options& options) {
  auto lib = load_library(ref.path);
  auto e = make_estimator(*lib, ref.id);
  Findings f;
  SyntheticStream s(suite_calibration(), 0.2, options.seed);
  crvios_state st;
  const int32_t before = e.get_state(st);
  f.expect_status("get_state before start", before, CRVIOS_NOT_READY);
  f.expect_status("add_imu before start", e.add_imu(s.imu()[0]), CRVIOS_ERR_BAD_STATE);
  if (e.last_error().empty()) f.warn("last_error is empty after a refused call");
  f.expect_status("add_frame before start", e.add_frame(s.frame(0)), CRVIOS_ERR_BAD_STATE);
  f.expect_status("start", e.start(), CRVIOS_OK);
  f.expect_status("second start", e.start(), CRVIOS_ERR_BAD_STATE);
  const int32_t after = e.get_state(st);
  if (f.expect_status("get_state after start, before data", after, CRVIOS_NOT_READY) &&
      (st.flags != 0 || st.status != CRVIOS_TRACKING_INITIALIZING))
    f.fail("get_state NOT_READY but flags/status not 0/INITIALIZING");
  crvios_frame_stats stats;
  f.expect_status("get_frame_stats before any frame", e.get_frame_stats(stats), CRVIOS_NOT_READY);
  return f.verdict("calls before start and a second start refused with BAD_STATE; NOT_READY before data");
}

Verdict check_estimator_replay(const PluginRef& ref, const Options& options) {
  auto lib = load_library(ref.path);
  Findings f;
  auto e = started(*lib, ref, f);
  SyntheticStream s(suite_calibration(), kReplaySeconds, options.seed);
  ReplayState rs;
  feed_estimator(e, s, 0, s.items().size(), f, rs);
  const std::string summary = std::to_string(s.imu().size()) + " IMU samples, " + std::to_string(rs.frames) +
                              " stereo frames; " + std::to_string(rs.states) + " states checked";
  return f.verdict(summary + ": finite, unit quaternions, times = frame times, monotonic");
}

Verdict check_estimator_produces_state(const PluginRef& ref, const Options& options) {
  auto lib = load_library(ref.path);
  Findings f;
  auto e = started(*lib, ref, f);
  SyntheticStream s(suite_calibration(), kReplaySeconds, options.seed);
  ReplayState rs;
  Findings ignored;  // estimator.replay reports stream problems
  feed_estimator(e, s, 0, s.items().size(), ignored, rs);
  if (rs.states == 0)
    return {Outcome::Warn, "no state after " + std::to_string(kReplaySeconds) + " s (1 s at rest, then yaw and horizontal sways)",
            nullptr};
  return {Outcome::Pass, std::to_string(rs.states) + " of " + std::to_string(rs.frames) + " frames gave a state",
          nullptr};
}

Verdict check_estimator_bad_input(const PluginRef& ref, const Options& options, const std::string& kind) {
  auto lib = load_library(ref.path);
  Findings f;
  auto e = started(*lib, ref, f);
  SyntheticStream s(suite_calibration(), kPrefixSeconds + kSuffixSeconds + 0.1, options.seed);
  ReplayState rs;
  rs.check_states = false;
  const size_t split = item_at(s, kPrefixSeconds);
  feed_estimator(e, s, 0, split, f, rs);
  if (f.failed()) return f.verdict("");
  const crvios_estimator* raw = e.raw();
  const auto& items = s.items();
  // Index of the last IMU sample / frame fed in the prefix.
  size_t last_imu = 0, last_frame = 0;
  for (size_t k = 0; k < split; ++k) (items[k].is_frame ? last_frame : last_imu) = items[k].index;
  std::string done;

  if (kind == "imu_out_of_order") {
    crvios_imu_sample dup = s.imu()[last_imu];
    f.expect_status("add_imu with the previous sample's time", e.add_imu(dup), CRVIOS_ERR_OUT_OF_ORDER);
    dup.t_ns -= 5000000;
    f.expect_status("add_imu 5 ms in the past", e.add_imu(dup), CRVIOS_ERR_OUT_OF_ORDER);
    done = "IMU samples at or before the previous time refused with OUT_OF_ORDER";
  } else if (kind == "frame_out_of_order") {
    const crvios_frame& old = s.frame(last_frame);
    f.expect_status("add_frame with the previous frame's time", e.add_frame(old), CRVIOS_ERR_OUT_OF_ORDER);
    const crvios_frame& older = s.frame(last_frame > 0 ? last_frame - 1 : 0);
    f.expect_status("add_frame of an older frame", e.add_frame(older), CRVIOS_ERR_OUT_OF_ORDER);
    done = "frames at or before the previous time refused with OUT_OF_ORDER";
  } else if (kind == "wrong_image_size" || kind == "unknown_pixel_format") {
    // The next real frame, altered; then the same frame unaltered must be
    // accepted (a refused frame is ignored, time order included).
    const size_t k = next_of_kind(s, split, true);
    if (k >= items.size()) return {Outcome::Skip, "stream too short", nullptr};
    feed_estimator(e, s, split, k, f, rs);
    const crvios_frame& good = s.frame(items[k].index);
    std::vector<crvios_image> images(good.images, good.images + good.image_count);
    crvios_frame bad = good;
    bad.images = images.data();
    if (kind == "wrong_image_size") {
      images[0].width -= 1;
      f.expect_status("add_frame with an image 1 px narrower than calibrated", e.add_frame(bad), CRVIOS_ERR_INVALID_ARGUMENT);
      images[0].width += 1;
      images[0].height -= 8;
      f.expect_status("add_frame with an image 8 px shorter than calibrated", e.add_frame(bad), CRVIOS_ERR_INVALID_ARGUMENT);
      done = "images of the wrong size refused with INVALID_ARGUMENT";
    } else {
      images[0].pixel_format = 0x7777u;
      f.expect_status("add_frame with pixel format 0x7777", e.add_frame(bad), CRVIOS_ERR_UNSUPPORTED);
      done = "unknown pixel format refused with UNSUPPORTED";
    }
    const int32_t st = e.add_frame(good);
    if (st < 0) f.fail("the same frame, unaltered, was then refused: " + status_name(st) + " (refused frames must be ignored)");
    feed_estimator(e, s, k + 1, item_at(s, kPrefixSeconds + kSuffixSeconds), f, rs);
    return f.verdict(done + "; usable afterwards");
  } else if (kind == "nan_imu") {
    const size_t k = next_of_kind(s, split, false);
    if (k >= items.size()) return {Outcome::Skip, "stream too short", nullptr};
    feed_estimator(e, s, split, k, f, rs);
    const crvios_imu_sample good = s.imu()[items[k].index];
    crvios_imu_sample bad = good;
    bad.gyro_i[1] = std::numeric_limits<double>::quiet_NaN();
    f.expect_status("add_imu with a NaN gyro value", e.add_imu(bad), CRVIOS_ERR_INVALID_ARGUMENT);
    bad = good;
    bad.accel_i[2] = std::numeric_limits<double>::infinity();
    f.expect_status("add_imu with an infinite accel value", e.add_imu(bad), CRVIOS_ERR_INVALID_ARGUMENT);
    f.expect_status("add_imu of the same sample without NaN (refused samples are ignored)", e.add_imu(good), CRVIOS_OK);
    feed_estimator(e, s, k + 1, item_at(s, kPrefixSeconds + kSuffixSeconds), f, rs);
    return f.verdict("NaN/Inf IMU samples refused with INVALID_ARGUMENT; usable afterwards");
  } else if (kind == "null_pointers") {
    f.expect_status("add_imu(NULL)", raw->add_imu(raw, nullptr), CRVIOS_ERR_INVALID_ARGUMENT);
    f.expect_status("add_frame(NULL)", raw->add_frame(raw, nullptr), CRVIOS_ERR_INVALID_ARGUMENT);
    const size_t k = next_of_kind(s, split, true);
    if (k < items.size()) {
      const crvios_frame& good = s.frame(items[k].index);
      crvios_frame no_images = good;
      no_images.images = nullptr;
      f.expect_status("add_frame with images = NULL", raw->add_frame(raw, &no_images), CRVIOS_ERR_INVALID_ARGUMENT);
      std::vector<crvios_image> images(good.images, good.images + good.image_count);
      images[0].data = nullptr;
      crvios_frame no_data = good;
      no_data.images = images.data();
      f.expect_status("add_frame with image data = NULL", raw->add_frame(raw, &no_data), CRVIOS_ERR_INVALID_ARGUMENT);
    }
    f.expect_error("get_state(NULL)", raw->get_state(raw, nullptr));
    f.expect_error("get_frame_stats(NULL)", raw->get_frame_stats(raw, nullptr));
    double v = 0;
    f.expect_error("param_get(NULL id)", raw->param_get(raw, nullptr, &v));
    f.expect_error("param_set(NULL id)", raw->param_set(raw, nullptr, 1.0));
    const auto params = e.params();
    if (!params.empty()) f.expect_error("param_get(id, NULL value)", raw->param_get(raw, params[0].id, nullptr));
    raw->last_error(raw, nullptr, 0);
    raw->get_extension(raw, "crvios.conformance.no_such_extension/1");
    done = "NULL pointers refused";
  } else {
    return {Outcome::Skip, "unknown bad-input kind " + kind, nullptr};
  }
  // Usable afterwards: valid data keeps being accepted.
  feed_estimator(e, s, split, item_at(s, kPrefixSeconds + kSuffixSeconds), f, rs);
  return f.verdict(done + "; usable afterwards");
}

}  // namespace crvios::conformance
