#include <doctest/doctest.h>

#include <cstdint>
#include <cstring>
#include <string>

#include "crvios/host/error.hpp"
#include "crvios/host/plugin_host/instances.hpp"

using crvios::plugin_host::EstimatorInstance;

namespace {

// A vtable with only what params() calls; the count comes from plugin_data.
uint32_t count_of(const crvios_estimator* self) { return *static_cast<const uint32_t*>(self->plugin_data); }
int32_t info_of(const crvios_estimator*, uint32_t index, crvios_param_info* out) {
  std::strncpy(out->id, ("p" + std::to_string(index)).c_str(), sizeof out->id - 1);
  return CRVIOS_OK;
}
void destroy(const crvios_estimator*) {}

crvios_estimator vtable(uint32_t* count) {
  crvios_estimator v{};
  v.struct_size = sizeof v;
  v.plugin_data = count;
  v.destroy = &destroy;
  v.param_count = &count_of;
  v.param_info = &info_of;
  return v;
}

}  // namespace

TEST_CASE("params() reads up to kMaxParams descriptors and refuses a plugin declaring more") {
  uint32_t count = EstimatorInstance::kMaxParams;
  crvios_estimator v = vtable(&count);
  EstimatorInstance e(nullptr, &v, "fake");
  CHECK(e.params().size() == EstimatorInstance::kMaxParams);
  CHECK(std::string(e.params().back().id) == "p" + std::to_string(EstimatorInstance::kMaxParams - 1));

  // A garbage count (here the largest) must not make the host call
  // param_info four billion times.
  count = UINT32_MAX;
  try {
    (void)e.params();
    FAIL("expected PluginError");
  } catch (const crvios::PluginError& error) {
    CHECK(std::string(error.what()).find("'fake': param_count returned 4294967295") != std::string::npos);
  }
}
