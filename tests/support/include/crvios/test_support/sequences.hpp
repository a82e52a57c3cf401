// Short synthetic sequences for tests, rendered by the host's simulator.
#pragma once

#include <crvios/host/sim/simulator.hpp>

#include <cstdint>
#include <filesystem>

namespace crvios::test_support {

/// Renders `duration_s` of the procedural preset `preset` with `seed` into
/// `out_dir` (removed first) and returns what the simulator wrote (its
/// timing fields are 0 when the sequence came from the cache). Every other
/// option is the simulator's default. Throws what the simulator throws.
///
/// With the environment variable CRVIOS_TEST_SEQUENCE_CACHE set to a folder,
/// each sequence is rendered once into it and copied to `out_dir` from there:
/// scripts/test.sh points both of its test runs at one folder, so that the
/// sanitizer run does not render again, instrumented, what the normal run
/// rendered (a seed renders byte-identically under either compiler; the
/// simulator itself is tested under the sanitizers by test_sim).
sim::SimResult render_preset(const std::filesystem::path& out_dir, sim::Preset preset, double duration_s,
                             uint32_t seed);

}  // namespace crvios::test_support
