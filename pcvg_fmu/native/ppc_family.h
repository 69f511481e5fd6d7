/* ppc_family.h: the PPC-VGFESO family (pcvg_fmu/core/controllers/ppc_vgfeso.py): prescribed performance
 * control (eqs. 5, 21, 26) over the variable-gain finite-time extended state observer with the friction model
 * (15) and the tracking differentiator; its law files are ppc_vgfeso.c (the paper's law) and ppc_vgfeso_as.c
 * (the saturation-aware variant, which adds the auxiliary system).  Included through pcvg_law.h.
 */
#ifndef PPC_FAMILY_H
#define PPC_FAMILY_H

#include "pcvg_kernels.h"

/* PPCParams: the per-joint fields in flat_params order, the friction rows, the family's scalars. */
typedef struct {
    double mu0[PCVG_N], mu_inf[PCVG_N], l[PCVG_N];          /* the funnel (5) */
    double rho1[PCVG_N], rho2[PCVG_N];
    double k1[PCVG_N], k2[PCVG_N];                          /* the backstepping gains (21, 26) */
    double omegaT[PCVG_N];                                  /* the observer's bandwidth ramp */
    double b0[PCVG_N];
    double R[PCVG_N];                                       /* the tracking differentiator's speed */
    double omega0[PCVG_N], tL[PCVG_N];
    double torque_limit[PCVG_N];
    double g[PCVG_N][6];                                    /* friction g1..g6 of each joint (zeros: none) */
    double zr_weight;                                       /* weight of the -z r term of (26) */
    double start_mode, start_torque_share, start_time_min;  /* the start-up shift (5b) */
} pcvg_ppc_params;

typedef struct {
    pcvg_base base;
    pcvg_ppc_params p;
    pcvg_eso eso;
    pcvg_td td;
    double sigma0[PCVG_N];      /* PPCVGFESO.start[2]: the start offsets */
    double start_t0;            /* PPCVGFESO.start[0]: the law's first sample time */
    double start_T;             /* PPCVGFESO.start[1]: the start-up time T */
    int start_taken;            /* PPCVGFESO.start is not None */
} pcvg_ppc;

/* PPCVGFESOAS's auxiliary system: its rates (PPCASParams.aux_c1, aux_c2) and state. */
typedef struct {
    double c1[PCVG_N], c2[PCVG_N];
    double chi1[PCVG_N], chi2[PCVG_N];
} pcvg_aux;

/* What the auxiliary system does with joint i after the law's torque (PPCVGFESO._relax): e and mu are the
 * law's (the prediction's under loop_delay), tau the applied torque, u the commanded one. */
typedef void (*pcvg_relax_fn)(pcvg_ppc *m, pcvg_aux *aux, int i, double e, double mu, double tau, double u,
                              int shifted, double sg);

/* The per-joint field names of PPCParams, in flat_params order (PPC_NFIELDS of them), for a law's table. */
#define PPC_NFIELDS 13
#define PPC_FIELD_NAMES "mu0", "mu_inf", "l", "rho1", "rho2", "k1", "k2", "omegaT", "b0", "R", "omega0", "tL", \
                        "torque_limit"

/* Take the flat parameters: the 13 fields, then (aux not NULL) aux_c1 and aux_c2, then the friction rows and
 * the scalars.  Returns the end of what was read. */
const double *pcvg_ppc_take(pcvg_ppc *m, pcvg_aux *aux, const double *par);
/* Number of flat parameters of the family (with_aux: the AS variant's two extra fields). */
int pcvg_ppc_param_count(int with_aux);
/* The rules of PPCParams and ObserverParams that are not ranges, in Python's order (pcvg_law_check). */
int pcvg_ppc_check(const pcvg_ppc *m, char *msg, size_t len);
/* Controller.reset of the family (the AS variant sets its relaxed bounds after it). */
void pcvg_ppc_reset(pcvg_ppc *m);
/* One sample (PPCVGFESO.step, or _step_delayed when loop_delay >= 1); aux and relax NULL for PPC-VGFESO. */
void pcvg_ppc_step(pcvg_ppc *m, pcvg_aux *aux, pcvg_relax_fn relax, double t, const double *q, const double *q_ref,
                   const double *dq_ref, const double *ddq_ref);
/* mu of (5) at time t for joint i, as the first loop of the steps computes it. */
double pcvg_ppc_funnel_mu(const pcvg_ppc *m, int i, double t);

#endif
