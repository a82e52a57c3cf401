#include <doctest/doctest.h>
#include <stdlib.h>

#include <filesystem>
#include <fstream>

#include "crvios/host/error.hpp"
#include "crvios/host/plugin_host/registry.hpp"
#include "test_plugin_paths.hpp"

using namespace crvios::plugin_host;
namespace fs = std::filesystem;

namespace {

// A scratch plugin dir holding a renamed copy of the C examples, a junk
// .so and the ABI-2 library.
fs::path scratch_dir(const std::string& name) {
  const fs::path dir = fs::path(CRVIOS_TEST_TMP_DIR) / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  fs::copy_file(crvios::test::c_examples_path(), dir / "crvios_copy_of_examples.so");
  fs::copy_file(crvios::test::abi2_path(), dir / "crvios_abi2_only.so");
  std::ofstream(dir / "junk.so") << "not an ELF file\n";
  std::ofstream(dir / "README.txt") << "ignored: not a .so\n";
  return dir;
}

struct EnvGuard {
  explicit EnvGuard(const std::string& value) { ::setenv("CRVIOS_PLUGIN_PATH", value.c_str(), 1); }
  ~EnvGuard() { ::unsetenv("CRVIOS_PLUGIN_PATH"); }
};

}  // namespace

TEST_CASE("the default search path: exe-relative, build dir, install dir, then CRVIOS_PLUGIN_PATH") {
  EnvGuard env("/tmp/crvios_a::/tmp/crvios_b");
  const auto dirs = PluginRegistry::default_search_path();
  REQUIRE(dirs.size() == 5);
  CHECK(fs::path(dirs[0]).lexically_normal().string().find("lib/crvios/plugins") != std::string::npos);
  CHECK(dirs[1] == CRVIOS_PLUGIN_BUILD_DIR);
  CHECK(dirs[2] == CRVIOS_PLUGIN_INSTALL_DIR);
  CHECK(dirs[3] == "/tmp/crvios_a");  // the empty entry between :: is skipped
  CHECK(dirs[4] == "/tmp/crvios_b");
}

TEST_CASE("discovery records plugins and failures, never throws, first on the path wins") {
  const fs::path dir = scratch_dir("registry_env");
  EnvGuard env(dir.string());
  PluginRegistry registry;
  registry.discover();
  const PluginInfo* dr = registry.find("imu_dead_reckoning");
  REQUIRE(dr != nullptr);
  // The build tree comes before CRVIOS_PLUGIN_PATH.
  CHECK(fs::path(dr->path).filename() == "crvios_c_examples.so");
  CHECK(dr->kind == CRVIOS_KIND_ESTIMATOR);
  CHECK(dr->version == "1.0.0");
  REQUIRE(dr->params.size() == 3);
  CHECK(dr->params[0].id == "init.rest_samples");
  CHECK(dr->params[0].integer);
  CHECK_FALSE(dr->params[0].online);
  CHECK(dr->params[2].online);
  bool dup_warned = false;
  for (const std::string& w : registry.warnings())
    if (w.find("duplicate plugin id 'imu_dead_reckoning'") != std::string::npos &&
        w.find("crvios_copy_of_examples.so") != std::string::npos && w.find("crvios_c_examples.so") != std::string::npos)
      dup_warned = true;
  CHECK(dup_warned);
  bool abi2 = false, junk = false;
  for (const LibraryFailure& f : registry.failures()) {
    if (f.path.find("crvios_abi2_only.so") != std::string::npos)
      abi2 = f.reason.find("plugin speaks ABI 2, host speaks 1..1") != std::string::npos;
    if (f.path.find("junk.so") != std::string::npos) junk = f.reason.find("cannot load") != std::string::npos;
  }
  CHECK(abi2);
  CHECK(junk);
}

TEST_CASE("extra directories alone, and creation by id") {
  const fs::path dir = scratch_dir("registry_extra");
  PluginRegistry registry({dir.string()}, false);
  REQUIRE(registry.search_path().size() == 1);
  registry.discover();
  const PluginInfo* p = registry.find("fixed_decimation");
  REQUIRE(p != nullptr);
  CHECK(fs::path(p->path).filename() == "crvios_copy_of_examples.so");
  PolicyInstance policy = registry.create_policy("fixed_decimation", "{}");
  CHECK(policy.plugin_id() == "fixed_decimation");
  CHECK_THROWS_WITH_AS(registry.create_estimator("fixed_decimation", "{}", crvios_calibration{}),
                       doctest::Contains("known estimators: imu_dead_reckoning"), crvios::PluginError);
  CHECK_THROWS_WITH_AS(registry.create_policy("fixed_decimation", "[1]"), doctest::Contains("takes no configuration"),
                       crvios::PluginError);
  CHECK(registry.open_file(p->path).get() == registry.open_file(p->path).get());
}
