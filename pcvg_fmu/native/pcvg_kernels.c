/* pcvg_kernels.c: the parts of the laws that are not numerical kernels: names, messages, the torques in flight,
 * resets (see pcvg_kernels.h). */
#include "pcvg_law.h"   /* first: it includes the generated configuration, and through it pcvg_kernels.h */

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const char *const SIGNAL_NAMES[PCVG_NSIGNALS] = {
    "tau", "tau_command", "saturated", "x1_hat", "x2_hat", "x3_hat", "e", "e_upper", "e_lower", "z", "r",
    "alpha1", "alpha1_dot", "omega", "inside", "integral", "de", "relaxation", "e_upper_relaxed", "e_lower_relaxed",
    "inside_relaxed", "start_offset"};

PCVG_LAW_API const char *pcvg_signal_name(int signal)
{
    return signal >= 0 && signal < PCVG_NSIGNALS ? SIGNAL_NAMES[signal] : NULL;
}

/* ------------------------------------------------------------------ the contract over the law's own parts */
PCVG_LAW_API const char *pcvg_law_field_name(int field)
{
    return field >= 0 && field < pcvg_law_nfields ? pcvg_law_fields[field] : NULL;
}

PCVG_LAW_API int pcvg_law_check(const double *par, char *msg, size_t len)
{
    pcvg_law m;
    if (msg != NULL && len > 0)
        msg[0] = '\0';
    memset(&m, 0, sizeof m);
    pcvg_law_take(&m, par);
    return pcvg_law_rules(&m, msg, len);
}

PCVG_LAW_API void pcvg_law_init(pcvg_law *m, const double *par)
{
    memset(m, 0, sizeof *m);
    pcvg_law_take(m, par);
    pcvg_law_reset(m);
}

PCVG_LAW_API const double *pcvg_law_signal(const pcvg_law *m, int signal)
{
    return signal >= 0 && signal < PCVG_NSIGNALS ? PCVG_LAW_BASE(m).sig[signal] : NULL;
}

PCVG_LAW_API double pcvg_law_sample_period(const pcvg_law *m) { return PCVG_LAW_BASE(m).sample_period; }

PCVG_LAW_API size_t pcvg_law_bytes(void) { return sizeof(pcvg_law); }

void pcvg_in_flight(pcvg_base *b, const double *tau)
{
    int d = pcvg_delay(b), j;
    for (j = 0; j + 1 < d; j++)
        memcpy(b->pending[j], b->pending[j + 1], sizeof b->pending[j]);
    if (d > 0)
        memcpy(b->pending[d - 1], tau, sizeof b->pending[d - 1]);
}

void pcvg_eso_start(pcvg_eso *o, const pcvg_base *b, const double *q)
{
    int i;
    if (o->started)
        return;
    if (b->observer_start != 0.0)
        for (i = 0; i < PCVG_N; i++)
            o->x1[i] = q[i];
    o->started = 1;
}

void pcvg_base_reset(pcvg_base *b)
{
    memset(b->pending, 0, sizeof b->pending);
    memset(b->sig, 0, sizeof b->sig);
}

/* A double as Python's repr writes it: the shortest digits that read back, fixed notation for decimal
 * exponents -4..15 (with ".0" if integral), otherwise d.ddde+XX. */
void pcvg_repr(double v, char *out, size_t len)
{
    char buf[40], digits[20];
    int p, nd = 0, exp10, neg, k;
    size_t pos = 0;
    const char *s;

    if (len == 0)
        return;
    if (isnan(v)) { snprintf(out, len, "%s", "nan"); return; }
    if (isinf(v)) { snprintf(out, len, "%s", v > 0 ? "inf" : "-inf"); return; }
    if (v == 0.0) { snprintf(out, len, "%s", signbit(v) ? "-0.0" : "0.0"); return; }
    for (p = 1; p <= 17; p++) {
        snprintf(buf, sizeof buf, "%.*e", p - 1, v);
        if (strtod(buf, NULL) == v)
            break;
    }
    /* buf: [-]d[<point>ddd]e<sign>dd..., the point being whatever the locale writes */
    s = buf;
    neg = *s == '-';
    if (neg)
        s++;
    for (; *s && *s != 'e' && *s != 'E'; s++)
        if (*s >= '0' && *s <= '9' && nd < (int)sizeof digits - 1)
            digits[nd++] = *s;
    exp10 = *s ? atoi(s + 1) : 0;
    while (nd > 1 && digits[nd - 1] == '0')
        nd--;
    digits[nd] = '\0';

#define PUT(ch) do { if (pos + 1 < len) out[pos++] = (ch); } while (0)
    if (neg)
        PUT('-');
    if (exp10 >= -4 && exp10 < 16) {
        if (exp10 < 0) {
            PUT('0'); PUT('.');
            for (k = 0; k < -exp10 - 1; k++) PUT('0');
            for (k = 0; k < nd; k++) PUT(digits[k]);
        } else {
            for (k = 0; k <= exp10; k++) PUT(k < nd ? digits[k] : '0');
            PUT('.');
            if (nd > exp10 + 1)
                for (k = exp10 + 1; k < nd; k++) PUT(digits[k]);
            else
                PUT('0');
        }
    } else {
        char ebuf[16];
        PUT(digits[0]);
        if (nd > 1) {
            PUT('.');
            for (k = 1; k < nd; k++) PUT(digits[k]);
        }
        snprintf(ebuf, sizeof ebuf, "e%c%02d", exp10 < 0 ? '-' : '+', exp10 < 0 ? -exp10 : exp10);
        for (k = 0; ebuf[k]; k++) PUT(ebuf[k]);
    }
#undef PUT
    out[pos] = '\0';
}

int pcvg_fail(char *msg, size_t len, const char *name, int i, double v, const char *rule, const char *other,
              double ov, const char *tail)
{
    char vs[40], os[40];
    if (msg == NULL || len == 0)
        return 1;
    pcvg_repr(v, vs, sizeof vs);
    if (other != NULL) {
        pcvg_repr(ov, os, sizeof os);
        snprintf(msg, len, "%s[%d] = %s: %s %s[%d] = %s%s", name, i + 1, vs, rule, other, i + 1, os, tail);
    } else {
        snprintf(msg, len, "%s[%d] = %s: %s", name, i + 1, vs, rule);
    }
    return 1;
}

/* _JointParams._normalise: loop_delay a whole number 0..PCVG_MAX_LOOP_DELAY (the range is the range table's). */
int pcvg_check_loop_delay(double d, char *msg, size_t len)
{
    char vs[40];
    if (d == floor(d) && d >= 0.0 && d <= (double)PCVG_MAX_LOOP_DELAY)
        return 0;
    pcvg_repr(d, vs, sizeof vs);
    if (msg != NULL && len > 0)
        snprintf(msg, len, "loop_delay = %s: must be a whole number of communication steps, 0 to %d", vs,
                 PCVG_MAX_LOOP_DELAY);
    return 1;
}

int pcvg_check_observer_start(double start, char *msg, size_t len)
{
    char vs[40];
    if (start == 0.0 || start == 1.0)
        return 0;
    pcvg_repr(start, vs, sizeof vs);
    if (msg != NULL && len > 0)
        snprintf(msg, len, "observer_start = %s: must be 0 ('zero': x1_hat(0) = 0, the paper's start) or 1 "
                 "('measured': x1_hat(0) = q(0))", vs);
    return 1;
}

int pcvg_check_observer(const double *b0, const double *omegaT, const double *omega0, char *msg, size_t len)
{
    int i;
    for (i = 0; i < PCVG_N; i++)
        if (!(b0[i] != 0))
            return pcvg_fail(msg, len, "b0", i, b0[i], "must be nonzero (it divides the control law)", NULL, 0.0, "");
    for (i = 0; i < PCVG_N; i++) {
        if (omegaT[i] < omega0[i])
            return pcvg_fail(msg, len, "omegaT", i, omegaT[i], "must be >=", "omega0", omega0[i], "");
        if (omegaT[i] <= 0)
            return pcvg_fail(msg, len, "omegaT", i, omegaT[i], "must be > 0", NULL, 0.0, "");
    }
    return 0;
}
