/*
 * crvios plugin ABI -- parameter descriptors.
 *
 * Every instance (estimator or policy) describes its parameters. Values are
 * read and written as doubles by string id. Policies address an estimator's
 * parameters only through these ids; the canonical vocabulary is:
 *
 *   frontend.max_features   (Phi)  most features detected/tracked per frame
 *   frontend.grid_rows, frontend.grid_cols  detection grid
 *   frontend.image_scale    (r)    resolution factor applied before processing
 *   backend.max_iterations  (Lambda) solver / linearization iterations
 *   backend.window_size     (W)    sliding window (VINS), camera clones (MSCKF)
 *   backend.keyframe_window, backend.imu_window  (W_kf, W_t) OKVIS windows
 *
 * Contract of a set: an unknown id returns CRVIOS_ERR_UNKNOWN_ID; a NaN, a
 * value outside [min_value, max_value] or a non-integer value for an integer
 * parameter returns CRVIOS_ERR_OUT_OF_RANGE; a parameter whose mutability is
 * CRVIOS_PARAM_BEFORE_START set after start returns CRVIOS_ERR_BAD_STATE. In
 * every refused case the stored value is left unchanged.
 */
#ifndef CRVIOS_PARAMS_H
#define CRVIOS_PARAMS_H

#include <stdint.h>

#include "status.h"

#ifdef __cplusplus
extern "C" {
#endif

#define CRVIOS_PARAM_REAL 0u
#define CRVIOS_PARAM_INTEGER 1u

/* When a parameter may change. */
#define CRVIOS_PARAM_BEFORE_START 0u /* only between create and start */
#define CRVIOS_PARAM_ONLINE 1u       /* any time; takes effect at the next frame */

typedef struct crvios_param_info {
  uint32_t struct_size;
  uint32_t type;       /* CRVIOS_PARAM_REAL / CRVIOS_PARAM_INTEGER */
  uint32_t mutability; /* CRVIOS_PARAM_BEFORE_START / CRVIOS_PARAM_ONLINE */
  uint32_t reserved;
  char id[CRVIOS_ID_SIZE];     /* e.g. "frontend.max_features", NUL-terminated */
  char name[CRVIOS_NAME_SIZE]; /* human readable */
  char unit[CRVIOS_UNIT_SIZE]; /* "" when unitless */
  double min_value;
  double max_value;
  double default_value; /* min_value <= default_value <= max_value, all finite */
} crvios_param_info;

/* A parameter change requested by a policy. */
typedef struct crvios_param_change {
  char id[CRVIOS_ID_SIZE];
  double value;
} crvios_param_change;

#ifdef __cplusplus
}
#endif

#endif /* CRVIOS_PARAMS_H */
