/*
 * crvios plugin ABI -- the estimator interface.
 *
 * Lifecycle:  create (library.create_estimator) -> [param_set of any
 *             parameter] -> start -> { add_imu | add_frame | get_state |
 *             get_frame_stats | param_set of online parameters } -> destroy.
 *
 * Threading: an instance is not thread-safe. The host serializes every call
 * on one instance (it may move the instance to its own estimator thread, but
 * never calls two of its functions at once). Different instances may be used
 * from different threads at the same time.
 *
 * Input order: IMU samples and frames are given in non-decreasing time order
 * across both streams (the host merges them); a sample or frame whose time is
 * not after the previous one of the same stream returns
 * CRVIOS_ERR_OUT_OF_ORDER and is ignored.
 *
 * Errors: a function that returns an error leaves the instance usable; the
 * text of the last error is available through last_error.
 */
#ifndef CRVIOS_ESTIMATOR_H
#define CRVIOS_ESTIMATOR_H

#include <stdint.h>

#include "params.h"
#include "status.h"
#include "types.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct crvios_estimator crvios_estimator;

struct crvios_estimator {
  uint32_t struct_size;
  uint32_t reserved;
  void* plugin_data; /* owned by the plugin; the host never touches it */

  /* Frees the instance. self is invalid afterwards. Any state. */
  void (*destroy)(const crvios_estimator* self);

  /* Parameters (see params.h). param_info fills *out for index in
   * [0, param_count); out->struct_size must be set by the caller, the plugin
   * writes at most that many bytes. Any state. */
  uint32_t (*param_count)(const crvios_estimator* self);
  int32_t (*param_info)(const crvios_estimator* self, uint32_t index, crvios_param_info* out);
  int32_t (*param_get)(const crvios_estimator* self, const char* id, double* value);
  int32_t (*param_set)(const crvios_estimator* self, const char* id, double value);

  /* Freezes before-start parameters and prepares processing. Called once;
   * a second call returns CRVIOS_ERR_BAD_STATE. */
  int32_t (*start)(const crvios_estimator* self);

  /* Feeds one IMU sample. After start. NaN/Inf values return
   * CRVIOS_ERR_INVALID_ARGUMENT and are ignored. */
  int32_t (*add_imu)(const crvios_estimator* self, const crvios_imu_sample* sample);

  /* Processes one frame synchronously; the images are borrowed for the
   * duration of the call. After start. Returns CRVIOS_ERR_UNSUPPORTED for an
   * unknown pixel format or a camera count the estimator cannot use, and
   * CRVIOS_ERR_INVALID_ARGUMENT for an image whose size disagrees with the
   * calibration; the frame is then ignored. */
  int32_t (*add_frame)(const crvios_estimator* self, const crvios_frame* frame);

  /* Latest state, at the time of the last processed frame. Returns
   * CRVIOS_NOT_READY (out->flags = 0, out->status = INITIALIZING) before the
   * first estimate. out->struct_size set by the caller. */
  int32_t (*get_state)(const crvios_estimator* self, crvios_state* out);

  /* Statistics of the last processed frame. CRVIOS_NOT_READY before any. */
  int32_t (*get_frame_stats)(const crvios_estimator* self, crvios_frame_stats* out);

  /* Copies the text of the last error (NUL-terminated, truncated to
   * buffer_size) and returns its full length, 0 when there was none. */
  uint32_t (*last_error)(const crvios_estimator* self, char* buffer, uint32_t buffer_size);

  /* Looks up an extension by versioned id ("vendor.name/N"); NULL if the
   * instance does not have it. The returned table lives as long as self. */
  const void* (*get_extension)(const crvios_estimator* self, const char* extension_id);
};

/* What an estimator is created from. */
typedef struct crvios_estimator_config {
  uint32_t struct_size;
  uint32_t reserved;
  /* The "config" object of the estimator's section of the profile, as a JSON
   * text (never NULL; "{}" when empty). Parameters are not in it: the host
   * sets those through param_set before start. */
  const char* config_json;
  const crvios_calibration* calibration;
} crvios_estimator_config;

#ifdef __cplusplus
}
#endif

#endif /* CRVIOS_ESTIMATOR_H */
