// mono_example: the smallest estimator plugin on the shared glue
// (plugins/common/include/crvios/common/plugin/), to show what a new
// estimator writes and nothing more. It is NOT a visual-inertial estimator:
// the shared front-end tracks features on camera 0 (reported in the frame
// statistics) while the pose is IMU dead reckoning from a static (or, after
// 2 s, forced) initialization, so it drifts; its status stays DEGRADED.
// Mono: camera 1, when a frame has it, is ignored.
#include <crvios/core/time/cpu_clock.hpp>
#include <crvios/common/imu/static_init.hpp>
#include <crvios/common/plugin/estimator_plugin.hpp>

#include <memory>
#include <optional>

namespace {

using namespace crvios::common;
using namespace crvios::common::plugin;
using crvios::core::thread_cpu_ns;

class MonoExample : public EstimatorPlugin {
 public:
  explicit MonoExample(const crvios_estimator_config& config)
      : EstimatorPlugin(config, {"mono_example", Cameras::Mono, {}}) {
    frontend_ = declare_frontend(
        {{20, 400, 120, true}, {1, 12, 4, false}, {1, 12, 5, false}, {0.25, 1.0, 1.0, false}, {5, 80, 15, false}});
  }

  int32_t on_start() override {
    StaticInitOptions init;
    init.gravity = calibration().imu.gravity_magnitude;
    init.force_after_s = 2.0;
    initializer_.emplace(init);
    return make_tracker(tracker_params(frontend_), tracker_);
  }

  void on_param_changed(size_t index) override {
    if (tracker_) apply_frontend_change(frontend_, index, param(index), *tracker_);
  }

  int32_t on_imu(const crvios_imu_sample& sample) override {
    const ImuMeasurement m = imu_from_abi(sample);
    if (!last_) {
      initializer_->add(m);
      if (const std::optional<StaticInitResult> r = initializer_->try_initialize()) {
        now_.q_w_i = r->q_w_i;
        bias_gyro_ = r->bias_gyro;
        last_ = r->last;
      }
      return CRVIOS_OK;
    }
    now_ = integrate(*last_, m.t_ns, &m);
    last_ = m;
    return CRVIOS_OK;
  }

  int32_t process(const FrameImages& images, crvios_frame_stats& stats) override {
    const int64_t t0 = thread_cpu_ns();
    tracker_->process(images.t_ns, images.cam0, cv::Mat(), Eigen::Matrix3d::Identity());
    add_tracker_stats(tracker_->stats(), false, stats);
    stats.frontend_ns = thread_cpu_ns() - t0;
    // The pose at the frame time, holding the latest IMU sample.
    if (last_) {
      const ImuKinematics k = integrate(*last_, images.t_ns, nullptr);
      at_frame_ = StateEstimate{NavState{images.t_ns, k.q_w_i, k.p_w_i, k.v_w_i, bias_gyro_, {0, 0, 0}}, {}, {}};
    }
    return CRVIOS_OK;
  }

  std::optional<StateEstimate> estimate() const override { return at_frame_; }
  uint32_t tracking_status() const override {
    return at_frame_ ? CRVIOS_TRACKING_DEGRADED : CRVIOS_TRACKING_INITIALIZING;
  }

 private:
  /// now_ (at `from`) carried to t_ns; `to` is the sample at t_ns, or none to hold `from`.
  ImuKinematics integrate(const ImuMeasurement& from, int64_t t_ns, const ImuMeasurement* to) const {
    if (t_ns <= from.t_ns) return now_;
    const ImuMeasurement& end = to ? *to : from;
    const Eigen::Vector3d g_w(0, 0, -calibration().imu.gravity_magnitude);
    return integrate_imu(now_, from.gyro - bias_gyro_, from.accel, end.gyro - bias_gyro_, end.accel,
                         1e-9 * static_cast<double>(t_ns - from.t_ns), g_w);
  }

  FrontendParams frontend_{};
  std::unique_ptr<StereoTracker> tracker_;
  std::optional<StaticInitializer> initializer_;
  std::optional<ImuMeasurement> last_;  ///< latest sample once initialized
  ImuKinematics now_;                   ///< at last_->t_ns
  Eigen::Vector3d bias_gyro_ = Eigen::Vector3d::Zero();
  std::optional<StateEstimate> at_frame_;
};

}  // namespace

CRVIOS_LIBRARY(crvios::sdk::estimator_entry<MonoExample>(
    {"mono_example", "Mono glue example (IMU dead reckoning)", "0.1.0", "crvios",
     "Example of an estimator plugin on the shared glue: the shared front-end tracks features on camera 0, the "
     "pose is IMU dead reckoning from a static initialization (drifts; status degraded). Not a VIO estimator."}))
