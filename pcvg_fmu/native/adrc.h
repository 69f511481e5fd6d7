/* adrc.h: the ADRC baseline (pcvg_fmu.core.controllers.adrc.ADRC): a PD law with acceleration feedforward over
 * the same extended state observer, without friction model or differentiator.  Included through pcvg_law.h by
 * the generated pcvg_config.h. */
#ifndef ADRC_H
#define ADRC_H

#include "pcvg_kernels.h"

/* ADRCParams: the per-joint fields in flat_params order. */
typedef struct {
    double kp[PCVG_N], kv[PCVG_N];
    double b0[PCVG_N];
    double omegaT[PCVG_N], omega0[PCVG_N], tL[PCVG_N];
    double torque_limit[PCVG_N];
} pcvg_adrc_params;

typedef struct {
    pcvg_base base;
    pcvg_adrc_params p;
    pcvg_eso eso;
} pcvg_law;
#define PCVG_LAW_BASE(m) ((m)->base)

#endif
