/* ppc_vgfeso.c: PPC-VGFESO over the framework (pcvg_law.h): the PPC-VGFESO family without the auxiliary
 * system (ppc_family.c does the work). */
#include "pcvg_law.h"

const char *const pcvg_law_fields[] = {PPC_FIELD_NAMES};
const int pcvg_law_nfields = PPC_NFIELDS;

PCVG_LAW_API int pcvg_law_param_count(void) { return pcvg_ppc_param_count(0); }

void pcvg_law_take(pcvg_law *m, const double *par) { pcvg_ppc_take(m, NULL, par); }

int pcvg_law_rules(const pcvg_law *m, char *msg, size_t len) { return pcvg_ppc_check(m, msg, len); }

PCVG_LAW_API void pcvg_law_reset(pcvg_law *m) { pcvg_ppc_reset(m); }

PCVG_LAW_API void pcvg_law_step(pcvg_law *m, double t, const double *q, const double *q_ref, const double *dq_ref,
                                const double *ddq_ref)
{
    pcvg_ppc_step(m, NULL, NULL, t, q, q_ref, dq_ref, ddq_ref);
}
