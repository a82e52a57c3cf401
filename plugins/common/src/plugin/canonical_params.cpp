#include "crvios/common/plugin/canonical_params.hpp"

#include <crvios/params.h>

#include <cstring>
#include <stdexcept>

namespace crvios::common::plugin {

namespace {

struct Vocabulary {
  const char* id;
  const char* name;
  bool integer;
};

// Names as params.h describes the ids; an estimator may say more precisely
// what a value means for it (e.g. "triangulation LM iterations").
constexpr Vocabulary kVocabulary[] = {
    {CRVIOS_PARAM_FRONTEND_MAX_FEATURES, "most features tracked per frame (Phi)", true},
    {CRVIOS_PARAM_FRONTEND_GRID_ROWS, "detection grid rows", true},
    {CRVIOS_PARAM_FRONTEND_GRID_COLS, "detection grid columns", true},
    {CRVIOS_PARAM_FRONTEND_IMAGE_SCALE, "image resolution factor (r)", false},
    {CRVIOS_PARAM_BACKEND_MAX_ITERATIONS, "most solver iterations per frame (Lambda)", true},
    {CRVIOS_PARAM_BACKEND_WINDOW_SIZE, "sliding window size (W)", true},
    {CRVIOS_PARAM_BACKEND_KEYFRAME_WINDOW, "keyframes in the window (W_kf)", true},
    {CRVIOS_PARAM_BACKEND_IMU_WINDOW, "most recent IMU-linked frames (W_t)", true},
    {CRVIOS_PARAM_BACKEND_SOLVE_INTERVAL, "the back-end solves every n-th frame given", true},
};
static_assert(sizeof kVocabulary / sizeof kVocabulary[0] == CRVIOS_CANONICAL_PARAM_COUNT,
              "every canonical id of params.h has an entry");

}  // namespace

sdk::ParamSpec canonical_spec(const char* id, const CanonicalBounds& b) {
  for (const Vocabulary& v : kVocabulary)
    if (id != nullptr && std::strcmp(v.id, id) == 0)
      return {v.id, b.name.empty() ? v.name : b.name, "", b.min_value, b.max_value, b.default_value, v.integer,
              b.online};
  throw std::logic_error(std::string("not a canonical parameter id: ") + (id ? id : "(null)"));
}

}  // namespace crvios::common::plugin
