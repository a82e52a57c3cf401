/*
 * crvios plugin ABI -- extension "crvios.warm_start/1": a fresh estimator
 * instance starts from a state the host gives it instead of running its
 * initializer, so that a restart (an isolated worker that crashed, a
 * divergence reset) continues the trajectory in the same world frame.
 *
 * The host looks it up with
 *   const crvios_warm_start_ext* ext =
 *       estimator->get_extension(estimator, CRVIOS_EXT_WARM_START);
 * NULL means the estimator has no warm start: the host starts it cold, as
 * any first instance, and the restarted trajectory begins in a world frame
 * of its own.
 *
 * The state (crvios_warm_state), in the conventions of types.h:
 *  - t_ns: the time the state holds at, on the dataset clock;
 *  - T_w_i: the IMU (body) frame i in the world frame w, as p_w_i (position
 *    of i in w, m) and q_w_i (Hamilton, x y z w, unit: |q| within 1e-6 of 1;
 *    R(q_w_i) maps vectors from i to w). w is the frame the host's previous
 *    instance reported poses in, z up against gravity;
 *  - v_w_i: the velocity of i in w, m/s;
 *  - bias_gyro (rad/s), bias_accel (m/s^2): the IMU biases, in i; the
 *    measurement model is gyro_i = omega + bias_gyro, accel_i = f + bias_accel;
 *  - covariance: 15x15, row-major, error order [dtheta (3), dp (3), dv (3),
 *    dbg (3), dba (3)], where the orientation error is a right perturbation
 *    R_w_i = R_hat * Exp(dtheta) (as crvios_state.covariance_pose) and dp,
 *    dv are in w. Valid only with CRVIOS_WARM_START_COVARIANCE_VALID; it
 *    must then be symmetric with a non-negative, finite diagonal. An
 *    estimator may ignore it and use its own initial uncertainty around the
 *    given state (an optimizer without a full prior does so), but it must
 *    then keep the given pose and its yaw as the gauge of its world frame:
 *    it may not re-level or re-origin the state.
 *
 * What the estimator does: it neither runs its initializer nor waits for
 * rest. Its first state is that of the first frame at or after t_ns: the
 * given state, propagated with the IMU samples from t_ns to that frame's
 * time, in the same world frame. Frames before t_ns are processed as before
 * a first estimate (get_state NOT_READY). A mono estimator that needs
 * feature depth may report CRVIOS_TRACKING_INITIALIZING until it has it,
 * but its poses, once reported, are in the given world frame.
 *
 * IMU samples: the host gives the samples from the last one at or before
 * t_ns on, after warm_start (a sample at or before t_ns only gives the rate
 * at t_ns).
 *
 * Threading and state: warm_start is a call on the instance like those of
 * estimator.h and follows its threading rule (serialized with every other
 * call on the same instance). It is allowed once, after start and before
 * the first add_imu and add_frame.
 */
#ifndef CRVIOS_WARM_START_H
#define CRVIOS_WARM_START_H

#include <stdint.h>

#include "estimator.h"
#include "status.h"

#ifdef __cplusplus
extern "C" {
#endif

#define CRVIOS_EXT_WARM_START "crvios.warm_start/1"

/* Flags of crvios_warm_state.flags. */
#define CRVIOS_WARM_START_COVARIANCE_VALID (1u << 0)

/* The pose, velocity and bias fields are crvios_state's, in the same order
 * and units, on purpose: a host copies an output state field by field. */
typedef struct crvios_warm_state {
  uint32_t struct_size;
  uint32_t flags; /* CRVIOS_WARM_START_* */
  int64_t t_ns;
  double p_w_i[3];
  double q_w_i[4]; /* x y z w, unit */
  double v_w_i[3];
  double bias_gyro[3];
  double bias_accel[3];
  double covariance[225]; /* 15x15 row-major, see above */
} crvios_warm_state;

typedef struct crvios_warm_start_ext {
  uint32_t struct_size;
  uint32_t reserved;

  /* Gives the instance its starting state. Returns CRVIOS_OK;
   * CRVIOS_ERR_INVALID_ARGUMENT for a NULL state, a struct_size below the
   * covariance field's end, a non-finite value, a quaternion whose norm is
   * not within 1e-6 of 1, or (with COVARIANCE_VALID) a covariance that is
   * not symmetric or has a negative diagonal entry -- the instance then
   * stays as it was and cold-starts unless a valid call follows;
   * CRVIOS_ERR_BAD_STATE before start, after the first add_imu or
   * add_frame, or after a warm start was accepted. */
  int32_t (*warm_start)(const crvios_estimator* self, const crvios_warm_state* state);
} crvios_warm_start_ext;

#ifdef __cplusplus
}
#endif

#endif /* CRVIOS_WARM_START_H */
