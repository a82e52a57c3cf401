#include <doctest/doctest.h>

#include <crvios/common/plugin/canonical_params.hpp>
#include <crvios/common/plugin/config.hpp>
#include <crvios/common/plugin/frame_images.hpp>
#include <crvios/common/plugin/state_out.hpp>
#include <crvios/params.h>

#include <cmath>

#include "calibration_fixture.hpp"

using namespace crvios::common::plugin;

TEST_CASE("frame images: camera 0 and 1 found by index, in any order; camera 1 only when needed") {
  test::Frame swapped(5, {1, 0});
  swapped.images[0].data = swapped.pixels.data() + 1;  // tell the two apart
  FrameImages out;
  REQUIRE(wrap_frame(swapped.frame, true, out).empty());
  CHECK(out.t_ns == 5);
  CHECK(out.cam0.data == swapped.pixels.data());
  CHECK(out.cam1.data == swapped.pixels.data() + 1);
  CHECK(out.cam0.cols == 64);
  CHECK(out.cam0.rows == 48);
  CHECK(out.cam0.step[0] == 64);
  CHECK(out.cam0.type() == CV_8UC1);

  REQUIRE(wrap_frame(swapped.frame, false, out).empty());
  CHECK(out.cam1.empty());

  test::Frame mono(6, {0});
  CHECK(wrap_frame(mono.frame, false, out).empty());
  CHECK(wrap_frame(mono.frame, true, out) == "a frame needs the images of camera 0 and camera 1");
  test::Frame only1(7, {1});
  CHECK(wrap_frame(only1.frame, false, out) == "a frame needs the images of camera 0");
}

TEST_CASE("frame images: a stride wider than the row is kept") {
  test::Frame f(1, {0});
  f.images[0].width = 60;
  FrameImages out;
  REQUIRE(wrap_frame(f.frame, false, out).empty());
  CHECK(out.cam0.cols == 60);
  CHECK(out.cam0.step[0] == 64);
}

TEST_CASE("canonical parameter specs: id, type and name from the vocabulary, bounds from the estimator") {
  const auto phi = canonical_spec(CRVIOS_PARAM_FRONTEND_MAX_FEATURES, {20, 500, 150, true});
  CHECK(phi.id == "frontend.max_features");
  CHECK(phi.integer);
  CHECK(phi.online);
  CHECK(phi.name == "most features tracked per frame (Phi)");
  CHECK(phi.min_value == 20);
  CHECK(phi.max_value == 500);
  CHECK(phi.default_value == 150);
  const auto r = canonical_spec(CRVIOS_PARAM_FRONTEND_IMAGE_SCALE, {0.25, 1, 1, false});
  CHECK_FALSE(r.integer);
  CHECK_FALSE(r.online);
  const auto lambda = canonical_spec(CRVIOS_PARAM_BACKEND_MAX_ITERATIONS, {1, 20, 8, false, "Gauss-Newton iterations"});
  CHECK(lambda.name == "Gauss-Newton iterations");
  for (const char* id : CRVIOS_CANONICAL_PARAM_IDS) CHECK_NOTHROW(canonical_spec(id, {1, 2, 1, false}));
  CHECK_THROWS_AS(canonical_spec("filter.chi2_scale", {1, 2, 1, false}), std::logic_error);
}

TEST_CASE("state out: ABI quaternion order, flags, row-major covariance") {
  StateEstimate e;
  e.state.t_ns = 9;
  e.state.q_w_i = Eigen::Quaterniond(Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitZ()));
  e.state.p_w_i = {1, 2, 3};
  e.state.v_w_i = {4, 5, 6};
  e.state.b_g = {0.1, 0.2, 0.3};
  e.state.b_a = {-0.1, -0.2, -0.3};
  crvios_state s{};
  fill_state(e, s);
  CHECK(s.t_ns == 9);
  CHECK(s.q_w_i[2] == doctest::Approx(std::sin(0.25)));
  CHECK(s.q_w_i[3] == doctest::Approx(std::cos(0.25)));
  CHECK(s.p_w_i[2] == 3);
  CHECK(s.v_w_i[0] == 4);
  CHECK(s.bias_gyro[1] == 0.2);
  CHECK(s.bias_accel[2] == -0.3);
  CHECK(s.flags == (CRVIOS_STATE_POSE_VALID | CRVIOS_STATE_VELOCITY_VALID | CRVIOS_STATE_BIASES_VALID));

  Eigen::Matrix<double, 6, 6> C = Eigen::Matrix<double, 6, 6>::Zero();
  C(0, 5) = 7;
  e.pose_covariance = C;
  fill_state(e, s);
  CHECK((s.flags & CRVIOS_STATE_COVARIANCE_VALID) != 0);
  CHECK(s.covariance_pose[5] == 7);  // row 0, column 5
  CHECK(s.covariance_pose[30] == 0);
}

TEST_CASE("frame stats: blank is -1 everywhere but the time; tracker counts, stereo -1 in mono") {
  crvios_frame_stats s = blank_frame_stats(11);
  CHECK(s.struct_size == sizeof s);
  CHECK(s.t_ns == 11);
  CHECK(s.features_used == -1);
  CHECK(s.frontend_ns == -1);
  crvios::common::TrackerStats t;
  t.detected = 3;
  t.tracked = 4;
  t.stereo_matched = 5;
  add_tracker_stats(t, false, s);
  CHECK(s.features_detected == 3);
  CHECK(s.features_tracked == 4);
  CHECK(s.features_stereo_matched == -1);
  add_tracker_stats(t, true, s);
  CHECK(s.features_stereo_matched == 5);
}

TEST_CASE("config: an object with known keys only, errors name the plugin") {
  CHECK(parse_config("{}", {}, "msckf").empty());
  CHECK(parse_config(nullptr, {}, "msckf").empty());
  CHECK(parse_config(R"({"a": 1})", {"a", "b"}, "vins")["a"] == 1);
  CHECK_THROWS_WITH_AS(parse_config(R"({"x": 1})", {}, "msckf"),
                       "msckf: unknown config key 'x' (msckf takes no config keys; its settings are parameters)",
                       crvios::sdk::ConfigError);
  CHECK_THROWS_WITH_AS(parse_config(R"({"c": 1})", {"a", "b"}, "vins"),
                       "vins: unknown config key 'c' (expected one of: a, b)", crvios::sdk::ConfigError);
  CHECK_THROWS_WITH_AS(parse_config("[1]", {}, "okvis"), "okvis: config must be a JSON object",
                       crvios::sdk::ConfigError);
  CHECK_THROWS_WITH_AS(parse_config("{", {}, "okvis"), doctest::Contains("okvis: config is not valid JSON"),
                       crvios::sdk::ConfigError);
  // Refused before nlohmann::json's recursive parser sees it (the text a
  // host passes through the ABI need not come from a checked profile).
  const std::string deep = "{\"a\": " + std::string(100000, '[');
  CHECK_THROWS_WITH_AS(parse_config(deep.c_str(), {"a"}, "msckf"),
                       "msckf: config /a/0/0/0/0/0/0/0/…: JSON nested deeper than 64 levels (line 1, column 70)",
                       crvios::sdk::ConfigError);
}
