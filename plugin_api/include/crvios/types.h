/*
 * crvios plugin ABI -- sensor data, state and resource types shared by both
 * plugin kinds.
 *
 * Conventions (all structs):
 *  - every struct begins with uint32_t struct_size, set by whoever fills the
 *    struct to sizeof() as it knows it; a reader uses only the fields that lie
 *    inside struct_size and treats missing trailing fields as absent;
 *  - time is int64_t nanoseconds on the dataset clock (EuRoC: Unix epoch);
 *  - quaternions are Hamilton, stored x, y, z, w;
 *  - frames are named in field names: p_w_i is the position of the IMU frame i
 *    in the world frame w; T_i_c maps points from camera frame c to IMU frame i
 *    (p_i = T_i_c * p_c); 4x4 matrices are row-major doubles;
 *  - enums are stored in uint32_t.
 */
#ifndef CRVIOS_TYPES_H
#define CRVIOS_TYPES_H

#include <stdint.h>

#include "status.h"

#ifdef __cplusplus
extern "C" {
#endif

/* One IMU sample in the IMU frame i. */
typedef struct crvios_imu_sample {
  uint32_t struct_size;
  uint32_t reserved; /* 0 */
  int64_t t_ns;
  double gyro_i[3];  /* angular rate of i w.r.t. inertial space, in i, rad/s */
  double accel_i[3]; /* specific force in i, m/s^2 (reads +g upward at rest) */
} crvios_imu_sample;

/* Pixel formats (crvios_image.pixel_format). */
#define CRVIOS_PIXEL_GRAY8 1u

/* An image borrowed for the duration of the call that receives it: the
 * callee must copy whatever it keeps. Row r starts at data + r * stride_bytes. */
typedef struct crvios_image {
  uint32_t struct_size;
  uint32_t width;
  uint32_t height;
  uint32_t stride_bytes;
  uint32_t pixel_format; /* CRVIOS_PIXEL_* */
  uint32_t camera_index; /* index into crvios_calibration.cameras */
  const uint8_t* data;
} crvios_image;

/* A synchronized set of images (mono: 1, stereo: 2; index 0 is the left/
 * reference camera). Borrowed for the duration of the call. */
typedef struct crvios_frame {
  uint32_t struct_size;
  uint32_t image_count;
  int64_t t_ns;
  const crvios_image* images; /* image_count entries */
} crvios_frame;

/* Camera projection and distortion models. */
#define CRVIOS_CAMERA_PINHOLE 1u
#define CRVIOS_DISTORTION_NONE 0u
#define CRVIOS_DISTORTION_RADTAN 1u      /* k1 k2 p1 p2 [k3] (OpenCV order) */
#define CRVIOS_DISTORTION_EQUIDISTANT 2u /* k1 k2 k3 k4 (Kannala-Brandt) */

typedef struct crvios_camera_calibration {
  uint32_t struct_size;
  uint32_t camera_model;      /* CRVIOS_CAMERA_* */
  uint32_t distortion_model;  /* CRVIOS_DISTORTION_* */
  uint32_t width;
  uint32_t height;
  uint32_t distortion_count;  /* used entries of distortion[] */
  double intrinsics[4];       /* fx fy cx cy, pixels */
  double distortion[8];
  double T_i_c[16];           /* camera -> IMU, row-major 4x4 */
  double rate_hz;
  double time_offset_ns;      /* t_imu = t_cam + time_offset_ns */
} crvios_camera_calibration;

typedef struct crvios_imu_calibration {
  uint32_t struct_size;
  uint32_t reserved;
  double rate_hz;
  double gyro_noise_density;   /* rad/s/sqrt(Hz) */
  double gyro_random_walk;     /* rad/s^2/sqrt(Hz) */
  double accel_noise_density;  /* m/s^2/sqrt(Hz) */
  double accel_random_walk;    /* m/s^3/sqrt(Hz) */
  double gravity_magnitude;    /* m/s^2 */
} crvios_imu_calibration;

#define CRVIOS_MAX_CAMERAS 4u

typedef struct crvios_calibration {
  uint32_t struct_size;
  uint32_t camera_count; /* <= CRVIOS_MAX_CAMERAS */
  crvios_camera_calibration cameras[CRVIOS_MAX_CAMERAS];
  crvios_imu_calibration imu;
} crvios_calibration;

/* Flags of crvios_state.flags. */
#define CRVIOS_STATE_POSE_VALID (1u << 0)
#define CRVIOS_STATE_VELOCITY_VALID (1u << 1)
#define CRVIOS_STATE_BIASES_VALID (1u << 2)
#define CRVIOS_STATE_COVARIANCE_VALID (1u << 3)
#define CRVIOS_STATE_NAV_COVARIANCE_VALID (1u << 4) /* covariance_nav below */

/* Tracking status of crvios_state.status. */
#define CRVIOS_TRACKING_INITIALIZING 0u /* the host never drops a frame in this status */
#define CRVIOS_TRACKING_OK 1u
#define CRVIOS_TRACKING_DEGRADED 2u /* e.g. IMU-only propagation, no visual update */
#define CRVIOS_TRACKING_LOST 3u

/* Latest estimate of the IMU (body) frame i in the world frame w. */
typedef struct crvios_state {
  uint32_t struct_size;
  uint32_t flags;  /* CRVIOS_STATE_* */
  uint32_t status; /* CRVIOS_TRACKING_* */
  uint32_t reserved;
  int64_t t_ns;
  double p_w_i[3];
  double q_w_i[4]; /* x y z w, unit */
  double v_w_i[3];
  double bias_gyro[3];
  double bias_accel[3];
  /* 6x6 pose covariance, row-major, order [dtheta (3), dp (3)], where the
   * orientation error is a right perturbation R_w_i = R_hat * Exp(dtheta) and
   * dp is in w. Valid only with CRVIOS_STATE_COVARIANCE_VALID. */
  double covariance_pose[36];
  /* Appended (a reader checks struct_size): the 15x15 covariance of the
   * whole navigation state, row-major, order [dtheta (3), dp (3), dv (3),
   * dbg (3), dba (3)], dtheta and dp as above, dv in w, the biases in i;
   * what a host hands a restarted instance (warm_start.h). Valid only with
   * CRVIOS_STATE_NAV_COVARIANCE_VALID; a filter has it, an optimizer that
   * computes no marginal covariance leaves the flag clear. */
  double covariance_nav[225];
} crvios_state;

/* Per-frame statistics an estimator reports after each processed frame.
 * Fields an estimator does not have are set to -1 (counts) or -1 (times). */
typedef struct crvios_frame_stats {
  uint32_t struct_size;
  uint32_t reserved;
  int64_t t_ns;
  int32_t features_detected;
  int32_t features_tracked;
  int32_t features_stereo_matched;
  int32_t features_used;      /* in the update / optimization */
  int32_t window_states;      /* clones / keyframes in the window */
  int32_t iterations;         /* solver or triangulation iterations used */
  int64_t frontend_ns;        /* thread CPU time of the front-end */
  int64_t backend_ns;         /* thread CPU time of the back-end */
} crvios_frame_stats;

/* CPU specification (measured or emulated). */
typedef struct crvios_cpu_spec {
  uint32_t struct_size;
  uint32_t cores;      /* mu */
  double freq_max_ghz; /* nu_max */
  double freq_min_ghz; /* nu_min */
} crvios_cpu_spec;

/* One resource sample (the paper's chi, sampled at ~1 Hz). */
typedef struct crvios_resource_sample {
  uint32_t struct_size;
  uint32_t core_index;          /* the core the estimator is pinned to */
  int64_t t_ns;                 /* dataset clock */
  double core_usage_percent;    /* chi, 0..100, of that core */
  double process_usage_percent; /* the process's own CPU time / wall time, 0..100*cores */
} crvios_resource_sample;

#ifdef __cplusplus
}
#endif

#endif /* CRVIOS_TYPES_H */
