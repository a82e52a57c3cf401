/*
 * crvios plugin ABI -- extension "crvios.pose_first/1": a frame's pose
 * before its back-end work, for estimators whose front-end alone can place
 * the frame (tracking against the map, then a pose from those matches).
 *
 * The host looks it up with
 *   const crvios_pose_first_ext* ext =
 *       estimator->get_extension(estimator, CRVIOS_EXT_POSE_FIRST);
 * NULL means add_frame always does the whole frame.
 *
 * With the split on, add_frame does the front-end only: it tracks the
 * frame and estimates its pose from the tracked features and the IMU, and
 * get_state then gives that pose. The back-end work (the window solve,
 * marginalization) waits for solve_pending; after it, get_state gives the
 * frame's solved state and get_frame_stats the whole frame's figures. A
 * host that must give a pose on time outputs the front-end's when waiting
 * for the solve would make it late, and otherwise solves first.
 *
 * The split changes when work is done, not what is done: a host that calls
 * solve_pending right after every add_frame runs the computation of the
 * split off, in the same order.
 *
 * Threading and state: calls on the instance like those of estimator.h,
 * under its threading rule (serialized with every other call on the
 * instance). set_split: after create, before start. pending_frames and
 * solve_pending: after start, on the estimator thread.
 */
#ifndef CRVIOS_POSE_FIRST_H
#define CRVIOS_POSE_FIRST_H

#include <stdint.h>

#include "estimator.h"
#include "status.h"

#ifdef __cplusplus
extern "C" {
#endif

#define CRVIOS_EXT_POSE_FIRST "crvios.pose_first/1"

typedef struct crvios_pose_first_ext {
  uint32_t struct_size;
  uint32_t reserved;
  /* on != 0: from start on, add_frame stops after the front-end when the
   * frame has back-end work. CRVIOS_OK; CRVIOS_ERR_BAD_STATE after start. */
  int32_t (*set_split)(const crvios_estimator* self, uint32_t on);
  /* Frames whose back-end work waits: 0 or 1. An add_frame with work
   * waiting does that work first, so a host that skips solve_pending loses
   * nothing but the pose of the solved frame. */
  uint32_t (*pending_frames)(const crvios_estimator* self);
  /* Does the waiting back-end work. CRVIOS_OK; CRVIOS_NOT_READY when none
   * waits; CRVIOS_ERR_BAD_STATE before start; an error as add_frame gives
   * one (last_error says why). */
  int32_t (*solve_pending)(const crvios_estimator* self);
} crvios_pose_first_ext;

#ifdef __cplusplus
}
#endif

#endif /* CRVIOS_POSE_FIRST_H */
