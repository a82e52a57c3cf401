// Each policy plugin once through the C ABI: loaded with dlopen, negotiated,
// created by id, driven through its vtable.
#include <dlfcn.h>
#include <doctest/doctest.h>

#include <string>

#include "crvios/host/plugin_host/instances.hpp"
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
  // Driven by the host's chain through its adapter of the host's instance.
  crvios::plugin_host::PolicyInstance instance(nullptr, p, "agility_dropper");
  crvios::plugin_host::InstancePolicy link(instance);
  test::Estimator e;
  test::Host host(e, {&link});
  host.start(e);
  CHECK(instance.set_param("l_alpha", 30) == CRVIOS_ERR_BAD_STATE);
  std::string decisions;
  for (int k = 0; k < 9; ++k) {
    for (int i = 0; i < 10; ++i) {
      const crvios_imu_sample s = test::imu((k * 10 + i) * 5000000LL, 0.01, 0, 0, 0, 0, 9.81);
      REQUIRE(instance.add_imu(s) == CRVIOS_OK);
    }
    const auto d = host.step(k * 50000000LL);
    REQUIRE(d.answers[0].status == CRVIOS_OK);
    decisions += d.drop ? 'D' : 'P';
  }
  CHECK(decisions == "PPDPPDPPD");
  CHECK(host.chain.stats().policy_errors == 0);  // frame_done accepted every outcome
}

TEST_CASE("ABI: delta_thresholds drops on a resource sample and adapts parameters") {
  Library l("delta_thresholds");
  const crvios_policy* p = l.create("delta_thresholds", "{}");
  REQUIRE(p->param_set(p, "kappa_0_p", 0) == CRVIOS_OK);
  crvios::plugin_host::PolicyInstance instance(nullptr, p, "delta_thresholds");
  crvios::plugin_host::InstancePolicy link(instance);
  test::Estimator e;
  test::Host host(e, {&link});
  host.start(e);
  host.chain.add_resource(test::chi_sample(0, 95));
  // Delta 25 > Delta_0 20; kappa_0_f 1, kappa_0_p 0. Frame 0: kappa_f 0, no
  // drop, kappa_p 0, no update. Frame 1: kappa_f 1, no drop; kappa_p 1 > 0:
  // both reduced, step 25 % of 10 = 2.5 rounded half away from zero to 3,
  // 25 % of 200 = 50. Frame 2: kappa_f 2 > 1: dropped, nothing applied.
  // Frame 3: kappa_p still 1 (the drop added nothing): reduced again.
  std::string decisions;
  std::vector<double> lambda, phi;
  for (int k = 0; k < 4; ++k) {
    const auto d = host.step(k * 50000000LL);
    REQUIRE(d.answers[0].status == CRVIOS_OK);
    decisions += d.drop ? 'D' : 'P';
    lambda.push_back(e.value("backend.max_iterations"));
    phi.push_back(e.value("frontend.max_features"));
  }
  CHECK(decisions == "PPDP");
  CHECK(lambda == std::vector<double>{10, 7, 7, 4});
  CHECK(phi == std::vector<double>{200, 150, 150, 100});
}

TEST_CASE("ABI: region_init sets the initial parameters; a bad config is refused with a reason") {
  Library l("region_init");
  // By name: the plugin finds tables/msckf-paper.json in the build tree
  // beside its own library (the paper's S-MSCKF table as printed).
  const crvios_policy* p = l.create("region_init", R"({"table": "msckf-paper"})");
  crvios::plugin_host::PolicyInstance instance(nullptr, p, "region_init");
  crvios::plugin_host::InstancePolicy link(instance);
  test::Estimator e;  // 2 x 1.7 GHz
  test::Host host(e, {&link});
  const auto initial = host.start(e);
  double phi = 0;
  CHECK(test::has_change(initial[0].decision, "frontend.max_features", &phi));
  CHECK(phi == 92);
  CHECK(e.value("frontend.max_features") == 92);  // applied by the chain at start

  const crvios_policy_config bad = test::config(R"({"tables": 3})");
  char error[256] = "";
  CHECK(l.lib->create_policy("region_init", &bad, error, sizeof error) == nullptr);
  CHECK(std::string(error).find("/tables: expected an object") != std::string::npos);
}
