/* ppc_vgfeso.c: PPC-VGFESO over the framework (pcvg_law.h): the PPC-VGFESO family without the auxiliary
 * system (ppc_family.c does the work). */
#include "pcvg_law.h"

#include <string.h>

PCVG_LAW_API int pcvg_law_param_count(void) { return pcvg_ppc_param_count(0); }

PCVG_LAW_API const char *pcvg_law_field_name(int field)
{
    return field >= 0 && field < PPC_NFIELDS ? pcvg_ppc_field_names[field] : NULL;
}

PCVG_LAW_API int pcvg_law_check(const double *par, char *msg, size_t len)
{
    pcvg_law m;
    if (msg != NULL && len > 0)
        msg[0] = '\0';
    memset(&m, 0, sizeof m);
    pcvg_ppc_take(&m, NULL, par);
    return pcvg_ppc_check(&m, msg, len);
}

PCVG_LAW_API void pcvg_law_init(pcvg_law *m, const double *par)
{
    memset(m, 0, sizeof *m);
    pcvg_ppc_take(m, NULL, par);
    pcvg_law_reset(m);
}

PCVG_LAW_API void pcvg_law_reset(pcvg_law *m) { pcvg_ppc_reset(m); }

PCVG_LAW_API void pcvg_law_step(pcvg_law *m, double t, const double *q, const double *q_ref, const double *dq_ref,
                                const double *ddq_ref)
{
    pcvg_ppc_step(m, NULL, NULL, t, q, q_ref, dq_ref, ddq_ref);
}

PCVG_LAW_API const double *pcvg_law_signal(const pcvg_law *m, int signal)
{
    return signal >= 0 && signal < PCVG_NSIGNALS ? m->base.sig[signal] : NULL;
}

PCVG_LAW_API double pcvg_law_sample_period(const pcvg_law *m) { return m->base.sample_period; }

PCVG_LAW_API size_t pcvg_law_bytes(void) { return sizeof(pcvg_law); }
