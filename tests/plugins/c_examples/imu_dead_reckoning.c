/* imu_dead_reckoning: an IMU-only strapdown integrator written in plain C.
 * It is NOT a visual-inertial estimator: images are checked and otherwise
 * ignored; it exists to prove that a C author can implement the estimator
 * ABI without the C++ SDK. Its pose drifts quadratically with time.
 *
 * At start it assumes the body is at rest for the first init.rest_samples
 * IMU samples: their mean angular rate is the gyro bias, their mean specific
 * force gives the gravity direction (roll, pitch; yaw is set to 0) and, with
 * integration.gravity, the accelerometer bias along gravity. Then it
 * integrates attitude, velocity and position (midpoint rule) and reports, at
 * every frame, the pose extrapolated to the frame time. */
#define _POSIX_C_SOURCE 200809L

#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "c_examples.h"
#include "c_params.h"

enum { P_REST_SAMPLES, P_GRAVITY, P_DAMPING, P_COUNT };

static const crvios_param_info k_params[P_COUNT] = {
    {sizeof(crvios_param_info), CRVIOS_PARAM_INTEGER, CRVIOS_PARAM_BEFORE_START, 0, "init.rest_samples",
     "IMU samples at rest used for initialization", "samples", 10.0, 4000.0, 200.0},
    {sizeof(crvios_param_info), CRVIOS_PARAM_REAL, CRVIOS_PARAM_BEFORE_START, 0, "integration.gravity",
     "gravity magnitude", "m/s^2", 9.70, 9.90, 9.81},
    {sizeof(crvios_param_info), CRVIOS_PARAM_REAL, CRVIOS_PARAM_ONLINE, 0, "integration.velocity_damping",
     "velocity leak rate limiting drift (0 = pure integration)", "1/s", 0.0, 5.0, 0.0},
};

typedef struct dr_instance {
  crvios_estimator vtable;
  c_params params;
  double values[P_COUNT];
  crvios_calibration calibration;
  int started;
  char error[CRVIOS_TEXT_SIZE];

  int have_imu, have_frame;
  int64_t last_imu_ns, last_frame_ns;

  uint32_t rest_seen;
  double gyro_sum[3], accel_sum[3];
  int initialized;

  double q_w_i[4]; /* x y z w */
  double p_w_i[3], v_w_i[3];
  double bias_gyro[3], bias_accel[3];
  double last_gyro[3], last_accel[3];
  int64_t integration_cpu_ns; /* since the last frame */

  int have_state, have_stats;
  crvios_state state;
  crvios_frame_stats stats;
} dr_instance;

static dr_instance* self_of(const crvios_estimator* self) { return (dr_instance*)self->plugin_data; }

static int32_t fail(dr_instance* d, int32_t status, const char* why) {
  c_copy_text(d->error, sizeof d->error, why);
  return status;
}

static int64_t thread_cpu_ns(void) {
  struct timespec ts;
  if (clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts) != 0) return 0;
  return (int64_t)ts.tv_sec * 1000000000 + ts.tv_nsec;
}

/* ---- quaternion helpers (Hamilton, x y z w) ---- */

static void quat_mul(const double a[4], const double b[4], double out[4]) {
  double r[4];
  r[0] = a[3] * b[0] + a[0] * b[3] + a[1] * b[2] - a[2] * b[1];
  r[1] = a[3] * b[1] - a[0] * b[2] + a[1] * b[3] + a[2] * b[0];
  r[2] = a[3] * b[2] + a[0] * b[1] - a[1] * b[0] + a[2] * b[3];
  r[3] = a[3] * b[3] - a[0] * b[0] - a[1] * b[1] - a[2] * b[2];
  memcpy(out, r, sizeof r);
}

static void quat_normalize(double q[4]) {
  double n = sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  int k;
  if (n < 1e-12) {
    q[0] = q[1] = q[2] = 0.0;
    q[3] = 1.0;
    return;
  }
  for (k = 0; k < 4; ++k) q[k] /= n;
}

/* Exp map of a rotation vector. */
static void quat_exp(const double phi[3], double out[4]) {
  double angle = sqrt(phi[0] * phi[0] + phi[1] * phi[1] + phi[2] * phi[2]);
  /* Below 1e-8 rad sin(a/2)/a is 1/2 to double precision. */
  double s = angle < 1e-8 ? 0.5 : sin(0.5 * angle) / angle;
  out[0] = s * phi[0];
  out[1] = s * phi[1];
  out[2] = s * phi[2];
  out[3] = cos(0.5 * angle);
}

/* v_out = R(q) v */
static void quat_rotate(const double q[4], const double v[3], double out[3]) {
  /* t = 2 q_vec x v; out = v + w t + q_vec x t */
  double t[3], c[3];
  t[0] = 2.0 * (q[1] * v[2] - q[2] * v[1]);
  t[1] = 2.0 * (q[2] * v[0] - q[0] * v[2]);
  t[2] = 2.0 * (q[0] * v[1] - q[1] * v[0]);
  c[0] = q[1] * t[2] - q[2] * t[1];
  c[1] = q[2] * t[0] - q[0] * t[2];
  c[2] = q[0] * t[1] - q[1] * t[0];
  out[0] = v[0] + q[3] * t[0] + c[0];
  out[1] = v[1] + q[3] * t[1] + c[1];
  out[2] = v[2] + q[3] * t[2] + c[2];
}

/* ---- the integrator ---- */

static void finish_initialization(dr_instance* d) {
  const double n = (double)d->rest_seen;
  const double g = d->values[P_GRAVITY];
  double a[3], norm, u[3];
  int k;
  for (k = 0; k < 3; ++k) {
    d->bias_gyro[k] = d->gyro_sum[k] / n;
    a[k] = d->accel_sum[k] / n;
  }
  norm = sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
  for (k = 0; k < 3; ++k) u[k] = a[k] / norm;
  /* At rest the accelerometer reads +g along world up: R_w_i u = e_z. The
   * shortest rotation taking u to e_z is (u x e_z, 1 + u.e_z), normalized. */
  if (u[2] > -1.0 + 1e-9) {
    d->q_w_i[0] = u[1];
    d->q_w_i[1] = -u[0];
    d->q_w_i[2] = 0.0;
    d->q_w_i[3] = 1.0 + u[2];
  } else { /* upside down: half turn about x */
    d->q_w_i[0] = 1.0;
    d->q_w_i[1] = d->q_w_i[2] = d->q_w_i[3] = 0.0;
  }
  quat_normalize(d->q_w_i);
  /* Only the bias component along gravity is observable at rest. */
  for (k = 0; k < 3; ++k) {
    d->bias_accel[k] = (norm - g) * u[k];
    d->p_w_i[k] = 0.0;
    d->v_w_i[k] = 0.0;
  }
  d->initialized = 1;
}

/* Advances (q, p, v) by dt from measurements w0,a0 (start) to w1,a1 (end). */
static void integrate(const dr_instance* d, double q[4], double p[3], double v[3], const double w0[3],
                      const double a0[3], const double w1[3], const double a1[3], double dt) {
  const double g = d->values[P_GRAVITY];
  const double damping = d->values[P_DAMPING];
  double phi[3], dq[4], q1[4], f0[3], f1[3], fw0[3], fw1[3], acc[3];
  int k;
  for (k = 0; k < 3; ++k) {
    phi[k] = (0.5 * (w0[k] + w1[k]) - d->bias_gyro[k]) * dt;
    f0[k] = a0[k] - d->bias_accel[k];
    f1[k] = a1[k] - d->bias_accel[k];
  }
  quat_exp(phi, dq);
  quat_mul(q, dq, q1);
  quat_normalize(q1);
  quat_rotate(q, f0, fw0);
  quat_rotate(q1, f1, fw1);
  for (k = 0; k < 3; ++k) acc[k] = 0.5 * (fw0[k] + fw1[k]);
  acc[2] -= g;
  for (k = 0; k < 3; ++k) {
    p[k] += v[k] * dt + 0.5 * acc[k] * dt * dt;
    v[k] = (v[k] + acc[k] * dt) * exp(-damping * dt);
  }
  memcpy(q, q1, sizeof q1);
}

static int32_t dr_add_imu(const crvios_estimator* self, const crvios_imu_sample* s) {
  dr_instance* d = self_of(self);
  int64_t cpu0;
  int k;
  if (!d->started) return fail(d, CRVIOS_ERR_BAD_STATE, "add_imu before start");
  if (s == NULL) return fail(d, CRVIOS_ERR_INVALID_ARGUMENT, "NULL IMU sample");
  for (k = 0; k < 3; ++k)
    if (!isfinite(s->gyro_i[k]) || !isfinite(s->accel_i[k]))
      return fail(d, CRVIOS_ERR_INVALID_ARGUMENT, "non-finite IMU sample");
  if (d->have_imu && s->t_ns <= d->last_imu_ns) return fail(d, CRVIOS_ERR_OUT_OF_ORDER, "IMU sample out of order");
  cpu0 = thread_cpu_ns();
  if (!d->initialized) {
    for (k = 0; k < 3; ++k) {
      d->gyro_sum[k] += s->gyro_i[k];
      d->accel_sum[k] += s->accel_i[k];
    }
    if (++d->rest_seen >= (uint32_t)d->values[P_REST_SAMPLES]) finish_initialization(d);
  } else {
    const double dt = (double)(s->t_ns - d->last_imu_ns) * 1e-9;
    integrate(d, d->q_w_i, d->p_w_i, d->v_w_i, d->last_gyro, d->last_accel, s->gyro_i, s->accel_i, dt);
  }
  memcpy(d->last_gyro, s->gyro_i, sizeof d->last_gyro);
  memcpy(d->last_accel, s->accel_i, sizeof d->last_accel);
  d->have_imu = 1;
  d->last_imu_ns = s->t_ns;
  d->integration_cpu_ns += thread_cpu_ns() - cpu0;
  return CRVIOS_OK;
}

static int32_t check_frame(dr_instance* d, const crvios_frame* f) {
  uint32_t i;
  if (f == NULL || f->image_count == 0 || f->images == NULL)
    return fail(d, CRVIOS_ERR_INVALID_ARGUMENT, "NULL frame or frame without images");
  for (i = 0; i < f->image_count; ++i) {
    const crvios_image* im = &f->images[i];
    const crvios_camera_calibration* cam;
    if (im->pixel_format != CRVIOS_PIXEL_GRAY8) return fail(d, CRVIOS_ERR_UNSUPPORTED, "unsupported pixel format");
    if (im->data == NULL || im->stride_bytes < im->width) return fail(d, CRVIOS_ERR_INVALID_ARGUMENT, "bad image buffer");
    if (im->camera_index >= d->calibration.camera_count)
      return fail(d, CRVIOS_ERR_INVALID_ARGUMENT, "image of an uncalibrated camera");
    cam = &d->calibration.cameras[im->camera_index];
    if (im->width != cam->width || im->height != cam->height)
      return fail(d, CRVIOS_ERR_INVALID_ARGUMENT, "image size differs from the calibration");
  }
  if (d->have_frame && f->t_ns <= d->last_frame_ns) return fail(d, CRVIOS_ERR_OUT_OF_ORDER, "frame out of order");
  return CRVIOS_OK;
}

static int32_t dr_add_frame(const crvios_estimator* self, const crvios_frame* f) {
  dr_instance* d = self_of(self);
  int32_t status;
  if (!d->started) return fail(d, CRVIOS_ERR_BAD_STATE, "add_frame before start");
  status = check_frame(d, f);
  if (status != CRVIOS_OK) return status;
  d->have_frame = 1;
  d->last_frame_ns = f->t_ns;

  memset(&d->stats, 0, sizeof d->stats);
  d->stats.struct_size = sizeof d->stats;
  d->stats.t_ns = f->t_ns;
  d->stats.features_detected = d->stats.features_tracked = d->stats.features_stereo_matched = -1;
  d->stats.features_used = d->stats.window_states = d->stats.iterations = -1;
  d->stats.frontend_ns = -1;
  d->stats.backend_ns = d->integration_cpu_ns;
  d->integration_cpu_ns = 0;
  d->have_stats = 1;

  if (d->initialized) {
    /* Extrapolate from the last IMU sample to the frame time with its
     * measurement held, so the reported pose belongs to the frame time. */
    crvios_state* st = &d->state;
    double q[4], p[3], v[3];
    const double dt = d->have_imu ? (double)(f->t_ns - d->last_imu_ns) * 1e-9 : 0.0;
    memcpy(q, d->q_w_i, sizeof q);
    memcpy(p, d->p_w_i, sizeof p);
    memcpy(v, d->v_w_i, sizeof v);
    if (dt > 0.0 && dt < 0.1) integrate(d, q, p, v, d->last_gyro, d->last_accel, d->last_gyro, d->last_accel, dt);
    memset(st, 0, sizeof *st);
    st->struct_size = sizeof *st;
    st->flags = CRVIOS_STATE_POSE_VALID | CRVIOS_STATE_VELOCITY_VALID | CRVIOS_STATE_BIASES_VALID;
    /* IMU-only propagation: never a visual update. */
    st->status = CRVIOS_TRACKING_DEGRADED;
    st->t_ns = f->t_ns;
    memcpy(st->p_w_i, p, sizeof p);
    memcpy(st->q_w_i, q, sizeof q);
    memcpy(st->v_w_i, v, sizeof v);
    memcpy(st->bias_gyro, d->bias_gyro, sizeof d->bias_gyro);
    memcpy(st->bias_accel, d->bias_accel, sizeof d->bias_accel);
    d->have_state = 1;
  }
  return CRVIOS_OK;
}

static int32_t dr_get_state(const crvios_estimator* self, crvios_state* out) {
  dr_instance* d = self_of(self);
  crvios_state full;
  if (out == NULL || out->struct_size == 0) return fail(d, CRVIOS_ERR_INVALID_ARGUMENT, "bad state buffer");
  if (d->have_state) {
    full = d->state;
  } else {
    memset(&full, 0, sizeof full);
    full.q_w_i[3] = 1.0;
    full.status = CRVIOS_TRACKING_INITIALIZING;
  }
  full.struct_size = out->struct_size < sizeof full ? out->struct_size : (uint32_t)sizeof full;
  memcpy(out, &full, full.struct_size);
  return d->have_state ? CRVIOS_OK : CRVIOS_NOT_READY;
}

static int32_t dr_get_frame_stats(const crvios_estimator* self, crvios_frame_stats* out) {
  dr_instance* d = self_of(self);
  crvios_frame_stats full;
  if (out == NULL || out->struct_size == 0) return fail(d, CRVIOS_ERR_INVALID_ARGUMENT, "bad stats buffer");
  if (!d->have_stats) return CRVIOS_NOT_READY;
  full = d->stats;
  full.struct_size = out->struct_size < sizeof full ? out->struct_size : (uint32_t)sizeof full;
  memcpy(out, &full, full.struct_size);
  return CRVIOS_OK;
}

static void dr_destroy(const crvios_estimator* self) { free(self_of(self)); }
static uint32_t dr_param_count(const crvios_estimator* self) { return self_of(self)->params.count; }
static int32_t dr_param_info(const crvios_estimator* self, uint32_t index, crvios_param_info* out) {
  return c_params_info(&self_of(self)->params, index, out);
}
static int32_t dr_param_get(const crvios_estimator* self, const char* id, double* value) {
  return c_params_get(&self_of(self)->params, id, value);
}
static int32_t dr_param_set(const crvios_estimator* self, const char* id, double value) {
  dr_instance* d = self_of(self);
  return c_params_set(&d->params, id, value, d->started, d->error, sizeof d->error);
}
static int32_t dr_start(const crvios_estimator* self) {
  dr_instance* d = self_of(self);
  if (d->started) return fail(d, CRVIOS_ERR_BAD_STATE, "start called twice");
  d->started = 1;
  return CRVIOS_OK;
}
static uint32_t dr_last_error(const crvios_estimator* self, char* buffer, uint32_t size) {
  return c_copy_text(buffer, size, self_of(self)->error);
}
static const void* dr_get_extension(const crvios_estimator* self, const char* id) {
  (void)self;
  (void)id;
  return NULL;
}

const crvios_estimator* c_examples_create_dead_reckoning(const crvios_estimator_config* config, char* error,
                                                         uint32_t error_size) {
  dr_instance* d;
  if (config == NULL || config->calibration == NULL || config->config_json == NULL) {
    c_copy_text(error, error_size, "NULL config or calibration");
    return NULL;
  }
  if (!c_examples_config_is_empty(config->config_json)) {
    c_copy_text(error, error_size, "imu_dead_reckoning takes no configuration (config must be {}); "
                                   "its settings are parameters");
    return NULL;
  }
  if (config->calibration->camera_count > CRVIOS_MAX_CAMERAS) {
    c_copy_text(error, error_size, "calibration has more than CRVIOS_MAX_CAMERAS cameras");
    return NULL;
  }
  d = (dr_instance*)calloc(1, sizeof *d);
  if (d == NULL) {
    c_copy_text(error, error_size, "out of memory");
    return NULL;
  }
  c_params_init(&d->params, k_params, d->values, P_COUNT);
  d->calibration = *config->calibration;
  d->q_w_i[3] = 1.0;
  d->vtable.struct_size = sizeof d->vtable;
  d->vtable.plugin_data = d;
  d->vtable.destroy = dr_destroy;
  d->vtable.param_count = dr_param_count;
  d->vtable.param_info = dr_param_info;
  d->vtable.param_get = dr_param_get;
  d->vtable.param_set = dr_param_set;
  d->vtable.start = dr_start;
  d->vtable.add_imu = dr_add_imu;
  d->vtable.add_frame = dr_add_frame;
  d->vtable.get_state = dr_get_state;
  d->vtable.get_frame_stats = dr_get_frame_stats;
  d->vtable.last_error = dr_last_error;
  d->vtable.get_extension = dr_get_extension;
  return &d->vtable;
}
