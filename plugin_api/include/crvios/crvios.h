/* crvios plugin ABI -- umbrella header. A plugin includes this one file. */
#ifndef CRVIOS_CRVIOS_H
#define CRVIOS_CRVIOS_H

#include "entry.h"
#include "estimator.h"
#include "params.h"
#include "policy.h"
#include "pose_first.h"
#include "stage_times.h"
#include "calibration_estimate.h"
#include "status.h"
#include "types.h"
#include "warm_start.h"

#endif /* CRVIOS_CRVIOS_H */
