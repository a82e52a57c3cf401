// Each policy plugin once through the C ABI: loaded with dlopen, negotiated,
// created by id, driven through its vtable.
#include <dlfcn.h>
#include <doctest/doctest.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "harness.hpp"

namespace {

struct Library {
  void* handle = nullptr;
  const crvios_library* lib = nullptr;
  explicit Library(const std::string& name) {
    const std::string path = std::string(CRVIOS_POLICY_PLUGIN_DIR) + "/crvios_" + name + ".so";
    handle = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
    REQUIRE_MESSAGE(handle != nullptr, dlerror());
    void* symbol = dlsym(handle, CRVIOS_ENTRY_SYMBOL);
    REQUIRE(symbol != nullptr);
    auto entry = reinterpret_cast<crvios_entry_fn>(symbol);
    uint32_t spoken = 0;
    REQUIRE(entry(1, 1, &spoken, &lib) == CRVIOS_OK);
    CHECK(spoken == CRVIOS_ABI_VERSION);
    REQUIRE(lib->init(nullptr) == CRVIOS_OK);
    REQUIRE(lib->plugin_count() == 1);
    CHECK(std::string(lib->plugin_descriptor(0)->id) == name);
    CHECK(lib->plugin_descriptor(0)->kind == CRVIOS_KIND_POLICY);
  }
  ~Library() {
    if (lib) lib->deinit();
    if (handle) dlclose(handle);
  }
  const crvios_policy* create(const char* id, const char* json) {
    const crvios_policy_config c = test::config(json);
    char error[256] = "";
    const crvios_policy* p = lib->create_policy(id, &c, error, sizeof error);
    REQUIRE_MESSAGE(p != nullptr, error);
    return p;
  }
};

}  // namespace

TEST_CASE("ABI: agility_dropper drops gentle frames through the vtable") {
  Library l("agility_dropper");
  const crvios_policy* p = l.create("agility_dropper", "{}");
  CHECK(p->param_count(p) == 12);
  CHECK(p->param_set(p, "l_alpha", 20) == CRVIOS_OK);
  CHECK(p->param_set(p, "l_alpha", 0.5) == CRVIOS_ERR_OUT_OF_RANGE);
  CHECK(p->param_set(p, "no_such", 1) == CRVIOS_ERR_UNKNOWN_ID);
  test::Estimator e;
  const crvios_policy_context ctx = e.context();
  test::Decision init;
  REQUIRE(p->start(p, &ctx, &init.d) == CRVIOS_OK);
  CHECK(p->param_set(p, "l_alpha", 30) == CRVIOS_ERR_BAD_STATE);
  test::Host host;
  std::vector<int> dropped;
  for (int k = 0; k < 9; ++k) {
    for (int i = 0; i < 10; ++i) {
      const crvios_imu_sample s = test::imu((k * 10 + i) * 5000000LL, 0.01, 0, 0, 0, 0, 9.81);
      REQUIRE(p->add_imu(p, &s) == CRVIOS_OK);
    }
    test::Decision d;
    const crvios_frame_context f = host.context(e, k * 50000000LL);
    REQUIRE(p->decide(p, &f, &d.d) == CRVIOS_OK);
    if (d.d.drop) dropped.push_back(k);
    const crvios_frame_outcome o = host.finish(e, d, k * 50000000LL);
    REQUIRE(p->frame_done(p, &o) == CRVIOS_OK);
  }
  CHECK(dropped == std::vector<int>{2, 5, 8});
  p->destroy(p);
}

TEST_CASE("ABI: delta_thresholds drops on a resource sample and adapts parameters") {
  Library l("delta_thresholds");
  const crvios_policy* p = l.create("delta_thresholds", "{}");
  REQUIRE(p->param_set(p, "kappa_0_p", 0) == CRVIOS_OK);
  test::Estimator e;
  const crvios_policy_context ctx = e.context();
  test::Decision init;
  REQUIRE(p->start(p, &ctx, &init.d) == CRVIOS_OK);
  const crvios_resource_sample r = test::chi_sample(0, 95);
  REQUIRE(p->add_resource(p, &r) == CRVIOS_OK);
  test::Host host;
  host.kappa_f = 5;
  host.kappa_p = 1;
  test::Decision d;
  crvios_frame_context f = host.context(e, 0);
  REQUIRE(p->decide(p, &f, &d.d) == CRVIOS_OK);
  CHECK(d.d.drop == 1);
  host.finish(e, d, 0);
  // Next frame: kappa_f 0, no drop; kappa_p 2 > 0: Delta 25 reduces both.
  test::Decision d2;
  f = host.context(e, 50000000);
  REQUIRE(p->decide(p, &f, &d2.d) == CRVIOS_OK);
  CHECK(d2.d.drop == 0);
  double phi = 0, lambda = 0;
  CHECK(d2.has_change(CRVIOS_PARAM_FRONTEND_MAX_FEATURES, &phi));
  CHECK(d2.has_change(CRVIOS_PARAM_BACKEND_MAX_ITERATIONS, &lambda));
  CHECK(phi == 150);
  CHECK(lambda == 7);  // step 25 % of 10 = 2.5, rounded half away from zero to 3
  p->destroy(p);
}

TEST_CASE("ABI: region_init sets the initial parameters; a bad config is refused with a reason") {
  Library l("region_init");
  std::ifstream f(CRVIOS_POLICY_SOURCE_DIR "/region_init/paper_tables.json");
  nlohmann::json c;
  c["tables"] = nlohmann::json::parse(f)["tables"];
  const std::string text = c.dump();
  const crvios_policy* p = l.create("region_init", text.c_str());
  test::Estimator e;  // 2 x 1.7 GHz
  const crvios_policy_context ctx = e.context();
  test::Decision init;
  REQUIRE(p->start(p, &ctx, &init.d) == CRVIOS_OK);
  double phi = 0;
  CHECK(init.has_change(CRVIOS_PARAM_FRONTEND_MAX_FEATURES, &phi));
  CHECK(phi == 92);
  p->destroy(p);

  const crvios_policy_config bad = test::config(R"({"tables": 3})");
  char error[256] = "";
  CHECK(l.lib->create_policy("region_init", &bad, error, sizeof error) == nullptr);
  CHECK(std::string(error).find("/tables: expected an object") != std::string::npos);
}
