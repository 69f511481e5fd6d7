/* ppc_vgfeso_as.c: PPC-VGFESO-AS over the framework (pcvg_law.h): the PPC-VGFESO family (ppc_family.c) with the
 * auxiliary system of PPCVGFESOAS, written here. */
#include "pcvg_law.h"

#include <string.h>

const char *const pcvg_law_fields[] = {PPC_FIELD_NAMES, "aux_c1", "aux_c2"};
const int pcvg_law_nfields = PPC_NFIELDS + 2;

PCVG_LAW_API int pcvg_law_param_count(void) { return pcvg_ppc_param_count(1); }

void pcvg_law_take(pcvg_law *m, const double *par) { pcvg_ppc_take(&m->ppc, &m->aux, par); }

int pcvg_law_rules(const pcvg_law *m, char *msg, size_t len) { return pcvg_ppc_check(&m->ppc, msg, len); }

PCVG_LAW_API void pcvg_law_reset(pcvg_law *m)
{
    double (*sig)[PCVG_N] = m->ppc.base.sig;
    pcvg_ppc_reset(&m->ppc);
    memset(m->aux.chi1, 0, sizeof m->aux.chi1);
    memset(m->aux.chi2, 0, sizeof m->aux.chi2);
    memcpy(sig[PCVG_SIG_E_UPPER_RELAXED], sig[PCVG_SIG_E_UPPER], sizeof sig[PCVG_SIG_E_UPPER]);
    memcpy(sig[PCVG_SIG_E_LOWER_RELAXED], sig[PCVG_SIG_E_LOWER], sizeof sig[PCVG_SIG_E_LOWER]);
}

/* PPCVGFESOAS._relax: the signals of joint i, then the auxiliary system over one sample; e and mu are the law's
 * (the prediction's under loop_delay). */
static void relax(pcvg_ppc *m, pcvg_aux *aux, int i, double e, double mu, double tau, double u, int shifted,
                  double sg)
{
    double (*sig)[PCVG_N] = m->base.sig;
    double ts = m->base.sample_period;
    double rho1 = m->p.rho1[i], rho2 = m->p.rho2[i], b0 = m->p.b0[i];
    double c1 = aux->c1[i], c2 = aux->c2[i];
    double x1 = aux->chi1[i], x2 = aux->chi2[i], lam = e / mu;
    sig[PCVG_SIG_INSIDE_RELAXED][i] = sig[PCVG_SIG_INSIDE][i];
    sig[PCVG_SIG_INSIDE][i] = ((-rho1 < lam) && (lam < rho2)) ? 1.0 : 0.0;
    sig[PCVG_SIG_RELAXATION][i] = x1;
    if (!shifted) {
        sig[PCVG_SIG_E_UPPER_RELAXED][i] = (rho2 * mu) + x1;
        sig[PCVG_SIG_E_LOWER_RELAXED][i] = ((-rho1) * mu) + x1;
    } else {
        sig[PCVG_SIG_E_UPPER_RELAXED][i] = ((rho2 * mu) + sg) + x1;
        sig[PCVG_SIG_E_LOWER_RELAXED][i] = (((-rho1) * mu) + sg) + x1;
    }
    aux->chi1[i] = x1 + (ts * (((-c1) * x1) + x2));
    aux->chi2[i] = x2 + (ts * (((-c2) * x2) + (b0 * (tau - u))));
}

PCVG_LAW_API void pcvg_law_step(pcvg_law *m, double t, const double *q, const double *q_ref, const double *dq_ref,
                                const double *ddq_ref)
{
    pcvg_ppc_step(&m->ppc, &m->aux, relax, t, q, q_ref, dq_ref, ddq_ref);
}
