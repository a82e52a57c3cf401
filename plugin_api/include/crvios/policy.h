/*
 * crvios plugin ABI -- the policy interface.
 *
 * A policy decides, at every frame, whether the frame is processed or
 * dropped and which estimator parameters change. The host composes the
 * policies of a profile in order: a frame is dropped if any policy drops it
 * (and never while the estimator reports CRVIOS_TRACKING_INITIALIZING);
 * a dropped frame applies no change; otherwise parameter changes are
 * applied in policy order, each checked against the estimator's declared
 * bounds (a refused change is logged, not applied).
 *
 * Lifecycle: create -> [param_set] -> start -> { add_imu | add_resource |
 *            decide -> frame_done } -> destroy.
 * Threading: as for estimators, the host serializes every call on one
 * instance. decide/frame_done for frame k always come in pairs, in order.
 * Determinism: for the same sequence of calls a policy must make the same
 * decisions (no wall clock, no unseeded randomness).
 */
#ifndef CRVIOS_POLICY_H
#define CRVIOS_POLICY_H

#include <stddef.h>
#include <stdint.h>

#include "params.h"
#include "status.h"
#include "types.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Given to start: what the policy adapts. All pointers are valid only for
 * the duration of the call. */
typedef struct crvios_policy_context {
  uint32_t struct_size;
  uint32_t estimator_param_count;
  crvios_cpu_spec cpu;
  const char* estimator_id;
  const crvios_param_info* estimator_params; /* estimator_param_count entries */
  const double* estimator_values;            /* current values, same order */
  double frame_rate_hz;                      /* nominal camera rate */
} crvios_policy_context;

/* Given to decide, once per incoming frame. Counters are the host's own,
 * shared by all policies. Pointers valid for the duration of the call. */
typedef struct crvios_frame_context {
  uint32_t struct_size;
  uint32_t estimator_status;          /* CRVIOS_TRACKING_* */
  int64_t t_ns;
  uint64_t frame_index;               /* 0-based index among all incoming frames */
  uint32_t frames_since_drop;         /* kappa_f: processed frames since the last drop */
  uint32_t frames_since_param_change; /* kappa_p: processed frames since the last update,
                                         i.e. a frame not dropped on which a policy
                                         requested a change (even to the current value);
                                         that frame counts */
  uint32_t estimator_param_count;
  uint32_t reserved;
  const double* estimator_values;     /* current values, order of the context */
  int64_t last_frame_cpu_ns;          /* CPU time of the last processed frame, -1 if none */
  /* Appended: the real-time fields. An older host does not send them:
   * read them only when struct_size >= CRVIOS_FRAME_CONTEXT_SIZE_V2
   * (crvios_frame_context_has_realtime). Times are on the player's clock:
   * the wall clock, or the virtual clock of a virtual-clock run. */
  uint32_t frames_waiting;            /* frames queued behind this one as the estimator takes it */
  uint32_t queue_capacity;            /* frames that may wait before one is lost; 0 offline
                                         (the reader waits, nothing is lost, no deadline) */
  int64_t last_pose_latency_ns;       /* from the arrival of the last frame with a pose to that
                                         pose's output; -1 if none yet or offline */
  int64_t frame_period_ns;            /* nominal time between frames on the player's clock */
  int64_t last_frame_busy_ns;         /* how long the last processed frame kept the estimator
                                         busy on the player's clock (the wall clock: its
                                         add_frame call); -1 if none or offline */
  /* Appended: read only when struct_size >= CRVIOS_FRAME_CONTEXT_SIZE_V3
   * (crvios_frame_context_has_pose_cpu). */
  int64_t last_frame_pose_cpu_ns;     /* CPU time of the last processed frame before its pose
                                         could be given: its front-end when the estimator gives
                                         the pose before its back-end work (pose_first.h), else
                                         last_frame_cpu_ns; -1 if none */
} crvios_frame_context;

/* The size of crvios_frame_context before the real-time fields were
 * appended, with them, and with the pose CPU time. */
#define CRVIOS_FRAME_CONTEXT_SIZE_V1 ((uint32_t)offsetof(crvios_frame_context, frames_waiting))
#define CRVIOS_FRAME_CONTEXT_SIZE_V2 ((uint32_t)(offsetof(crvios_frame_context, last_frame_busy_ns) + sizeof(int64_t)))
#define CRVIOS_FRAME_CONTEXT_SIZE_V3 ((uint32_t)(offsetof(crvios_frame_context, last_frame_pose_cpu_ns) + sizeof(int64_t)))

/* Whether the context carries the real-time fields. */
static inline int crvios_frame_context_has_realtime(const crvios_frame_context* frame) {
  return frame != NULL && frame->struct_size >= CRVIOS_FRAME_CONTEXT_SIZE_V2;
}

/* Whether the context carries last_frame_pose_cpu_ns. */
static inline int crvios_frame_context_has_pose_cpu(const crvios_frame_context* frame) {
  return frame != NULL && frame->struct_size >= CRVIOS_FRAME_CONTEXT_SIZE_V3;
}

/* A diagnostic value a policy reports for the run log ("chi", "delta"...). */
typedef struct crvios_diagnostic {
  char key[CRVIOS_ID_SIZE];
  double value;
} crvios_diagnostic;

/* Filled by decide. The host provides the buffers and their capacities;
 * the policy sets drop, reason and the counts (never above the
 * capacities; if it needs more it returns CRVIOS_ERR_BUFFER_TOO_SMALL after
 * filling what fits). */
typedef struct crvios_decision {
  uint32_t struct_size;
  uint32_t drop; /* 0 process, 1 drop */
  char reason[CRVIOS_TEXT_SIZE]; /* why, for the log; "" if nothing to say */
  crvios_param_change* changes;
  uint32_t change_capacity;
  uint32_t change_count;
  crvios_diagnostic* diagnostics;
  uint32_t diagnostic_capacity;
  uint32_t diagnostic_count;
} crvios_decision;

/* What finally happened to a frame, after all policies were asked. */
typedef struct crvios_frame_outcome {
  uint32_t struct_size;
  uint32_t processed;       /* 1 processed, 0 dropped (by any policy) */
  int64_t t_ns;
  uint64_t frame_index;
  uint32_t changes_applied; /* parameter changes the host applied this frame */
  uint32_t reserved;
} crvios_frame_outcome;

typedef struct crvios_policy crvios_policy;

struct crvios_policy {
  uint32_t struct_size;
  uint32_t reserved;
  void* plugin_data;

  void (*destroy)(const crvios_policy* self);

  /* The policy's own parameters (thresholds, window lengths ...), with the
   * same contract as an estimator's. */
  uint32_t (*param_count)(const crvios_policy* self);
  int32_t (*param_info)(const crvios_policy* self, uint32_t index, crvios_param_info* out);
  int32_t (*param_get)(const crvios_policy* self, const char* id, double* value);
  int32_t (*param_set)(const crvios_policy* self, const char* id, double value);

  /* Called once, before the estimator starts. The policy may request initial
   * parameter values in *initial (including before-start parameters: this is
   * the only moment they can change); initial->drop is ignored. */
  int32_t (*start)(const crvios_policy* self, const crvios_policy_context* context,
                   crvios_decision* initial);

  /* Inputs, in time order, interleaved as the sensors deliver them. */
  int32_t (*add_imu)(const crvios_policy* self, const crvios_imu_sample* sample);
  int32_t (*add_resource)(const crvios_policy* self, const crvios_resource_sample* sample);

  /* Decides about one incoming frame. */
  int32_t (*decide)(const crvios_policy* self, const crvios_frame_context* frame,
                    crvios_decision* out);

  /* Tells the policy the final outcome of the frame it last decided on. */
  int32_t (*frame_done)(const crvios_policy* self, const crvios_frame_outcome* outcome);

  uint32_t (*last_error)(const crvios_policy* self, char* buffer, uint32_t buffer_size);
  const void* (*get_extension)(const crvios_policy* self, const char* extension_id);
};

/* What a policy is created from. */
typedef struct crvios_policy_config {
  uint32_t struct_size;
  uint32_t reserved;
  const char* config_json; /* the policy's "config" object; "{}" when empty */
} crvios_policy_config;

#ifdef __cplusplus
}
#endif

#endif /* CRVIOS_POLICY_H */
