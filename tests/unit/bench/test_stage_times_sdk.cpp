// crvios.stage_times/1 through the C++ SDK and the host's reader: an
// estimator that declares stages has the extension and publishes the times
// of each accepted frame; one that declares none does not have it.
#include <crvios/host/plugin_host/stage_times.hpp>
#include <crvios/sdk/plugin.hpp>

#include <doctest/doctest.h>

#include <cstdio>
#include <memory>
#include <string>
#include <vector>

namespace {

/// Accepts a frame unless its time is odd; stage k of a frame at t gets
/// t * 10 + k ns, added in two parts to show that parts add up.
class Staged : public crvios::sdk::Estimator {
 public:
  explicit Staged(const crvios_estimator_config& c) : Estimator(c) {
    declare_stage({"frontend.a", "first"});
    declare_stage({"backend.b", "second"});
  }
  int32_t on_imu(const crvios_imu_sample&) override { return CRVIOS_OK; }
  int32_t on_frame(const crvios_frame& f) override {
    for (size_t k = 0; k < 2; ++k) {
      add_stage_ns(k, f.t_ns * 5);
      add_stage_ns(k, f.t_ns * 5 + static_cast<int64_t>(k));
    }
    return f.t_ns % 2 == 1 ? fail("odd frame time", CRVIOS_ERR_INVALID_ARGUMENT) : CRVIOS_OK;
  }
  int32_t on_state(crvios_state&) override { return CRVIOS_NOT_READY; }
};

class NoStages : public crvios::sdk::Estimator {
 public:
  explicit NoStages(const crvios_estimator_config& c) : Estimator(c) {}
  int32_t on_imu(const crvios_imu_sample&) override { return CRVIOS_OK; }
  int32_t on_frame(const crvios_frame&) override { return CRVIOS_OK; }
  int32_t on_state(crvios_state&) override { return CRVIOS_NOT_READY; }
};

struct Rig {
  crvios_calibration calibration{};
  std::vector<uint8_t> pixels = std::vector<uint8_t>(16, 100);
  crvios_image image{};
  Rig() {
    calibration.struct_size = sizeof calibration;
    calibration.camera_count = 1;
    calibration.cameras[0].struct_size = sizeof(crvios_camera_calibration);
    calibration.cameras[0].width = 4;
    calibration.cameras[0].height = 4;
    image.struct_size = sizeof image;
    image.width = image.height = image.stride_bytes = 4;
    image.pixel_format = CRVIOS_PIXEL_GRAY8;
    image.data = pixels.data();
  }
  template <class T>
  std::unique_ptr<const crvios_estimator, void (*)(const crvios_estimator*)> create() {
    crvios_estimator_config c{};
    c.struct_size = sizeof c;
    c.config_json = "{}";
    c.calibration = &calibration;
    return {crvios::sdk::detail::make_estimator<T>(c), [](const crvios_estimator* e) { e->destroy(e); }};
  }
  int32_t frame(const crvios_estimator* e, int64_t t_ns) {
    crvios_frame f{};
    f.struct_size = sizeof f;
    f.image_count = 1;
    f.t_ns = t_ns;
    f.images = &image;
    return e->add_frame(e, &f);
  }
};

}  // namespace

TEST_CASE("stage_times/1: an SDK estimator that declares stages publishes each accepted frame's times") {
  Rig rig;
  auto e = rig.create<Staged>();
  const auto* ext = static_cast<const crvios_stage_times_ext*>(e->get_extension(e.get(), CRVIOS_EXT_STAGE_TIMES));
  REQUIRE(ext != nullptr);
  CHECK(ext->struct_size == sizeof(crvios_stage_times_ext));
  CHECK(e->get_extension(e.get(), "crvios.stage_times/2") == nullptr);
  REQUIRE(ext->stage_count(e.get()) == 2);
  crvios_stage_info info{};
  info.struct_size = sizeof info;
  REQUIRE(ext->stage_info(e.get(), 1, &info) == CRVIOS_OK);
  CHECK(std::string(info.name) == "backend.b");
  CHECK(std::string(info.description) == "second");
  CHECK(ext->stage_info(e.get(), 2, &info) == CRVIOS_ERR_UNKNOWN_ID);
  CHECK(ext->stage_info(e.get(), 0, nullptr) == CRVIOS_ERR_INVALID_ARGUMENT);

  int64_t t = -1;
  int64_t ns[2] = {-1, -1};
  CHECK(ext->last_frame(e.get(), &t, ns, 2) == CRVIOS_ERR_BAD_STATE);
  REQUIRE(e->start(e.get()) == CRVIOS_OK);
  CHECK(ext->last_frame(e.get(), &t, ns, 2) == CRVIOS_NOT_READY);
  CHECK(t == -1);

  const crvios::plugin_host::StageTimes reader(e.get());
  REQUIRE(reader.available());
  CHECK(reader.problem().empty());
  CHECK(reader.names() == std::vector<std::string>{"frontend.a", "backend.b"});
  CHECK(reader.descriptions() == std::vector<std::string>{"first", "second"});
  std::vector<int64_t> got{7};
  CHECK_FALSE(reader.frame_times(100, got));
  CHECK(got.empty());

  REQUIRE(rig.frame(e.get(), 100) == CRVIOS_OK);
  REQUIRE(reader.frame_times(100, got));
  CHECK(got == std::vector<int64_t>{1000, 1001});
  CHECK_FALSE(reader.frame_times(99, got));  // the last accepted frame is at 100

  // A refused frame does not replace the last accepted one's times.
  REQUIRE(rig.frame(e.get(), 101) < 0);
  REQUIRE(ext->last_frame(e.get(), &t, ns, 2) == CRVIOS_OK);
  CHECK(t == 100);
  CHECK(ns[0] == 1000);
  CHECK(ns[1] == 1001);

  REQUIRE(rig.frame(e.get(), 200) == CRVIOS_OK);
  ns[1] = -5;
  CHECK(ext->last_frame(e.get(), &t, ns, 1) == CRVIOS_ERR_BUFFER_TOO_SMALL);
  CHECK(t == 200);
  CHECK(ns[0] == 2000);
  CHECK(ns[1] == -5);
  CHECK(ext->last_frame(e.get(), nullptr, ns, 2) == CRVIOS_ERR_INVALID_ARGUMENT);
}

TEST_CASE("stage_times/1: an estimator that declares no stage does not have the extension") {
  Rig rig;
  auto e = rig.create<NoStages>();
  CHECK(e->get_extension(e.get(), CRVIOS_EXT_STAGE_TIMES) == nullptr);
  const crvios::plugin_host::StageTimes reader(e.get());
  CHECK_FALSE(reader.available());
  CHECK(reader.problem().empty());
  REQUIRE(e->start(e.get()) == CRVIOS_OK);
  REQUIRE(rig.frame(e.get(), 100) == CRVIOS_OK);
  std::vector<int64_t> got;
  CHECK_FALSE(reader.frame_times(100, got));
  CHECK(crvios::plugin_host::StageTimes(nullptr).names().empty());
}

TEST_CASE("stage_times/1: the SDK refuses inconsistent stage declarations") {
  crvios::sdk::StageTable table;
  table.declare({"frontend.a", ""});
  CHECK_THROWS_AS(table.declare({"frontend.a", "again"}), std::logic_error);
  CHECK_THROWS_AS(table.declare({"", "empty"}), std::logic_error);
  CHECK_THROWS_AS(table.declare({std::string(CRVIOS_ID_SIZE, 'x'), "too long"}), std::logic_error);
  for (uint32_t k = 1; k < CRVIOS_MAX_STAGES; ++k) table.declare({"s" + std::to_string(k), ""});
  CHECK(table.size() == CRVIOS_MAX_STAGES);
  CHECK_THROWS_AS(table.declare({"one.more", ""}), std::logic_error);
}

namespace {

// A hand-written C table with a repeated stage name: the host must not use it.
uint32_t two(const crvios_estimator*) { return 2; }
int32_t same_name(const crvios_estimator*, uint32_t, crvios_stage_info* out) {
  std::snprintf(out->name, sizeof out->name, "frontend.same");
  out->description[0] = '\0';
  return CRVIOS_OK;
}
int32_t never(const crvios_estimator*, int64_t*, int64_t*, uint32_t) { return CRVIOS_OK; }
const crvios_stage_times_ext kRepeated = {sizeof(crvios_stage_times_ext), 0, two, same_name, never};
const void* repeated_extension(const crvios_estimator*, const char* id) {
  return std::string(id) == CRVIOS_EXT_STAGE_TIMES ? &kRepeated : nullptr;
}

}  // namespace

TEST_CASE("stage_times/1: the host ignores a table that breaks the extension's rules, and says why") {
  crvios_estimator raw{};
  raw.struct_size = sizeof raw;
  raw.get_extension = repeated_extension;
  const crvios::plugin_host::StageTimes reader(&raw);
  CHECK_FALSE(reader.available());
  CHECK(reader.problem().find("repeated name 'frontend.same'") != std::string::npos);
  crvios_stage_times_ext shorter = kRepeated;
  shorter.struct_size = 8;
  static crvios_stage_times_ext* current = nullptr;
  current = &shorter;
  raw.get_extension = [](const crvios_estimator*, const char*) -> const void* { return current; };
  const crvios::plugin_host::StageTimes short_reader(&raw);
  CHECK_FALSE(short_reader.available());
  CHECK(short_reader.problem().find("shorter") != std::string::npos);
}
