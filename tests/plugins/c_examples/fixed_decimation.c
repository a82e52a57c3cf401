/* fixed_decimation: a policy in plain C that drops every N-th frame
 * (frame_index + 1 divisible by N), with N an online parameter. Deterministic
 * by construction; it never asks for estimator parameter changes and never
 * asks to drop a frame while the estimator initializes. A test of the policy
 * ABI, not one of the paper's policies. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "c_examples.h"
#include "c_params.h"

enum { P_EVERY_N, P_COUNT };

static const crvios_param_info k_params[P_COUNT] = {
    {sizeof(crvios_param_info), CRVIOS_PARAM_INTEGER, CRVIOS_PARAM_ONLINE, 0, "decimation.every_n",
     "drop every N-th frame", "frames", 2.0, 100.0, 5.0},
};

typedef struct fd_instance {
  crvios_policy vtable;
  c_params params;
  double values[P_COUNT];
  int started;
  int decided; /* a decide awaits its frame_done */
  uint64_t last_index;
  uint64_t processed, dropped;
  char error[CRVIOS_TEXT_SIZE];
} fd_instance;

static fd_instance* self_of(const crvios_policy* self) { return (fd_instance*)self->plugin_data; }

static int32_t fail(fd_instance* p, int32_t status, const char* why) {
  c_copy_text(p->error, sizeof p->error, why);
  return status;
}

static void clear_decision(crvios_decision* d) {
  d->drop = 0;
  d->reason[0] = '\0';
  d->change_count = 0;
  d->diagnostic_count = 0;
}

static int32_t fd_start(const crvios_policy* self, const crvios_policy_context* context, crvios_decision* initial) {
  fd_instance* p = self_of(self);
  if (p->started) return fail(p, CRVIOS_ERR_BAD_STATE, "start called twice");
  if (context == NULL || initial == NULL) return fail(p, CRVIOS_ERR_INVALID_ARGUMENT, "NULL context or decision");
  clear_decision(initial);
  p->started = 1;
  return CRVIOS_OK;
}

static int32_t fd_add_imu(const crvios_policy* self, const crvios_imu_sample* s) {
  fd_instance* p = self_of(self);
  int k;
  if (!p->started) return fail(p, CRVIOS_ERR_BAD_STATE, "add_imu before start");
  if (s == NULL) return fail(p, CRVIOS_ERR_INVALID_ARGUMENT, "NULL IMU sample");
  for (k = 0; k < 3; ++k)
    if (!isfinite(s->gyro_i[k]) || !isfinite(s->accel_i[k]))
      return fail(p, CRVIOS_ERR_INVALID_ARGUMENT, "non-finite IMU sample");
  return CRVIOS_OK; /* the decimation does not depend on motion */
}

static int32_t fd_add_resource(const crvios_policy* self, const crvios_resource_sample* s) {
  fd_instance* p = self_of(self);
  if (!p->started) return fail(p, CRVIOS_ERR_BAD_STATE, "add_resource before start");
  if (s == NULL || !isfinite(s->core_usage_percent) || !isfinite(s->process_usage_percent))
    return fail(p, CRVIOS_ERR_INVALID_ARGUMENT, "NULL or non-finite resource sample");
  return CRVIOS_OK;
}

static int32_t fd_decide(const crvios_policy* self, const crvios_frame_context* frame, crvios_decision* out) {
  fd_instance* p = self_of(self);
  const uint64_t n = (uint64_t)p->values[P_EVERY_N];
  if (!p->started) return fail(p, CRVIOS_ERR_BAD_STATE, "decide before start");
  if (frame == NULL || out == NULL) return fail(p, CRVIOS_ERR_INVALID_ARGUMENT, "NULL frame context or decision");
  if (p->decided) return fail(p, CRVIOS_ERR_BAD_STATE, "decide again before frame_done");
  clear_decision(out);
  if (frame->estimator_status != CRVIOS_TRACKING_INITIALIZING && (frame->frame_index + 1) % n == 0) {
    out->drop = 1;
    snprintf(out->reason, sizeof out->reason, "fixed decimation: frame %llu is a multiple of %llu",
             (unsigned long long)(frame->frame_index + 1), (unsigned long long)n);
  }
  if (out->diagnostics != NULL && out->diagnostic_capacity > 0) {
    c_copy_text(out->diagnostics[0].key, sizeof out->diagnostics[0].key, "decimation.every_n");
    out->diagnostics[0].value = (double)n;
    out->diagnostic_count = 1;
  }
  p->decided = 1;
  p->last_index = frame->frame_index;
  return CRVIOS_OK;
}

static int32_t fd_frame_done(const crvios_policy* self, const crvios_frame_outcome* outcome) {
  fd_instance* p = self_of(self);
  if (!p->started) return fail(p, CRVIOS_ERR_BAD_STATE, "frame_done before start");
  if (outcome == NULL) return fail(p, CRVIOS_ERR_INVALID_ARGUMENT, "NULL outcome");
  if (!p->decided || outcome->frame_index != p->last_index)
    return fail(p, CRVIOS_ERR_BAD_STATE, "frame_done without a matching decide");
  p->decided = 0;
  if (outcome->processed)
    ++p->processed;
  else
    ++p->dropped;
  return CRVIOS_OK;
}

static void fd_destroy(const crvios_policy* self) { free(self_of(self)); }
static uint32_t fd_param_count(const crvios_policy* self) { return self_of(self)->params.count; }
static int32_t fd_param_info(const crvios_policy* self, uint32_t index, crvios_param_info* out) {
  return c_params_info(&self_of(self)->params, index, out);
}
static int32_t fd_param_get(const crvios_policy* self, const char* id, double* value) {
  return c_params_get(&self_of(self)->params, id, value);
}
static int32_t fd_param_set(const crvios_policy* self, const char* id, double value) {
  fd_instance* p = self_of(self);
  return c_params_set(&p->params, id, value, p->started, p->error, sizeof p->error);
}
static uint32_t fd_last_error(const crvios_policy* self, char* buffer, uint32_t size) {
  return c_copy_text(buffer, size, self_of(self)->error);
}
static const void* fd_get_extension(const crvios_policy* self, const char* id) {
  (void)self;
  (void)id;
  return NULL;
}

const crvios_policy* c_examples_create_fixed_decimation(const crvios_policy_config* config, char* error,
                                                        uint32_t error_size) {
  fd_instance* p;
  if (config == NULL || config->config_json == NULL) {
    c_copy_text(error, error_size, "NULL config");
    return NULL;
  }
  if (!c_examples_config_is_empty(config->config_json)) {
    c_copy_text(error, error_size, "fixed_decimation takes no configuration (config must be {}); "
                                   "set decimation.every_n as a parameter");
    return NULL;
  }
  p = (fd_instance*)calloc(1, sizeof *p);
  if (p == NULL) {
    c_copy_text(error, error_size, "out of memory");
    return NULL;
  }
  c_params_init(&p->params, k_params, p->values, P_COUNT);
  p->vtable.struct_size = sizeof p->vtable;
  p->vtable.plugin_data = p;
  p->vtable.destroy = fd_destroy;
  p->vtable.param_count = fd_param_count;
  p->vtable.param_info = fd_param_info;
  p->vtable.param_get = fd_param_get;
  p->vtable.param_set = fd_param_set;
  p->vtable.start = fd_start;
  p->vtable.add_imu = fd_add_imu;
  p->vtable.add_resource = fd_add_resource;
  p->vtable.decide = fd_decide;
  p->vtable.frame_done = fd_frame_done;
  p->vtable.last_error = fd_last_error;
  p->vtable.get_extension = fd_get_extension;
  return &p->vtable;
}
