// Short synthetic sequences for tests, rendered by the host's simulator.
#pragma once

#include <crvios/host/sim/simulator.hpp>

#include <cstdint>
#include <filesystem>

namespace crvios::test_support {

/// Renders `duration_s` of the procedural preset `preset` with `seed` into
/// `out_dir` (removed first) and returns what the simulator wrote. Every
/// other option is the simulator's default. Throws what the simulator throws.
sim::SimResult render_preset(const std::filesystem::path& out_dir, sim::Preset preset, double duration_s,
                             uint32_t seed);

}  // namespace crvios::test_support
