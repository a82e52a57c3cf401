#include "crvios/host/plugin_host/stage_times.hpp"

#include <algorithm>
#include <cstddef>
#include <cstring>

#include "crvios/host/plugin_host/instances.hpp"

namespace crvios::plugin_host {

namespace {

/// A NUL-terminated copy of a fixed-size char array, whatever the plugin wrote.
std::string bounded(const char* text, size_t size) { return std::string(text, strnlen(text, size)); }

}  // namespace

StageTimes::StageTimes(const crvios_estimator* estimator) : estimator_(estimator) {
  if (estimator_ == nullptr || estimator_->get_extension == nullptr) return;
  const auto* ext =
      static_cast<const crvios_stage_times_ext*>(estimator_->get_extension(estimator_, CRVIOS_EXT_STAGE_TIMES));
  if (ext == nullptr) return;
  const size_t needed = offsetof(crvios_stage_times_ext, last_frame) + sizeof ext->last_frame;
  if (ext->struct_size < needed || ext->stage_count == nullptr || ext->stage_info == nullptr ||
      ext->last_frame == nullptr) {
    problem_ = "its table is shorter than the extension's or lacks a function";
    return;
  }
  const uint32_t count = ext->stage_count(estimator_);
  if (count == 0 || count > CRVIOS_MAX_STAGES) {
    problem_ = "stage_count is " + std::to_string(count) + " (expected 1.." + std::to_string(CRVIOS_MAX_STAGES) + ")";
    return;
  }
  std::vector<std::string> names, descriptions;
  for (uint32_t i = 0; i < count; ++i) {
    crvios_stage_info info{};
    info.struct_size = sizeof info;
    const int32_t rc = ext->stage_info(estimator_, i, &info);
    if (rc != CRVIOS_OK) {
      problem_ = "stage_info(" + std::to_string(i) + ") returned " + status_name(rc);
      return;
    }
    std::string name = bounded(info.name, sizeof info.name);
    if (name.empty() || std::find(names.begin(), names.end(), name) != names.end()) {
      problem_ = "stage " + std::to_string(i) + " has an empty or repeated name '" + name + "'";
      return;
    }
    names.push_back(std::move(name));
    descriptions.push_back(bounded(info.description, sizeof info.description));
  }
  ext_ = ext;
  names_ = std::move(names);
  descriptions_ = std::move(descriptions);
}

bool StageTimes::frame_times(int64_t t_ns, std::vector<int64_t>& ns) const {
  ns.clear();
  if (ext_ == nullptr) return false;
  ns.assign(names_.size(), 0);
  int64_t t = 0;
  const int32_t rc = ext_->last_frame(estimator_, &t, ns.data(), static_cast<uint32_t>(ns.size()));
  if (rc != CRVIOS_OK || t != t_ns) {
    ns.clear();
    return false;
  }
  return true;
}

}  // namespace crvios::plugin_host
