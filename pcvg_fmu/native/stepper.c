/* stepper.c: the macro steps of pcvg_fmu.fmi.master.Cosimulation.step, in C, for loops of FMI 2 FMUs only.
 *
 * The master plans the loop (stages, connections, what to read and record) in Python, then hands this
 * function the FMUs' own FMI functions (the library fmpy loaded), ctypes arrays of value references and a
 * pool of the values read, and lets it run a block of steps.  It does exactly what Cosimulation.step does,
 * in the same order and with the same doubles (the reference's values for each step are computed by the
 * master beforehand), so a run gives the same rows either way; it only saves the Python interpreter's
 * time between FMI calls.  A call that returns a status above fmi2Warning stops the block and is reported
 * (step, stage, which call, status); the master then raises its CosimError as it would have.
 */
#include <stddef.h>
#include <string.h>

typedef int (*set_real_fn)(void *, const unsigned *, size_t, const double *);
typedef int (*get_real_fn)(void *, const unsigned *, size_t, double *);
typedef int (*get_boolean_fn)(void *, const unsigned *, size_t, int *);
typedef int (*do_step_fn)(void *, double, double, int);

/* One FMU, in the order the master steps them. */
typedef struct {
    void *component;
    set_real_fn set_real;
    get_real_fn get_real;
    get_boolean_fn get_boolean;
    do_step_fn do_step;
    int sampled;              /* outputs recorded after doStep (1) or before it (0) */
    int n_in;                 /* connected inputs, then (ref_target) the reference inputs */
    const unsigned *in_vrs;   /* n_in + n_ref value references */
    const int *in_src;        /* pool index of each connected input's source */
    const double *in_off;     /* offset added on each connection */
    int ref_target;           /* this FMU gets the reference values after its connected inputs */
    int n_real;               /* Reals read each step ... */
    const unsigned *real_vrs;
    int n_bool;               /* ... then Booleans (stored as 0.0 / 1.0) */
    const unsigned *bool_vrs;
    int *bool_buf;            /* n_bool ints */
    int base;                 /* first pool index of this FMU's read values */
    double *in_buf;           /* n_in + n_ref doubles */
    double *staged;           /* n_in doubles (Jacobi order) */
} pcvg_stage;

enum { CALL_SET_REAL = 1, CALL_DO_STEP = 2, CALL_GET_REAL = 3, CALL_GET_BOOLEAN = 4 };

static int read_values(pcvg_stage *s, double *pool, int *call)
{
    int k, st;
    if (s->n_real > 0) {
        st = s->get_real(s->component, s->real_vrs, (size_t)s->n_real, pool + s->base);
        if (st > 1) {
            *call = CALL_GET_REAL;
            return st;
        }
    }
    if (s->n_bool > 0) {
        st = s->get_boolean(s->component, s->bool_vrs, (size_t)s->n_bool, s->bool_buf);
        if (st > 1) {
            *call = CALL_GET_BOOLEAN;
            return st;
        }
        for (k = 0; k < s->n_bool; k++)
            pool[s->base + s->n_real + k] = s->bool_buf[k] ? 1.0 : 0.0;
    }
    return 0;
}

/* Run steps k0 .. k0 + steps - 1 of the loop (t_k = start + k h).  ref: steps x n_ref reference values;
 * rows: steps x (1 + n_ref + n_rec) output rows; pool / snap: the values read and the row snapshot, both of
 * length n_pool (in and out).  Returns the number of steps done; on a failed call also sets *fail_stage,
 * *fail_call and *fail_status (the failed step is the one returned). */
__attribute__((visibility("default")))
long pcvg_run_steps(pcvg_stage *stages, int n_stages, int jacobi, double start, double h, long k0, long steps,
                    const double *ref, int n_ref, double *pool, double *snap, int n_pool, const int *rec_index,
                    int n_rec, double *rows, int *fail_stage, int *fail_call, int *fail_status)
{
    long j;
    int i, k, st, call = 0;
    int width = 1 + n_ref + n_rec;
    for (j = 0; j < steps; j++) {
        double t = start + (double)(k0 + j) * h;
        const double *rv = ref + (size_t)j * (size_t)n_ref;
        double *row = rows + (size_t)j * (size_t)width;
        if (jacobi)
            for (i = 0; i < n_stages; i++)
                for (k = 0; k < stages[i].n_in; k++)
                    stages[i].staged[k] = pool[stages[i].in_src[k]] + stages[i].in_off[k];
        for (i = 0; i < n_stages; i++) {
            pcvg_stage *s = &stages[i];
            int n_set = s->n_in + (s->ref_target ? n_ref : 0);
            for (k = 0; k < s->n_in; k++)
                s->in_buf[k] = jacobi ? s->staged[k] : pool[s->in_src[k]] + s->in_off[k];
            if (s->ref_target)
                for (k = 0; k < n_ref; k++)
                    s->in_buf[s->n_in + k] = rv[k];
            if (n_set > 0) {
                st = s->set_real(s->component, s->in_vrs, (size_t)n_set, s->in_buf);
                if (st > 1) {
                    call = CALL_SET_REAL;
                    goto failed;
                }
            }
            if (!s->sampled) {
                st = read_values(s, pool, &call);
                if (st > 1)
                    goto failed;
                memcpy(snap + s->base, pool + s->base, (size_t)(s->n_real + s->n_bool) * sizeof(double));
            }
            st = s->do_step(s->component, t, h, 1);
            if (st > 1) {
                call = CALL_DO_STEP;
                goto failed;
            }
            st = read_values(s, pool, &call);
            if (st > 1)
                goto failed;
            if (s->sampled)
                memcpy(snap + s->base, pool + s->base, (size_t)(s->n_real + s->n_bool) * sizeof(double));
            continue;
        failed:
            *fail_stage = i;
            *fail_call = call;
            *fail_status = st;
            return j;
        }
        row[0] = t;
        for (k = 0; k < n_ref; k++)
            row[1 + k] = rv[k];
        for (k = 0; k < n_rec; k++)
            row[1 + n_ref + k] = snap[rec_index[k]];
    }
    (void)n_pool;
    return steps;
}
