/*
 * crvios plugin ABI -- extension "crvios.stage_times/1": the thread-CPU time
 * of each named stage of an estimator (pyramids, tracking, back-end update
 * ...) in the last frame it processed.
 *
 * The host looks it up with
 *   const crvios_stage_times_ext* ext =
 *       estimator->get_extension(estimator, CRVIOS_EXT_STAGE_TIMES);
 * NULL means the estimator does not report stages; the frame statistics
 * (frontend_ns, backend_ns in types.h) are then all there is.
 *
 * Stages:
 *  - a stage is a disjoint part of the work add_frame does for one frame:
 *    stages do not overlap and do not nest, so their sum is at most the
 *    thread CPU time of that add_frame call (what lies in no stage is simply
 *    not attributed). Work done in add_imu is in no stage;
 *  - the list (count, order, names) is fixed when the instance is created
 *    and never changes afterwards, so a host reads it once;
 *  - a name is an id: lower case, dot-separated, prefixed by the part of
 *    the estimator it belongs to, "frontend." or "backend." (e.g.
 *    "frontend.pyramids", "backend.update"), unique within the instance,
 *    shorter than CRVIOS_ID_SIZE; the description is human readable;
 *  - times are thread CPU nanoseconds (CLOCK_THREAD_CPUTIME_ID of the thread
 *    that called add_frame); a stage that did not run in the frame reports 0.
 *
 * Strings leave the plugin as everywhere in this ABI: copied into fixed-size
 * arrays of a caller-provided struct (struct_size set by the caller, the
 * plugin writes at most that many bytes), NUL-terminated, truncated.
 *
 * Threading and state: the functions are calls on the instance like those
 * of estimator.h and follow its threading rule (serialized with every other
 * call on the same instance; the host makes them on the estimator thread,
 * right after add_frame). stage_count and stage_info may be called in any
 * state; last_frame after start.
 */
#ifndef CRVIOS_STAGE_TIMES_H
#define CRVIOS_STAGE_TIMES_H

#include <stdint.h>

#include "estimator.h"
#include "status.h"

#ifdef __cplusplus
extern "C" {
#endif

#define CRVIOS_EXT_STAGE_TIMES "crvios.stage_times/1"

/* Most stages an instance may declare, so that a host can keep the times of
 * one frame in a fixed array. */
#define CRVIOS_MAX_STAGES 32u

typedef struct crvios_stage_info {
  uint32_t struct_size;
  uint32_t reserved;
  char name[CRVIOS_ID_SIZE];          /* e.g. "frontend.pyramids", NUL-terminated */
  char description[CRVIOS_NAME_SIZE]; /* human readable */
} crvios_stage_info;

typedef struct crvios_stage_times_ext {
  uint32_t struct_size;
  uint32_t reserved;

  /* Number of stages, in [1, CRVIOS_MAX_STAGES]. Any state. */
  uint32_t (*stage_count)(const crvios_estimator* self);

  /* Fills *out for index in [0, stage_count); out->struct_size set by the
   * caller. CRVIOS_ERR_UNKNOWN_ID for an index out of range,
   * CRVIOS_ERR_INVALID_ARGUMENT for a NULL out or a zero struct_size. Any
   * state. */
  int32_t (*stage_info)(const crvios_estimator* self, uint32_t index, crvios_stage_info* out);

  /* Times of the last frame add_frame accepted (returned >= 0): *t_ns is its
   * time, stage_ns[k] the thread CPU ns of stage k, for k < min(capacity,
   * stage_count). A frame add_frame refused does not replace them.
   * Returns CRVIOS_OK; CRVIOS_NOT_READY before the first accepted frame
   * (nothing written); CRVIOS_ERR_BUFFER_TOO_SMALL when capacity <
   * stage_count (the first capacity entries and *t_ns are written);
   * CRVIOS_ERR_INVALID_ARGUMENT for a NULL t_ns, or a NULL stage_ns with a
   * non-zero capacity; CRVIOS_ERR_BAD_STATE before start. */
  int32_t (*last_frame)(const crvios_estimator* self, int64_t* t_ns, int64_t* stage_ns, uint32_t capacity);
} crvios_stage_times_ext;

#ifdef __cplusplus
}
#endif

#endif /* CRVIOS_STAGE_TIMES_H */
