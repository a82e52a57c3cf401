#include "crvios/test_support/sequences.hpp"

#include <unistd.h>

#include <cstdlib>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>

namespace crvios::test_support {

namespace fs = std::filesystem;

namespace {

sim::SimResult render(const fs::path& out_dir, sim::Preset preset, double duration_s, uint32_t seed) {
  sim::SimOptions options;
  options.out_dir = out_dir.string();
  options.preset = preset;
  options.duration_s = duration_s;
  options.seed = seed;
  fs::remove_all(out_dir);
  const sim::SimSetup setup = sim::prepare_simulation(options);
  return sim::write_simulation(setup, options);
}

constexpr const char* kCountsFile = "render_counts.txt";

/// The cached rendering of (preset, duration, seed) in `cache`, rendered
/// first if it is not there. Concurrent tests asking for the same entry each
/// render into their own folder and the first rename wins.
fs::path cached(const fs::path& cache, sim::Preset preset, double duration_s, uint32_t seed) {
  std::ostringstream key;
  key << "preset" << static_cast<int>(preset) << "-" << static_cast<int64_t>(duration_s * 1000) << "ms-seed" << seed;
  const fs::path entry = cache / key.str();
  if (fs::exists(entry / kCountsFile)) return entry;
  fs::create_directories(cache);
  const fs::path tmp = cache / (key.str() + ".tmp" + std::to_string(::getpid()));
  const sim::SimResult r = render(tmp / "data", preset, duration_s, seed);
  {
    std::ofstream counts(tmp / kCountsFile);
    counts << r.frames << ' ' << r.images << ' ' << r.imu_samples << '\n';
    if (!counts) throw std::runtime_error("cannot write " + (tmp / kCountsFile).string());
  }
  std::error_code ec;
  fs::rename(tmp, entry, ec);
  if (ec) {
    // Another test renamed its copy first; the two are byte-identical.
    fs::remove_all(tmp);
    if (!fs::exists(entry / kCountsFile)) throw std::runtime_error("cannot create " + entry.string() + ": " + ec.message());
  }
  return entry;
}

}  // namespace

sim::SimResult render_preset(const fs::path& out_dir, sim::Preset preset, double duration_s, uint32_t seed) {
  const char* cache = std::getenv("CRVIOS_TEST_SEQUENCE_CACHE");
  if (cache == nullptr || *cache == '\0') return render(out_dir, preset, duration_s, seed);
  const fs::path entry = cached(cache, preset, duration_s, seed);
  sim::SimResult r;
  std::ifstream counts(entry / kCountsFile);
  if (!(counts >> r.frames >> r.images >> r.imu_samples))
    throw std::runtime_error("malformed " + (entry / kCountsFile).string());
  // A copy: some tests modify their sequence (black frames, shifted stamps).
  fs::remove_all(out_dir);
  fs::create_directories(out_dir.parent_path());
  fs::copy(entry / "data", out_dir, fs::copy_options::recursive);
  return r;
}

}  // namespace crvios::test_support
