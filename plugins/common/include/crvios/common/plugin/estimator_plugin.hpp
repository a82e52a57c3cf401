// Base class of the in-tree estimator plugins, on top of the SDK's
// sdk::Estimator: everything between the ABI and an estimator that is the
// same for every estimator. A plugin derives from it, declares its
// parameters, builds its estimator in on_start and implements process(),
// estimate() and tracking_status(); the base class does
//  - config parsing (unknown keys refused), the rig from the calibration
//    and the IMU-calibration check, all with errors naming the plugin;
//  - the canonical parameters (ids from params.h, the estimator's bounds)
//    and the shared front-end's parameters, tracker construction and its
//    online Phi;
//  - finding and wrapping the frame's images (camera 1 only when used);
//  - serving crvios_state and crvios_frame_stats in the ABI's conventions;
//  - crvios.warm_start/1 for a plugin that overrides warm_start(): the state
//    checked and converted (warm_start.hpp);
//  - the bookkeeping of crvios.pose_first/1 (defer_backend, solve).
#pragma once

#include <crvios/common/frontend/stereo_tracker.hpp>
#include <crvios/common/plugin/calibration.hpp>
#include <crvios/common/plugin/canonical_params.hpp>
#include <crvios/common/plugin/frame_images.hpp>
#include <crvios/common/plugin/state_out.hpp>
#include <crvios/common/plugin/warm_start.hpp>
#include <crvios/sdk/plugin.hpp>

#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

namespace crvios::common::plugin {

/// What the base class needs to know before the plugin's constructor runs.
struct PluginSetup {
  std::string id;                        ///< the plugin id, prefixes every error text
  Cameras cameras = Cameras::MonoOrStereo;
  std::vector<std::string> config_keys;  ///< keys the config object may have
};

/// Bounds of the shared front-end's parameters, declared in this order.
struct FrontendBounds {
  CanonicalBounds max_features, grid_rows, grid_cols, image_scale;
  CanonicalBounds fast_threshold;  ///< name "" = "FAST corner threshold"
};

/// Indices of the front-end's parameters.
struct FrontendParams {
  size_t max_features, grid_rows, grid_cols, image_scale, fast_threshold;
};

class EstimatorPlugin : public sdk::Estimator {
 public:
  uint32_t images_required() const final { return rig_.stereo() ? 2u : 1u; }
  int32_t on_frame(const crvios_frame& frame) final;
  int32_t on_state(crvios_state& out) final;
  int32_t on_frame_stats(crvios_frame_stats& out) final;
  int32_t on_warm_start(const crvios_warm_state& state) final;
  uint32_t on_pending_frames() const final { return pending_ ? 1u : 0u; }
  int32_t on_solve_pending() final;

 protected:
  /// Throws sdk::ConfigError for a bad config or calibration.
  EstimatorPlugin(const crvios_estimator_config& config, PluginSetup setup);

  const std::string& id() const { return setup_.id; }
  const Rig& rig() const { return rig_; }
  const nlohmann::json& config() const { return config_; }

  size_t declare_canonical(const char* id, const CanonicalBounds& bounds) {
    return declare_param(canonical_spec(id, bounds));
  }
  FrontendParams declare_frontend(const FrontendBounds& bounds);
  /// `base` with the front-end parameters' current values.
  TrackerParams tracker_params(const FrontendParams& p, TrackerParams base = {}) const;
  /// A tracker on the rig's cameras; CRVIOS_ERR_BAD_CONFIG (with the
  /// tracker's reason in last_error) when it refuses the parameters.
  int32_t make_tracker(const TrackerParams& params, std::unique_ptr<StereoTracker>& out);
  /// Forwards an accepted change of an online front-end parameter to the
  /// tracker; false when `index` is not one.
  static bool apply_frontend_change(const FrontendParams& p, size_t index, double value, StereoTracker& tracker);

  /// One frame, after start: images found and wrapped (cam1 empty in mono).
  /// `stats` arrives blank (t_ns set, the rest -1); what the estimator fills
  /// is served by get_frame_stats when process() returns >= 0.
  virtual int32_t process(const FrameImages& images, crvios_frame_stats& stats) = 0;
  /// crvios.pose_first/1 (a plugin that can split also overrides
  /// has_pose_first()): process(), with split() on, calls defer_backend()
  /// when it stops after the front-end; solve() then does the rest and
  /// completes the frame's stats.
  void defer_backend() { pending_ = true; }
  virtual int32_t solve(crvios_frame_stats& /*stats*/) { return CRVIOS_ERR_UNSUPPORTED; }
  /// The latest estimate, none before the first one.
  virtual std::optional<StateEstimate> estimate() const = 0;
  /// CRVIOS_TRACKING_*; INITIALIZING before start.
  virtual uint32_t tracking_status() const = 0;
  /// crvios.warm_start/1, after start and before any data, with a checked
  /// state: start from it at the first frame at or after its time instead
  /// of initializing. A plugin that overrides it also overrides
  /// has_warm_start() to return true.
  virtual int32_t warm_start(const WarmStart& /*start*/) { return CRVIOS_ERR_UNSUPPORTED; }

  /// What the estimator refines online (CRVIOS_CALIBRATION_* flags); 0, the
  /// default, leaves crvios.calibration_estimate/1 out. Fixed before start.
  virtual uint32_t calibration_estimated() const { return 0; }
  /// The calibration held now, none before initialization.
  struct CalibrationEstimate {
    double time_offset_s = 0.0;
    Eigen::Isometry3d T_i_c[2] = {Eigen::Isometry3d::Identity(), Eigen::Isometry3d::Identity()};
  };
  virtual std::optional<CalibrationEstimate> calibration_estimate() const { return std::nullopt; }
  const void* on_extension(const char* extension_id) override;

 private:
  PluginSetup setup_;
  nlohmann::json config_;
  Rig rig_;
  crvios_frame_stats stats_{};
  bool have_stats_ = false;
  bool pending_ = false;
  int64_t last_frame_ns_ = -1;
  friend struct CalibrationEstimateGlue;
};

}  // namespace crvios::common::plugin
