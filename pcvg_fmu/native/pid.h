/* pid.h: the PID baseline (pcvg_fmu.core.controllers.pid.PID) with a filtered derivative.  Included through
 * pcvg_law.h by the generated pcvg_config.h. */
#ifndef PID_H
#define PID_H

#include "pcvg_kernels.h"

/* PIDParams: the per-joint fields in flat_params order. */
typedef struct {
    double kp[PCVG_N], ki[PCVG_N], kd[PCVG_N];
    double derivative_filter[PCVG_N];
    double torque_limit[PCVG_N];
} pcvg_pid_params;

typedef struct {
    pcvg_base base;
    pcvg_pid_params p;
    double e_prev[PCVG_N], integral[PCVG_N], de_prev[PCVG_N];
    int started;
} pcvg_law;
#define PCVG_LAW_BASE(m) ((m)->base)

#endif
