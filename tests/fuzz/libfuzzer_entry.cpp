// The libFuzzer entry point of one harness, chosen at compile time
// (CRVIOS_FUZZ_HARNESS, see CMakeLists.txt), so that each harness is its own
// executable with its own coverage map.
#include "harness.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  return crvios::fuzz::CRVIOS_FUZZ_HARNESS(data, size);
}
