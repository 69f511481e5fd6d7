/* ppc_vgfeso.h: the paper's law, PPC-VGFESO (pcvg_fmu.core.controllers.ppc_vgfeso.PPCVGFESO): the family's
 * controller as it is.  Included through pcvg_law.h by the generated pcvg_config.h. */
#ifndef PPC_VGFESO_H
#define PPC_VGFESO_H

#include "ppc_family.h"

typedef pcvg_ppc pcvg_law;
#define PCVG_LAW_BASE(m) ((m)->base)

#endif
