#include "crvios/test_support/sequences.hpp"

namespace crvios::test_support {

sim::SimResult render_preset(const std::filesystem::path& out_dir, sim::Preset preset, double duration_s,
                             uint32_t seed) {
  sim::SimOptions options;
  options.out_dir = out_dir.string();
  options.preset = preset;
  options.duration_s = duration_s;
  options.seed = seed;
  std::filesystem::remove_all(out_dir);
  const sim::SimSetup setup = sim::prepare_simulation(options);
  return sim::write_simulation(setup, options);
}

}  // namespace crvios::test_support
