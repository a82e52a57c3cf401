/*
 * crvios plugin ABI -- parameter descriptors and the canonical parameter
 * vocabulary.
 *
 * Every instance (estimator or policy) describes its parameters. Values are
 * read and written as doubles by string id. Policies address an estimator's
 * parameters only through ids; the canonical ids below are the vocabulary
 * that every policy speaks. An estimator declares those it has (with its own
 * bounds, default and mutability) and may add ids of its own, which should
 * be namespaced ("filter.chi2_scale", "okvis.detection_threshold").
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

/*
 * Canonical parameter ids (the CRVIOS paper's symbols in brackets).
 *
 * Each entry says what the parameter means, its unit and type, and when a
 * policy expects to change it. "Online" means the CRVIOS policies change it
 * while the estimator runs, so an estimator that has the parameter should
 * declare it CRVIOS_PARAM_ONLINE if it can honour that; "before start" means
 * policies set it only at start (region_init), and an estimator may declare
 * it CRVIOS_PARAM_BEFORE_START. The host logs these ids per frame, in this
 * order, whenever the estimator declares them.
 */

/* [Phi] Most features detected and tracked per frame (all cameras of a
 * stereo pair count once). Integer, unitless. Online: delta_thresholds
 * lowers and restores it with the core usage. */
#define CRVIOS_PARAM_FRONTEND_MAX_FEATURES "frontend.max_features"

/* Rows and columns of the feature detection grid (S-MSCKF's uniform
 * distribution of features). Integer, unitless. Before start: region_init
 * sets it from the CPU region. */
#define CRVIOS_PARAM_FRONTEND_GRID_ROWS "frontend.grid_rows"
#define CRVIOS_PARAM_FRONTEND_GRID_COLS "frontend.grid_cols"

/* [r] Resolution factor applied to the images before processing, in (0, 1].
 * Real, unitless. Before start. */
#define CRVIOS_PARAM_FRONTEND_IMAGE_SCALE "frontend.image_scale"

/* [Lambda] Most solver or linearization iterations per frame (Gauss-Newton /
 * Levenberg-Marquardt iterations of the back-end; for a filter, those of its
 * feature triangulation). Integer, unitless. Online for filters and VINS-type
 * optimizers in the paper; before start for OKVIS. */
#define CRVIOS_PARAM_BACKEND_MAX_ITERATIONS "backend.max_iterations"

/* [W] Size of the sliding window: keyframes of a VINS-type optimizer, camera
 * clones of an MSCKF. Integer, states. Before start. */
#define CRVIOS_PARAM_BACKEND_WINDOW_SIZE "backend.window_size"

/* [W_kf, W_t] OKVIS windows: keyframes kept in the optimization, and most
 * recent IMU-linked frames. Integer, states. Before start. */
#define CRVIOS_PARAM_BACKEND_KEYFRAME_WINDOW "backend.keyframe_window"
#define CRVIOS_PARAM_BACKEND_IMU_WINDOW "backend.imu_window"

/* The back-end solves (optimizes its window, or updates its filter) on
 * every n-th frame it is given; the frames between get the newest state
 * propagated by the IMU. A count of frames given, not a rate, so that it
 * composes with frames a policy drops. Integer, >= 1, frames. Online: the
 * deadline policy raises it under load, the cheapest lever of an optimizer
 * (VINS-Mono's back-end runs at half the camera rate on EuRoC). */
#define CRVIOS_PARAM_BACKEND_SOLVE_INTERVAL "backend.solve_interval"

/* The canonical ids in their logging order, for iteration. */
#define CRVIOS_CANONICAL_PARAM_COUNT 9
#define CRVIOS_CANONICAL_PARAM_IDS                                                            \
  {                                                                                           \
    CRVIOS_PARAM_FRONTEND_MAX_FEATURES, CRVIOS_PARAM_FRONTEND_GRID_ROWS,                     \
        CRVIOS_PARAM_FRONTEND_GRID_COLS, CRVIOS_PARAM_FRONTEND_IMAGE_SCALE,                  \
        CRVIOS_PARAM_BACKEND_MAX_ITERATIONS, CRVIOS_PARAM_BACKEND_WINDOW_SIZE,               \
        CRVIOS_PARAM_BACKEND_KEYFRAME_WINDOW, CRVIOS_PARAM_BACKEND_IMU_WINDOW,               \
        CRVIOS_PARAM_BACKEND_SOLVE_INTERVAL                                                   \
  }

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
