/* ppc_vgfeso_as.h: PPC-VGFESO-AS, the saturation-aware variant (pcvg_fmu.core.controllers.ppc_vgfeso.PPCVGFESOAS):
 * the PPC-VGFESO family with an auxiliary system that relaxes the funnel while a torque saturates.  Included
 * through pcvg_law.h by the generated pcvg_config.h. */
#ifndef PPC_VGFESO_AS_H
#define PPC_VGFESO_AS_H

#include "ppc_family.h"

typedef struct {
    pcvg_ppc ppc;
    pcvg_aux aux;
} pcvg_law;
#define PCVG_LAW_BASE(m) ((m)->ppc.base)

#endif
