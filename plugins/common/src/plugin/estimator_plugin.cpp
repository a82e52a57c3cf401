#include "crvios/common/plugin/estimator_plugin.hpp"

#include <crvios/common/plugin/config.hpp>
#include <crvios/calibration_estimate.h>
#include <crvios/params.h>

#include <cstring>

#include <exception>
#include <utility>

namespace crvios::common::plugin {

EstimatorPlugin::EstimatorPlugin(const crvios_estimator_config& config, PluginSetup setup)
    : Estimator(config),
      setup_(std::move(setup)),
      config_(parse_config(config.config_json, setup_.config_keys, setup_.id)),
      rig_(rig_from_abi(calibration(), setup_.cameras, setup_.id)) {
  check_imu_calibration(calibration().imu, setup_.id);
}

FrontendParams EstimatorPlugin::declare_frontend(const FrontendBounds& b) {
  FrontendParams p{};
  p.max_features = declare_canonical(CRVIOS_PARAM_FRONTEND_MAX_FEATURES, b.max_features);
  p.grid_rows = declare_canonical(CRVIOS_PARAM_FRONTEND_GRID_ROWS, b.grid_rows);
  p.grid_cols = declare_canonical(CRVIOS_PARAM_FRONTEND_GRID_COLS, b.grid_cols);
  p.image_scale = declare_canonical(CRVIOS_PARAM_FRONTEND_IMAGE_SCALE, b.image_scale);
  const CanonicalBounds& f = b.fast_threshold;
  p.fast_threshold = declare_param({kFastThresholdId, f.name.empty() ? "FAST corner threshold" : f.name, "",
                                    f.min_value, f.max_value, f.default_value, true, f.online});
  return p;
}

TrackerParams EstimatorPlugin::tracker_params(const FrontendParams& p, TrackerParams base) const {
  base.max_features = static_cast<int>(param(p.max_features));
  base.grid_rows = static_cast<int>(param(p.grid_rows));
  base.grid_cols = static_cast<int>(param(p.grid_cols));
  base.image_scale = param(p.image_scale);
  base.fast_threshold = static_cast<int>(param(p.fast_threshold));
  return base;
}

int32_t EstimatorPlugin::make_tracker(const TrackerParams& params, std::unique_ptr<StereoTracker>& out) {
  try {
    out = std::make_unique<StereoTracker>(rig_.cam0, rig_.cam1, rig_.T_c1_c0(), params);
  } catch (const std::exception& e) {
    return fail(id() + ": front-end refused its parameters: " + e.what(), CRVIOS_ERR_BAD_CONFIG);
  }
  return CRVIOS_OK;
}

bool EstimatorPlugin::apply_frontend_change(const FrontendParams& p, size_t index, double value,
                                            StereoTracker& tracker) {
  // Only Phi is online in the shared tracker; the others shape its grid and
  // pyramids at construction.
  if (index != p.max_features) return false;
  tracker.set_max_features(static_cast<int>(value));
  return true;
}

int32_t EstimatorPlugin::on_frame(const crvios_frame& frame) {
  FrameImages images;
  const std::string missing = wrap_frame(frame, rig_.stereo(), images);
  if (!missing.empty()) return fail(id() + ": " + missing, CRVIOS_ERR_INVALID_ARGUMENT);
  crvios_frame_stats stats = blank_frame_stats(frame.t_ns);
  const int32_t status = process(images, stats);
  if (status >= 0) {
    last_frame_ns_ = frame.t_ns;
    stats_ = stats;
    have_stats_ = true;
  }
  return status;
}

int32_t EstimatorPlugin::on_state(crvios_state& out) {
  out.status = started() ? tracking_status() : CRVIOS_TRACKING_INITIALIZING;
  const std::optional<StateEstimate> e = started() ? estimate() : std::nullopt;
  if (!e) return CRVIOS_NOT_READY;
  fill_state(*e, out);
  return CRVIOS_OK;
}

int32_t EstimatorPlugin::on_warm_start(const crvios_warm_state& state) {
  std::string error;
  const std::optional<WarmStart> start = warm_start_from_abi(state, error);
  if (!start) return fail(id() + ": " + error, CRVIOS_ERR_INVALID_ARGUMENT);
  return warm_start(*start);
}

int32_t EstimatorPlugin::on_solve_pending() {
  pending_ = false;
  crvios_frame_stats stats = stats_;
  const int32_t status = solve(stats);
  if (status >= 0) stats_ = stats;
  return status;
}

int32_t EstimatorPlugin::on_frame_stats(crvios_frame_stats& out) {
  if (!have_stats_) return CRVIOS_NOT_READY;
  out = stats_;
  return CRVIOS_OK;
}

struct CalibrationEstimateGlue {
  static int32_t get(const crvios_estimator* self, crvios_calibration_estimate* out) {
    auto* e = static_cast<EstimatorPlugin*>(sdk::detail::EstimatorHolder::get(self));
    if (out == nullptr || out->struct_size == 0) return e->fail("bad calibration estimate buffer");
    if (!e->started()) return e->fail("calibration estimate before start", CRVIOS_ERR_BAD_STATE);
    const std::optional<EstimatorPlugin::CalibrationEstimate> c = e->calibration_estimate();
    if (!c) return CRVIOS_NOT_READY;
    crvios_calibration_estimate full{};
    full.struct_size = sizeof full;
    full.camera_count = e->rig().stereo() ? 2u : 1u;
    full.estimated = e->calibration_estimated();
    full.t_ns = e->last_frame_ns_;
    full.time_offset_ns = c->time_offset_s * 1e9;
    for (uint32_t k = 0; k < full.camera_count; ++k) {
      const Eigen::Matrix4d M = c->T_i_c[k].matrix();
      for (int r = 0; r < 4; ++r)
        for (int col = 0; col < 4; ++col) full.T_i_c[k][4 * r + col] = M(r, col);
    }
    std::memcpy(out, &full, std::min<size_t>(out->struct_size, sizeof full));
    return CRVIOS_OK;
  }
};

const void* EstimatorPlugin::on_extension(const char* extension_id) {
  static const crvios_calibration_estimate_ext calibration_ext = [] {
    crvios_calibration_estimate_ext x{};
    x.struct_size = sizeof x;
    x.get = &CalibrationEstimateGlue::get;
    return x;
  }();
  if (extension_id != nullptr && calibration_estimated() != 0 &&
      std::strcmp(extension_id, CRVIOS_EXT_CALIBRATION_ESTIMATE) == 0)
    return &calibration_ext;
  return nullptr;
}

}  // namespace crvios::common::plugin
