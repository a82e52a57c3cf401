/* Plugins of the crvios_c_examples library (plain C). */
#ifndef CRVIOS_C_EXAMPLES_H
#define CRVIOS_C_EXAMPLES_H

#include <crvios/crvios.h>

const crvios_estimator* c_examples_create_dead_reckoning(const crvios_estimator_config* config, char* error,
                                                         uint32_t error_size);
const crvios_policy* c_examples_create_fixed_decimation(const crvios_policy_config* config, char* error,
                                                        uint32_t error_size);

/* True when json is an empty object ("{}" with optional white space). */
int c_examples_config_is_empty(const char* json);

#endif
