/* A parameter table for plain-C plugins: static descriptors, current values,
 * and the set contract of params.h (refused sets leave the value unchanged). */
#ifndef CRVIOS_C_EXAMPLES_C_PARAMS_H
#define CRVIOS_C_EXAMPLES_C_PARAMS_H

#include <crvios/crvios.h>

typedef struct c_params {
  const crvios_param_info* infos; /* count entries, static */
  double* values;                 /* count entries, owned by the instance */
  uint32_t count;
} c_params;

void c_params_init(c_params* p, const crvios_param_info* infos, double* values, uint32_t count);
int32_t c_params_info(const c_params* p, uint32_t index, crvios_param_info* out);
int32_t c_params_get(const c_params* p, const char* id, double* value);
/* Writes a reason into error (error_size bytes) when refusing. */
int32_t c_params_set(c_params* p, const char* id, double value, int started, char* error, uint32_t error_size);
/* Index of id, or -1. */
int c_params_find(const c_params* p, const char* id);

/* NUL-terminated, truncating copy; returns strlen(src). */
uint32_t c_copy_text(char* dst, uint32_t dst_size, const char* src);

#endif
