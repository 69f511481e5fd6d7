/* pcvg_model.c: see pcvg_model.h.  Mirrors pcvg_fmu/fmi/slaves/controller.py (ControllerSlave). */
#include "pcvg_model.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const char *const INPUT_NAMES[4] = {"q", "q_ref", "dq_ref", "ddq_ref"};

size_t pcvg_scratch_bytes(void) { return sizeof(pcvg_law); }

size_t pcvg_state_bytes(void) { return sizeof(pcvg_state); }

void pcvg_state_reset(pcvg_state *s)
{
    memset(s, 0, sizeof *s);
    memcpy(s->v.value, pcvg_par_start, sizeof(pcvg_par_start));
    s->v.phase = PCVG_INSTANTIATED;
}

void pcvg_set_start_time(pcvg_state *s, double t0)
{
    s->v.t0 = t0;
    s->v.time = t0;
}

/* The categories of the modelDescription.xml's <LogCategories>. */
static const char *const LOG_CATEGORIES[] = {"logStatusWarning", "logStatusDiscard", "logStatusError",
                                             "logStatusFatal", "logAll"};

int pcvg_check_log_categories(size_t n, const char *const categories[], const char *function, char *msg)
{
    size_t i, k;
    if (n > 0 && categories == NULL) {
        snprintf(msg, PCVG_MSG, "%s: the categories are NULL", function);
        return 1;
    }
    for (i = 0; i < n; i++) {
        int known = 0;
        for (k = 0; k < sizeof LOG_CATEGORIES / sizeof LOG_CATEGORIES[0]; k++)
            known |= categories[i] != NULL && strcmp(categories[i], LOG_CATEGORIES[k]) == 0;
        if (!known) {
            snprintf(msg, PCVG_MSG, "%s: unknown log category \"%s\"", function,
                     categories[i] ? categories[i] : "(null)");
            return 1;
        }
    }
    return 0;
}

int pcvg_index_causality(int index)
{
    if (index < PCVG_NPAR)
        return PCVG_PARAMETER;
    return index < PCVG_NPAR + PCVG_NIN ? PCVG_INPUT : PCVG_OUTPUT;
}

int pcvg_index_is_boolean(int index)
{
    if (index < PCVG_NPAR + PCVG_NIN)
        return 0;
    return pcvg_out_boolean[(index - PCVG_NPAR - PCVG_NIN) / PCVG_N];
}

void pcvg_index_name(int index, char *buf, size_t len)
{
    if (index < 0 || index >= PCVG_NVALUES)
        snprintf(buf, len, "<no variable>");
    else if (index < PCVG_NPAR)
        snprintf(buf, len, "%s", pcvg_par_name[index]);
    else if (index < PCVG_NPAR + PCVG_NIN)
        snprintf(buf, len, "%s[%d]", INPUT_NAMES[(index - PCVG_NPAR) / PCVG_N], (index - PCVG_NPAR) % PCVG_N + 1);
    else
        snprintf(buf, len, "%s[%d]", pcvg_out_name[(index - PCVG_NPAR - PCVG_NIN) / PCVG_N],
                 (index - PCVG_NPAR - PCVG_NIN) % PCVG_N + 1);
}

double pcvg_get(const pcvg_state *s, int index) { return s->v.value[index]; }

int pcvg_set(pcvg_state *s, int index, double value, char *msg)
{
    char name[64];
    int causality = pcvg_index_causality(index);
    if (causality == PCVG_INPUT) {
        s->v.value[index] = value;          /* the hot path: an input, no message to build */
        return PCVG_OK;
    }
    pcvg_index_name(index, name, sizeof name);
    if (causality == PCVG_OUTPUT) {
        snprintf(msg, PCVG_MSG, "%s is an output: only inputs and parameters can be set", name);
        return PCVG_ERROR;
    }
    if (causality == PCVG_PARAMETER && s->v.phase == PCVG_STEPPING) {
        snprintf(msg, PCVG_MSG, "%s is a fixed parameter: set it before exitInitializationMode", name);
        return PCVG_ERROR;
    }
    s->v.value[index] = value;
    return PCVG_OK;
}

/* The range table (pcvg_fmu.core.params.PARAMETER_RANGES), then the core's rules between parameters. */
static int check_parameters(const double *par, char *msg)
{
    char text[40], full[PCVG_MSG - 32];
    int k;
    for (k = 0; k < PCVG_NPAR; k++) {
        double v = par[k];
        int ok = (pcvg_par_lo_open[k] ? v > pcvg_par_lo[k] : v >= pcvg_par_lo[k]) && v <= pcvg_par_hi[k];
        if (!ok) {
            pcvg_repr(v, text, sizeof text);
            snprintf(msg, PCVG_MSG, "invalid parameter: %s = %s: %s", pcvg_par_name[k], text, pcvg_par_rule[k]);
            return PCVG_ERROR;
        }
    }
    if (pcvg_law_check(par, full, sizeof full) != 0) {
        snprintf(msg, PCVG_MSG, "invalid parameter: %s", full);
        return PCVG_ERROR;
    }
    return PCVG_OK;
}

static void publish(pcvg_state *s)
{
    double *out = s->v.value + PCVG_NPAR + PCVG_NIN;
    int o;
    for (o = 0; o < PCVG_NOUT; o++)
        memcpy(out + o * PCVG_N, pcvg_law_signal(&s->law, pcvg_out_signal[o]), PCVG_N * sizeof(double));
}

int pcvg_exit_initialization(pcvg_state *s, char *msg)
{
    if (check_parameters(s->v.value, msg) != PCVG_OK) {
        s->v.failed_init = 1;
        snprintf(s->v.init_error, PCVG_MSG, "%s", msg);
        return PCVG_ERROR;
    }
    pcvg_law_init(&s->law, s->v.value);
    s->v.failed_init = 0;
    s->v.next_tick = 0;
    s->v.time = s->v.t0;
    publish(s);               /* zeros, and the funnel's bounds at t = 0 */
    s->v.phase = PCVG_STEPPING;
    return PCVG_OK;
}

static int outputs_finite(const pcvg_state *s, char *msg, double t)
{
    int o, i;
    char text[40];
    for (o = 0; o < PCVG_NOUT; o++) {
        const double *sig = pcvg_law_signal(&s->law, pcvg_out_signal[o]);
        for (i = 0; i < PCVG_N; i++) {
            if (!isfinite(sig[i])) {
                pcvg_repr(sig[i], text, sizeof text);
                snprintf(msg, PCVG_MSG, "output %s[%d] = %s at t = %g s is not finite: the step is refused and "
                         "the outputs keep their last finite values", pcvg_out_name[o], i + 1, text, t);
                return 0;
            }
        }
    }
    return 1;
}

int pcvg_do_step(pcvg_state *s, void *scratch, double t, double h, char *msg)
{
    pcvg_vars *v = &s->v;
    const double *in = v->value + PCVG_NPAR;
    double ts, end;
    long long tick0;
    int k, i;

    if (!isfinite(t) || !isfinite(h)) {
        snprintf(msg, PCVG_MSG, "doStep(t = %g, h = %g): time and step must be finite", t, h);
        return PCVG_ERROR;
    }
    if (!(h > 0.0 && h <= PCVG_MAX_STEP)) {
        snprintf(msg, PCVG_MSG, "doStep(h = %g s): the step must be > 0 and <= %g s", h, PCVG_MAX_STEP);
        return PCVG_ERROR;
    }
    if (fabs(t - v->time) > PCVG_TIME_TOLERANCE * fmax(1.0, fabs(v->time))) {
        snprintf(msg, PCVG_MSG, "doStep(t = %.12g s): the FMU is at t = %.12g s; a step must start where the last "
                 "one ended (roll back with setFMUstate)", t, v->time);
        return PCVG_ERROR;
    }
    for (k = 0; k < 4; k++) {
        for (i = 0; i < PCVG_N; i++) {
            double x = in[k * PCVG_N + i];
            if (!(isfinite(x) && fabs(x) <= pcvg_input_limit[k])) {
                char text[40];
                pcvg_repr(x, text, sizeof text);
                snprintf(msg, PCVG_MSG, "input %s[%d] = %s at t = %g s: inputs must be finite and |%s| <= %g; "
                         "outputs keep their last values", INPUT_NAMES[k], i + 1, text, t, INPUT_NAMES[k],
                         pcvg_input_limit[k]);
                return PCVG_DISCARD;
            }
        }
    }
    ts = pcvg_law_sample_period(&s->law);
    end = t + h - v->t0 - PCVG_TICK_TOLERANCE * ts;
    if (end / ts - (double)v->next_tick > PCVG_MAX_TICKS) {
        snprintf(msg, PCVG_MSG, "doStep(h = %g s) spans more than %d samples of %g s: use a shorter communication "
                 "step", h, PCVG_MAX_TICKS, ts);
        return PCVG_ERROR;
    }
    tick0 = v->next_tick;
    if ((double)tick0 * ts < end) {
        memcpy(scratch, &s->law, sizeof s->law);
        while ((double)v->next_tick * ts < end) {
            pcvg_law_step(&s->law, (double)v->next_tick * ts, in, in + PCVG_N, in + 2 * PCVG_N, in + 3 * PCVG_N);
            v->next_tick++;
        }
        if (!outputs_finite(s, msg, t)) {
            memcpy(&s->law, scratch, sizeof s->law);
            v->next_tick = tick0;
            return PCVG_DISCARD;
        }
        publish(s);
    }
    v->time = t + h;
    return PCVG_OK;
}

/* ------------------------------------------------------------------ serialized states */
#define SERIAL_MAGIC 0x50435647u   /* "PCVG" */

typedef struct { unsigned magic; unsigned version; size_t bytes; } serial_header;

size_t pcvg_serialized_bytes(void) { return sizeof(serial_header) + pcvg_state_bytes(); }

int pcvg_serialize(const void *state, unsigned char *bytes, size_t size)
{
    serial_header h;
    if (size < pcvg_serialized_bytes())
        return 1;
    h.magic = SERIAL_MAGIC;
    h.version = PCVG_STATE_VERSION;
    h.bytes = pcvg_state_bytes();
    memcpy(bytes, &h, sizeof h);
    memcpy(bytes + sizeof h, state, pcvg_state_bytes());
    return 0;
}

int pcvg_deserialize(const unsigned char *bytes, size_t size, void *state)
{
    serial_header h;
    if (size != pcvg_serialized_bytes())
        return 1;
    memcpy(&h, bytes, sizeof h);
    if (h.magic != SERIAL_MAGIC || h.version != PCVG_STATE_VERSION || h.bytes != pcvg_state_bytes())
        return 2;
    memcpy(state, bytes + sizeof h, pcvg_state_bytes());
    return 0;
}
