// The plugin conformance suite (modelled on clap-validator and pluginval).
//
// Every check runs in a forked child process that loads the library itself,
// under a timeout, so that a plugin that crashes is reported as Crash and one
// that hangs as Timeout, and the suite goes on. The parent process never
// loads the plugin library: it only reads its ELF symbol table.
//
// Checks (M mandatory, O optional; an optional check that fails is
// reported, but does not fail the suite):
//   library.exports            M  only crvios_entry in .dynsym; extra strong
//                                 symbols fail, leaked weak/unique C++
//                                 symbols (template instantiations) warn
//   library.load               M  RTLD_NOW|RTLD_LOCAL load, negotiation, table, init
//   library.negotiation        M  offers [99,99] and [0,0] are refused with
//                                 abi_spoken set and library NULL
//   library.descriptors        M  non-empty id/name/version, id charset
//                                 [a-z0-9_.-], unique ids, known kinds
//   library.cycles             M  20 x (load, init, create+destroy each plugin, deinit, unload)
// per plugin:
//   create.refusals            M  "", unknown id, id+"X", id+" ", " "+id,
//                                 upper case, wrong kind: all refused
//   create.null_id             O  NULL id refused without crashing
//   params.descriptors         M  finite, min<=default<=max, unique ids,
//                                 id charset, integer bounds for integer params
//   params.defaults            M  get returns the default after creation
//   params.refusals            M  above max, below min, NaN, +-Inf,
//                                 fractional for integer, unknown id, id
//                                 with trailing garbage: refused with the
//                                 documented status, value unchanged
//   params.before_start        M  before-start params refused after start
//                                 (BAD_STATE), online ones accepted
//   params.online_streaming    M  random in-range sets of online params
//                                 (seeded) while data streams
// estimators:
//   estimator.lifecycle        M  data before start, start twice -> BAD_STATE;
//                                 NOT_READY before any estimate
//   estimator.replay           M  3 s synthetic stereo + IMU stream: all
//                                 accepted, outputs finite, |q|-1 < 1e-6,
//                                 state times = frame times, monotonic
//   estimator.produces_state   O  a state is produced at all on that stream
//   estimator.bad_input.*      M  imu_out_of_order, frame_out_of_order,
//                                 wrong_image_size, unknown_pixel_format,
//                                 nan_imu, null_pointers: documented error
//                                 status, no crash, usable afterwards
// policies:
//   policy.lifecycle           M  calls before start, start twice, NULLs
//   policy.determinism         M  two fresh instances, same inputs: same
//                                 decisions byte for byte
//   policy.requested_params    M  only declared estimator parameters, within
//                                 bounds, integer where integer, before-start
//                                 ones only at start (two fake estimators)
//   policy.bad_inputs          M  NaN IMU / resource sample refused
//   policy.initializing_drop   O  no drop asked while the estimator initializes
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "crvios/host/conformance/report.hpp"

namespace crvios::conformance {

struct Options {
  double timeout_s = 20.0;  ///< per check
  uint64_t seed = 1;        ///< random parameter sets, synthetic noise
  int cycles = 20;          ///< library.cycles
};

/// Runs every check on one library file. Only plugins whose id is in
/// `only_ids` are tested (all when empty); library checks always run.
LibraryReport run_library(const std::string& path, const std::vector<std::string>& only_ids, const Options& options);

/// Resolves a command-line target: a .so file (every plugin of it), a
/// directory (every .so file in it), or a plugin id (that plugin, found on
/// the registry's search path plus `extra_dirs`; resolved in a child process
/// so that this process never loads it). Throws InputError when nothing
/// matches.
struct Target {
  std::string path;
  std::vector<std::string> only_ids;
};
std::vector<Target> resolve_targets(const std::string& plugin, const std::vector<std::string>& extra_dirs,
                                    const Options& options);
/// Every *.so on the plugin search path (plus extra_dirs), without loading any.
std::vector<Target> all_targets(const std::vector<std::string>& extra_dirs);

Report run(const std::vector<Target>& targets, const Options& options);

}  // namespace crvios::conformance
