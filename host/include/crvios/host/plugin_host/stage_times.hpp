// The host's side of extension crvios.stage_times/1 (stage_times.h): the
// stage list of one estimator, read once, and the times of its last frame.
// Threading: the calls go to the estimator instance, so they follow its
// rule (serialized with every other call on it; the player makes them on
// its estimator thread).
#pragma once

#include <crvios/crvios.h>

#include <cstdint>
#include <string>
#include <vector>

namespace crvios::plugin_host {

class StageTimes {
 public:
  StageTimes() = default;
  /// Looks the extension up on `estimator` (not owned, may be null) and reads
  /// its stage list. A table that breaks the extension's rules (no stage or
  /// more than CRVIOS_MAX_STAGES, a missing function, a stage_info error, an
  /// empty or repeated name) is not used: available() is false and
  /// problem() says why.
  explicit StageTimes(const crvios_estimator* estimator);

  /// The estimator has a usable crvios.stage_times/1.
  bool available() const { return !names_.empty(); }
  /// Why a table the estimator offers is not used; "" when it is, or when
  /// the estimator has none.
  const std::string& problem() const { return problem_; }
  const std::vector<std::string>& names() const { return names_; }
  const std::vector<std::string>& descriptions() const { return descriptions_; }

  /// The times of the last frame the estimator accepted, one per name, if
  /// that frame is at `t_ns`; false (ns cleared) otherwise, before the first
  /// frame, on any error, or without the extension.
  bool frame_times(int64_t t_ns, std::vector<int64_t>& ns) const;

 private:
  const crvios_estimator* estimator_ = nullptr;
  const crvios_stage_times_ext* ext_ = nullptr;
  std::vector<std::string> names_, descriptions_;
  std::string problem_;
};

}  // namespace crvios::plugin_host
