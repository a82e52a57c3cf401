// Paths of the test plugin libraries built by tests/plugins/.
#pragma once

#include <string>

namespace crvios::test {
inline std::string c_examples_path() { return std::string(CRVIOS_TEST_PLUGIN_DIR) + "/crvios_c_examples.so"; }
inline std::string broken_path() { return std::string(CRVIOS_TEST_BROKEN_PLUGIN_DIR) + "/crvios_broken.so"; }
inline std::string abi2_path() { return std::string(CRVIOS_TEST_BROKEN_PLUGIN_DIR) + "/crvios_abi2_only.so"; }
}  // namespace crvios::test
