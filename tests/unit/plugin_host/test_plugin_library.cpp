#include <dlfcn.h>
#include <doctest/doctest.h>

#include <string>

#include "crvios/host/calibration.hpp"
#include "crvios/host/error.hpp"
#include "crvios/host/plugin_host/plugin_host.hpp"
#include "test_plugin_paths.hpp"

using namespace crvios::plugin_host;
using crvios::test::abi2_path;
using crvios::test::broken_path;
using crvios::test::c_examples_path;

namespace {
std::string error_of(const std::string& path) {
  try {
    PluginLibrary::open(path);
  } catch (const crvios::PluginError& e) {
    return e.what();
  }
  return "";
}
bool mapped(const std::string& path) {
  void* h = ::dlopen(path.c_str(), RTLD_NOW | RTLD_NOLOAD);
  if (h) ::dlclose(h);
  return h != nullptr;
}
}  // namespace

TEST_CASE("the C example library loads, negotiates ABI 1 and describes its two plugins") {
  auto lib = PluginLibrary::open(c_examples_path());
  CHECK(lib->abi_version() == CRVIOS_ABI_VERSION);
  const auto d = lib->descriptors();
  REQUIRE(d.size() == 2);
  CHECK(d[0].id == "imu_dead_reckoning");
  CHECK(d[0].kind == CRVIOS_KIND_ESTIMATOR);
  CHECK(d[1].id == "fixed_decimation");
  CHECK(d[1].kind == CRVIOS_KIND_POLICY);
  CHECK(lib->has_plugin("fixed_decimation", CRVIOS_KIND_POLICY));
  CHECK_FALSE(lib->has_plugin("fixed_decimation", CRVIOS_KIND_ESTIMATOR));
  // Opening the same file again yields the same library (init once per load).
  CHECK(PluginLibrary::open(c_examples_path()).get() == lib.get());
}

TEST_CASE("a library speaking only ABI 2 is refused with both versions in the message") {
  const std::string msg = error_of(abi2_path());
  CHECK(msg.find("plugin speaks ABI 2, host speaks 1..1") != std::string::npos);
  CHECK(msg.find("crvios_abi2_only.so") != std::string::npos);
  CHECK_FALSE(PluginLibrary::is_loaded(abi2_path()));
}

TEST_CASE("negotiate passes the offer through and reports the plugin's answer") {
  auto lib = PluginLibrary::open(c_examples_path());
  const Negotiation refused = negotiate(lib->entry(), 99, 99);
  CHECK(refused.status == CRVIOS_ERR_UNSUPPORTED);
  CHECK(refused.abi_spoken == 1);
  CHECK(refused.library == nullptr);
  const Negotiation ok = negotiate(lib->entry(), 1, 5);
  CHECK(ok.status == CRVIOS_OK);
  CHECK(ok.library == &lib->table());
}

TEST_CASE("files that are not plugins are refused with a reason") {
  CHECK(error_of("/nonexistent/crvios_x.so").find("no such plugin file") != std::string::npos);
  const std::string libc_like = error_of("/usr/lib/x86_64-linux-gnu/libm.so.6");
  if (!libc_like.empty()) CHECK(libc_like.find("symbol crvios_entry not found") != std::string::npos);
}

TEST_CASE("creation refusals carry the plugin's reason") {
  auto lib = PluginLibrary::open(c_examples_path());
  const crvios_calibration calib = crvios::Calibration::euroc().to_abi();
  CHECK_THROWS_WITH_AS(lib->create_estimator("imu_dead_reckoningX", "{}", calib),
                       doctest::Contains("no estimator with this id"), crvios::PluginError);
  CHECK_THROWS_WITH_AS(lib->create_estimator("imu_dead_reckoning", "{\"a\": 1}", calib),
                       doctest::Contains("takes no configuration"), crvios::PluginError);
  CHECK_THROWS_AS(lib->create_policy("imu_dead_reckoning", "{}"), crvios::PluginError);
}

TEST_CASE("a library stays loaded while an instance lives, and is unloaded after (its image stays pinned)") {
  const std::string path = c_examples_path();
  REQUIRE_FALSE(PluginLibrary::is_loaded(path));
  EstimatorInstance e;
  PolicyInstance p;
  {
    auto lib = PluginLibrary::open(path);
    e = lib->create_estimator("imu_dead_reckoning", "{}", crvios::Calibration::euroc().to_abi());
    p = lib->create_policy("fixed_decimation", "{}");
  }
  // No PluginLibrary handle left, only the instances.
  CHECK(PluginLibrary::is_loaded(path));
  CHECK(mapped(path));
  CHECK(e.start() == CRVIOS_OK);
  crvios_imu_sample s{sizeof(crvios_imu_sample), 0, 1000, {0, 0, 0}, {0, 0, 9.81}};
  CHECK(e.add_imu(s) == CRVIOS_OK);
  e.reset();
  CHECK(PluginLibrary::is_loaded(path));  // the policy still holds it
  CHECK(p.param("decimation.every_n") == doctest::Approx(5.0));
  p.reset();
  CHECK_FALSE(PluginLibrary::is_loaded(path));  // deinit ran, the handle is closed
  // ... but the image is never unmapped (RTLD_NODELETE; see plugin_api/README.md).
  CHECK(mapped(path));
  CHECK(PluginLibrary::loaded_count() == 0);
}

TEST_CASE("the plugin log reaches the host's sink") {
  std::vector<std::string> seen;
  set_plugin_log_sink([&](uint32_t, const std::string& library, const std::string& message) {
    seen.push_back(library + ": " + message);
  });
  {
    auto lib = PluginLibrary::open(c_examples_path());
  }
  set_plugin_log_sink(nullptr);
  REQUIRE(seen.size() == 1);
  CHECK(seen[0].find("crvios_c_examples.so: crvios_c_examples initialized") != std::string::npos);
}

TEST_CASE("instances are move-only owners and mirror the vtable statuses") {
  auto lib = PluginLibrary::open(c_examples_path());
  PolicyInstance p = lib->create_policy("fixed_decimation", "{}");
  PolicyInstance q = std::move(p);
  CHECK_FALSE(static_cast<bool>(p));
  REQUIRE(static_cast<bool>(q));
  CHECK(q.set_param("decimation.every_n", 1.0) == CRVIOS_ERR_OUT_OF_RANGE);
  CHECK(q.set_param("decimation.every_n", 3.5) == CRVIOS_ERR_OUT_OF_RANGE);
  CHECK(q.set_param("decimation.nope", 3.0) == CRVIOS_ERR_UNKNOWN_ID);
  CHECK(q.last_error().find("unknown parameter") != std::string::npos);
  CHECK(q.param("decimation.every_n") == doctest::Approx(5.0));
  CHECK(status_name(CRVIOS_ERR_OUT_OF_RANGE) == "CRVIOS_ERR_OUT_OF_RANGE");
}
