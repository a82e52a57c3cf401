// The base class through the C vtable, as the host sees a plugin built on it.
#include <doctest/doctest.h>

#include <crvios/common/plugin/estimator_plugin.hpp>
#include <crvios/params.h>

#include <string>

#include "calibration_fixture.hpp"

namespace {

using namespace crvios::common::plugin;

/// Records what the base class hands over; its estimate is the last frame's time.
class Probe : public EstimatorPlugin {
 public:
  static inline Cameras cameras = Cameras::Mono;
  static inline int klt_window = 15;

  explicit Probe(const crvios_estimator_config& config) : EstimatorPlugin(config, {"probe", cameras, {"mode"}}) {
    frontend_ = declare_frontend(
        {{10, 300, 100, true}, {1, 8, 3, false}, {1, 8, 4, false}, {0.5, 1.0, 1.0, false}, {5, 50, 12, false}});
    window_ = declare_canonical(CRVIOS_PARAM_BACKEND_WINDOW_SIZE, {4, 20, 10, false});
  }
  int32_t on_start() override {
    crvios::common::TrackerParams base;
    base.klt_window = klt_window;
    return make_tracker(tracker_params(frontend_, base), tracker_);
  }
  void on_param_changed(size_t index) override {
    if (tracker_) apply_frontend_change(frontend_, index, param(index), *tracker_);
  }
  int32_t on_imu(const crvios_imu_sample&) override { return CRVIOS_OK; }
  int32_t process(const FrameImages& images, crvios_frame_stats& stats) override {
    last_t_ns_ = images.t_ns;
    had_cam1_ = !images.cam1.empty();
    stats.window_states = static_cast<int32_t>(param(window_));
    stats.features_used = tracker_->max_features();
    return images.t_ns == 13 ? CRVIOS_ERR_INTERNAL : CRVIOS_OK;
  }
  std::optional<StateEstimate> estimate() const override {
    if (last_t_ns_ < 0) return std::nullopt;
    StateEstimate e;
    e.state.t_ns = last_t_ns_;
    e.state.p_w_i.x() = had_cam1_ ? 1 : 0;
    return e;
  }
  uint32_t tracking_status() const override { return last_t_ns_ < 0 ? CRVIOS_TRACKING_INITIALIZING : CRVIOS_TRACKING_OK; }

 private:
  FrontendParams frontend_{};
  size_t window_ = 0;
  std::unique_ptr<crvios::common::StereoTracker> tracker_;
  int64_t last_t_ns_ = -1;
  bool had_cam1_ = false;
};

struct Instance {
  crvios_calibration calibration;
  const crvios_estimator* e = nullptr;
  Instance(uint32_t cameras, const char* config = "{}") : calibration(test::calibration(cameras)) {
    const crvios_estimator_config c{sizeof c, 0, config, &calibration};
    e = crvios::sdk::detail::make_estimator<Probe>(c);
  }
  ~Instance() { e->destroy(e); }
  std::string error() const {
    char text[512] = "";
    e->last_error(e, text, sizeof text);
    return text;
  }
  crvios_state state(int32_t* status) const {
    crvios_state s{};
    s.struct_size = sizeof s;
    *status = e->get_state(e, &s);
    return s;
  }
};

std::string create_error(uint32_t cameras, const char* config) {
  try {
    Instance i(cameras, config);
  } catch (const crvios::sdk::ConfigError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST_CASE("estimator glue, mono: camera 1 absent or present, never required") {
  Probe::cameras = Cameras::Mono;
  for (uint32_t cameras : {1u, 2u}) {
    Instance p(cameras);
    REQUIRE(p.e->start(p.e) == CRVIOS_OK);
    int32_t status = 0;
    crvios_state s = p.state(&status);
    CHECK(status == CRVIOS_NOT_READY);
    CHECK(s.status == CRVIOS_TRACKING_INITIALIZING);
    crvios_frame_stats stats{};
    stats.struct_size = sizeof stats;
    CHECK(p.e->get_frame_stats(p.e, &stats) == CRVIOS_NOT_READY);

    test::Frame mono(10, {0});
    CHECK(p.e->add_frame(p.e, &mono.frame) == CRVIOS_OK);
    s = p.state(&status);
    CHECK(status == CRVIOS_OK);
    CHECK(s.t_ns == 10);
    CHECK(s.status == CRVIOS_TRACKING_OK);
    CHECK((s.flags & CRVIOS_STATE_POSE_VALID) != 0);
    CHECK(s.p_w_i[0] == 0);  // no camera 1 image handed over
    if (cameras == 2) {
      test::Frame stereo(11, {0, 1});
      CHECK(p.e->add_frame(p.e, &stereo.frame) == CRVIOS_OK);
      CHECK(p.state(&status).p_w_i[0] == 0);  // camera 1 ignored
    }
    REQUIRE(p.e->get_frame_stats(p.e, &stats) == CRVIOS_OK);
    CHECK(stats.window_states == 10);
    CHECK(stats.features_detected == -1);  // not filled by this estimator
  }
}

TEST_CASE("estimator glue, stereo: a mono calibration is refused at create, a frame without camera 1 at add_frame") {
  Probe::cameras = Cameras::Stereo;
  CHECK(create_error(1, "{}").find("probe is a stereo estimator") == 0);
  Instance p(3);
  REQUIRE(p.e->start(p.e) == CRVIOS_OK);
  test::Frame stereo(10, {1, 0});
  CHECK(p.e->add_frame(p.e, &stereo.frame) == CRVIOS_OK);
  int32_t status = 0;
  CHECK(p.state(&status).p_w_i[0] == 1);
  test::Frame other(11, {0, 2});
  CHECK(p.e->add_frame(p.e, &other.frame) == CRVIOS_ERR_INVALID_ARGUMENT);
  CHECK(p.error() == "probe: a frame needs the images of camera 0 and camera 1");
  CHECK(p.state(&status).t_ns == 10);  // the refused frame changed nothing
}

TEST_CASE("estimator glue: stats of a frame the estimator failed are not served") {
  Probe::cameras = Cameras::MonoOrStereo;
  Instance p(1);
  REQUIRE(p.e->start(p.e) == CRVIOS_OK);
  test::Frame a(12, {0}), b(13, {0});
  REQUIRE(p.e->add_frame(p.e, &a.frame) == CRVIOS_OK);
  CHECK(p.e->add_frame(p.e, &b.frame) == CRVIOS_ERR_INTERNAL);
  crvios_frame_stats stats{};
  stats.struct_size = sizeof stats;
  REQUIRE(p.e->get_frame_stats(p.e, &stats) == CRVIOS_OK);
  CHECK(stats.t_ns == 12);
}

TEST_CASE("estimator glue: parameters declared with canonical ids, Phi online into the tracker") {
  Probe::cameras = Cameras::Mono;
  Instance p(1);
  REQUIRE(p.e->param_count(p.e) == 6);
  const char* expected[] = {CRVIOS_PARAM_FRONTEND_MAX_FEATURES, CRVIOS_PARAM_FRONTEND_GRID_ROWS,
                            CRVIOS_PARAM_FRONTEND_GRID_COLS,    CRVIOS_PARAM_FRONTEND_IMAGE_SCALE,
                            "frontend.fast_threshold",          CRVIOS_PARAM_BACKEND_WINDOW_SIZE};
  for (uint32_t i = 0; i < 6; ++i) {
    crvios_param_info info{};
    info.struct_size = sizeof info;
    REQUIRE(p.e->param_info(p.e, i, &info) == CRVIOS_OK);
    CHECK(std::string(info.id) == expected[i]);
  }
  CHECK(p.e->param_set(p.e, CRVIOS_PARAM_BACKEND_WINDOW_SIZE, 7) == CRVIOS_OK);
  REQUIRE(p.e->start(p.e) == CRVIOS_OK);
  CHECK(p.e->param_set(p.e, CRVIOS_PARAM_BACKEND_WINDOW_SIZE, 8) == CRVIOS_ERR_BAD_STATE);
  CHECK(p.e->param_set(p.e, CRVIOS_PARAM_FRONTEND_MAX_FEATURES, 42) == CRVIOS_OK);
  test::Frame f(1, {0});
  REQUIRE(p.e->add_frame(p.e, &f.frame) == CRVIOS_OK);
  crvios_frame_stats stats{};
  stats.struct_size = sizeof stats;
  REQUIRE(p.e->get_frame_stats(p.e, &stats) == CRVIOS_OK);
  CHECK(stats.features_used == 42);  // the tracker's Phi
  CHECK(stats.window_states == 7);
}

TEST_CASE("estimator glue: config keys, IMU calibration and a refused front-end are clear errors") {
  Probe::cameras = Cameras::Mono;
  CHECK(create_error(1, R"({"mode": 1})").empty());
  CHECK(create_error(1, R"({"mdoe": 1})") == "probe: unknown config key 'mdoe' (expected one of: mode)");
  {
    crvios_calibration c = test::calibration(1);
    c.imu.gyro_noise_density = 0;
    const crvios_estimator_config config{sizeof config, 0, "{}", &c};
    CHECK_THROWS_WITH_AS(crvios::sdk::detail::make_estimator<Probe>(config),
                         doctest::Contains("probe: the IMU calibration"), crvios::sdk::ConfigError);
  }
  Probe::klt_window = 14;  // even: the tracker refuses it
  Instance p(1);
  CHECK(p.e->start(p.e) == CRVIOS_ERR_BAD_CONFIG);
  CHECK(p.error().find("probe: front-end refused its parameters: ") == 0);
  Probe::klt_window = 15;
}
