/*
 * crvios plugin ABI -- extension "crvios.calibration_estimate/1": the
 * calibration an estimator currently holds, for estimators that refine it
 * online (camera-IMU extrinsics, the camera-IMU time offset).
 *
 * The host looks it up with
 *   const crvios_calibration_estimate_ext* ext =
 *       estimator->get_extension(estimator, CRVIOS_EXT_CALIBRATION_ESTIMATE);
 * NULL means the estimator holds the calibration it was given
 * (crvios_estimator_config.calibration) for the whole run.
 *
 * Conventions are those of types.h: T_i_c maps camera points to the IMU
 * frame (row-major 4x4), and t_imu = t_cam + time_offset_ns. A quantity the
 * estimator does not estimate is reported as given (its flag clear).
 *
 * Threading and state: calls on the instance like those of estimator.h,
 * under its threading rule (serialized with every other call on the
 * instance; the host makes them on the estimator thread, right after
 * add_frame). get: after start.
 */
#ifndef CRVIOS_CALIBRATION_ESTIMATE_H
#define CRVIOS_CALIBRATION_ESTIMATE_H

#include <stdint.h>

#include "estimator.h"
#include "status.h"
#include "types.h"

#ifdef __cplusplus
extern "C" {
#endif

#define CRVIOS_EXT_CALIBRATION_ESTIMATE "crvios.calibration_estimate/1"

/* Flags of crvios_calibration_estimate.estimated: what is refined online. */
#define CRVIOS_CALIBRATION_EXTRINSICS 0x1u
#define CRVIOS_CALIBRATION_TIME_OFFSET 0x2u

typedef struct crvios_calibration_estimate {
  uint32_t struct_size;
  uint32_t camera_count;  /* cameras reported in T_i_c, <= CRVIOS_MAX_CAMERAS */
  uint32_t estimated;     /* CRVIOS_CALIBRATION_* flags */
  uint32_t reserved;
  int64_t t_ns;           /* the frame the estimate follows */
  double time_offset_ns;  /* t_imu = t_cam + time_offset_ns */
  double T_i_c[CRVIOS_MAX_CAMERAS][16]; /* camera -> IMU, row-major 4x4 */
} crvios_calibration_estimate;

typedef struct crvios_calibration_estimate_ext {
  uint32_t struct_size;
  uint32_t reserved;
  /* Fills *out (out->struct_size set by the caller; at most that many bytes
   * written). CRVIOS_OK; CRVIOS_NOT_READY before the estimator initialized
   * (nothing written); CRVIOS_ERR_INVALID_ARGUMENT for a NULL out or a zero
   * struct_size; CRVIOS_ERR_BAD_STATE before start. */
  int32_t (*get)(const crvios_estimator* self, crvios_calibration_estimate* out);
} crvios_calibration_estimate_ext;

#ifdef __cplusplus
}
#endif

#endif /* CRVIOS_CALIBRATION_ESTIMATE_H */
