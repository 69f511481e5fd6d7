/* native_host.c: a small FMI 2.0 co-simulation master in C99, with no Python, for the native FMUs.
 *
 * It dlopens the binaries of a controller FMU and (for the closed loop) a plant FMU that the caller has
 * extracted, and reads everything else (paths, GUIDs, value references, parameters) from a small text file
 * that tests/native/test_native_hosts.py and pcvg_fmu/fmi/native_host.py (for pcvg_fmu/benchmarks/) generate from the model descriptions:
 *
 *     controller_so  /path/binaries/linux64/PcvgPpcVgfeso2_fmi2.so     (string keys: the rest of the line)
 *     controller_guid {....}
 *     controller_resources file:///path/resources
 *     plant_so / plant_guid / plant_resources                             (mode loop only)
 *     n 2                  joints
 *     h 0.001              communication step (s)
 *     steps 10000          macro steps (loop, soak), doSteps (time), cycles (cycles)
 *     c_q 11 12            controller value references: inputs q, q_ref, dq_ref, ddq_ref, output tau
 *     c_qref 13 14 / c_dqref 15 16 / c_ddqref 17 18 / c_tau 19 20
 *     p_q 42 43 / p_tau 38 39                      plant: output q, input tau
 *     c_param VR VALUE / p_param VR VALUE          set in initialization mode (repeatable)
 *     ref_decay 0.05 / ref_omega 3.141592653589793 the paper's reference (PaperTwoLinkReference)
 *     fixed q.. q_ref.. dq_ref.. ddq_ref..         4n fixed controller inputs (time, cycles)
 *     out /path/rows.bin                           loop: rows as doubles (t, q[1..n], tau[1..n]);
 *                                                  without it the rows are printed to stdout (%.17g)
 *     verbose 1                                    print every FMU log message (default: warnings and up)
 *
 * Modes (argv[1]); each ends by printing one JSON line (starting with '{') on stdout:
 *   loop CFG    the closed loop, Gauss-Seidel like pcvg_fmu.fmi.master.Cosimulation: at t = k h, set the
 *               controller's q (the plant's output) and the reference at t, doStep the controller, read
 *               tau, set the plant's tau, read the plant's q (the row's q at t), doStep the plant, read q.
 *               The summary says whether a libpython was mapped into the process (/proc/self/maps) while
 *               both FMUs were loaded.
 *   time CFG    the controller alone with fixed inputs: microseconds per doStep, then per
 *               setReal(4n inputs) + doStep + getReal(n torques) (the FMI call floor on an empty FMU).
 *   soak CFG    `steps` controller steps on a moving reference: every status OK and every torque finite;
 *               VmRSS (/proc/self/status) after a warm-up and at the end.
 *   cycles CFG  `steps` instantiate / setup / initialise / 10 doSteps / terminate / free cycles of the
 *               controller entry (which may be any FMU, a plant too); VmRSS after a warm-up and at the end.
 * The exit status is 0 on success, 1 on an FMU error (the FMU's messages are on stderr), 2 on bad usage.
 */
#define _POSIX_C_SOURCE 200809L

#include <dlfcn.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "fmi2FunctionTypes.h"

#define MAXN 16
#define MAXPAR 512
#define LINE 4096

typedef struct {
    char so[LINE], guid[LINE], resources[LINE];
    void *dl;
    fmi2InstantiateTYPE *instantiate;
    fmi2FreeInstanceTYPE *freeInstance;
    fmi2SetupExperimentTYPE *setupExperiment;
    fmi2EnterInitializationModeTYPE *enterInit;
    fmi2ExitInitializationModeTYPE *exitInit;
    fmi2TerminateTYPE *terminate;
    fmi2SetRealTYPE *setReal;
    fmi2GetRealTYPE *getReal;
    fmi2DoStepTYPE *doStep;
    fmi2Component c;
    const char *name;
    unsigned par_vr[MAXPAR];
    double par_value[MAXPAR];
    int npar;
} fmu;

typedef struct {
    fmu ctrl, plant;
    int n;
    double h;
    long steps;
    unsigned c_in[4 * MAXN], c_tau[MAXN], p_q[MAXN], p_tau[MAXN];
    int have_c_in[4], have_c_tau, have_p_q, have_p_tau;
    double decay, omega;
    double fixed[4 * MAXN];
    int have_fixed;
    char out[LINE];
    int verbose;
} config;

static int verbose;

static void logger(fmi2ComponentEnvironment env, fmi2String instance, fmi2Status status, fmi2String category,
                   fmi2String message, ...)
{
    va_list ap;
    (void)env;
    if (status < fmi2Warning && !verbose)
        return;
    fprintf(stderr, "[%s] %s (status %d): ", instance ? instance : "?", category ? category : "", (int)status);
    va_start(ap, message);
    vfprintf(stderr, message, ap);
    va_end(ap);
    fputc('\n', stderr);
}

static const fmi2CallbackFunctions callbacks = {logger, calloc, free, NULL, NULL};

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* VmRSS of this process in KiB (-1 if /proc is not there). */
static long rss_kib(void)
{
    char line[256];
    long kib = -1;
    FILE *f = fopen("/proc/self/status", "r");
    if (!f)
        return -1;
    while (fgets(line, sizeof line, f))
        if (strncmp(line, "VmRSS:", 6) == 0) {
            kib = strtol(line + 6, NULL, 10);
            break;
        }
    fclose(f);
    return kib;
}

/* 1 if a libpython is mapped into this process (/proc/self/maps), 0 if not, -1 if /proc is not there. */
static int libpython_mapped(void)
{
    char line[1024];
    int found = 0;
    FILE *f = fopen("/proc/self/maps", "r");
    if (!f)
        return -1;
    while (!found && fgets(line, sizeof line, f))
        found = strstr(line, "libpython") != NULL;
    fclose(f);
    return found;
}

static void die(const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    fprintf(stderr, "native_host: ");
    vfprintf(stderr, fmt, ap);
    va_end(ap);
    fputc('\n', stderr);
    exit(2);
}

/* ------------------------------------------------------------------ configuration */
static void rest_of_line(char *dst, const char *src)
{
    size_t len;
    while (*src == ' ' || *src == '\t')
        src++;
    snprintf(dst, LINE, "%s", src);
    len = strlen(dst);
    while (len && (dst[len - 1] == '\n' || dst[len - 1] == '\r' || dst[len - 1] == ' '))
        dst[--len] = '\0';
}

static int read_uints(char *text, unsigned *dst, int max)
{
    int k = 0;
    char *tok = strtok(text, " \t\r\n");
    while (tok && k < max) {
        dst[k++] = (unsigned)strtoul(tok, NULL, 10);
        tok = strtok(NULL, " \t\r\n");
    }
    return k;
}

static void read_config(const char *path, config *cfg)
{
    char line[LINE], key[64];
    FILE *f = fopen(path, "r");
    static const char *in_keys[4] = {"c_q", "c_qref", "c_dqref", "c_ddqref"};
    memset(cfg, 0, sizeof *cfg);
    cfg->h = 1e-3;
    cfg->steps = 10000;
    cfg->decay = 0.05;
    cfg->omega = 3.141592653589793;
    cfg->ctrl.name = "controller";
    cfg->plant.name = "plant";
    if (!f)
        die("cannot read %s", path);
    while (fgets(line, sizeof line, f)) {
        char *rest;
        int k, used = 0;
        if (line[0] == '#' || sscanf(line, "%63s%n", key, &used) != 1)
            continue;
        rest = line + used;
        if (!strcmp(key, "controller_so")) rest_of_line(cfg->ctrl.so, rest);
        else if (!strcmp(key, "controller_guid")) rest_of_line(cfg->ctrl.guid, rest);
        else if (!strcmp(key, "controller_resources")) rest_of_line(cfg->ctrl.resources, rest);
        else if (!strcmp(key, "plant_so")) rest_of_line(cfg->plant.so, rest);
        else if (!strcmp(key, "plant_guid")) rest_of_line(cfg->plant.guid, rest);
        else if (!strcmp(key, "plant_resources")) rest_of_line(cfg->plant.resources, rest);
        else if (!strcmp(key, "out")) rest_of_line(cfg->out, rest);
        else if (!strcmp(key, "n")) cfg->n = atoi(rest);
        else if (!strcmp(key, "h")) cfg->h = strtod(rest, NULL);
        else if (!strcmp(key, "steps")) cfg->steps = atol(rest);
        else if (!strcmp(key, "ref_decay")) cfg->decay = strtod(rest, NULL);
        else if (!strcmp(key, "ref_omega")) cfg->omega = strtod(rest, NULL);
        else if (!strcmp(key, "verbose")) cfg->verbose = atoi(rest);
        else if (!strcmp(key, "c_tau")) cfg->have_c_tau = read_uints(rest, cfg->c_tau, MAXN);
        else if (!strcmp(key, "p_q")) cfg->have_p_q = read_uints(rest, cfg->p_q, MAXN);
        else if (!strcmp(key, "p_tau")) cfg->have_p_tau = read_uints(rest, cfg->p_tau, MAXN);
        else if (!strcmp(key, "c_param") || !strcmp(key, "p_param")) {
            fmu *m = key[0] == 'c' ? &cfg->ctrl : &cfg->plant;
            char *end;
            if (m->npar >= MAXPAR)
                die("too many parameters");
            m->par_vr[m->npar] = (unsigned)strtoul(rest, &end, 10);
            m->par_value[m->npar] = strtod(end, NULL);   /* shortest repr from Python: read back exactly */
            m->npar++;
        } else if (!strcmp(key, "fixed")) {
            char *tok = strtok(rest, " \t\r\n");
            for (k = 0; tok && k < 4 * MAXN; k++, tok = strtok(NULL, " \t\r\n"))
                cfg->fixed[k] = strtod(tok, NULL);
            cfg->have_fixed = k;
        } else {
            for (k = 0; k < 4; k++)
                if (!strcmp(key, in_keys[k])) {
                    cfg->have_c_in[k] = read_uints(rest, cfg->c_in + k * MAXN, MAXN);
                    break;
                }
            if (k == 4)
                die("%s: unknown key '%s'", path, key);
        }
    }
    fclose(f);
    if (cfg->n < 1 || cfg->n > MAXN)
        die("n = %d: must be 1..%d", cfg->n, MAXN);
    if (!(cfg->h > 0.0) || cfg->steps < 1)
        die("h and steps must be > 0");
    verbose = cfg->verbose;
}

/* The value references as contiguous arrays: c_in[0..4n) = q, q_ref, dq_ref, ddq_ref. */
static void pack_inputs(const config *cfg, unsigned *vr)
{
    int k, i;
    for (k = 0; k < 4; k++) {
        if (cfg->have_c_in[k] != cfg->n)
            die("controller input list %d has %d value references, expected n = %d", k, cfg->have_c_in[k], cfg->n);
        for (i = 0; i < cfg->n; i++)
            vr[k * cfg->n + i] = cfg->c_in[k * MAXN + i];
    }
}

/* ------------------------------------------------------------------ FMUs */
static void *sym(fmu *m, const char *name)
{
    void *p = dlsym(m->dl, name);
    if (!p)
        die("%s: %s has no %s", m->name, m->so, name);
    return p;
}

static void load(fmu *m)
{
    if (!m->so[0] || !m->guid[0])
        die("%s: give %s_so and %s_guid", m->name, m->name, m->name);
    m->dl = dlopen(m->so, RTLD_NOW | RTLD_LOCAL);
    if (!m->dl)
        die("%s: dlopen: %s", m->name, dlerror());
    /* dlsym returns an object pointer: copy its bits into the function pointer (POSIX guarantees they fit) */
#define LOAD(field, name)                                                                                   \
    do {                                                                                                    \
        void *p_ = sym(m, name);                                                                            \
        memcpy(&m->field, &p_, sizeof p_);                                                                  \
    } while (0)
    LOAD(instantiate, "fmi2Instantiate");
    LOAD(freeInstance, "fmi2FreeInstance");
    LOAD(setupExperiment, "fmi2SetupExperiment");
    LOAD(enterInit, "fmi2EnterInitializationMode");
    LOAD(exitInit, "fmi2ExitInitializationMode");
    LOAD(terminate, "fmi2Terminate");
    LOAD(setReal, "fmi2SetReal");
    LOAD(getReal, "fmi2GetReal");
    LOAD(doStep, "fmi2DoStep");
#undef LOAD
}

static void check(const fmu *m, fmi2Status status, const char *call, double t)
{
    if (status > fmi2Warning) {
        fprintf(stderr, "native_host: %s: %s returned %d at t = %.17g s\n", m->name, call, (int)status, t);
        exit(1);
    }
}

/* Instantiate, setupExperiment(start 0), initialization mode with the parameters. */
static void start(fmu *m)
{
    m->c = m->instantiate(m->name, fmi2CoSimulation, m->guid, m->resources[0] ? m->resources : NULL, &callbacks,
                          fmi2False, fmi2False);
    if (!m->c) {
        fprintf(stderr, "native_host: %s: fmi2Instantiate returned NULL\n", m->name);
        exit(1);
    }
    check(m, m->setupExperiment(m->c, fmi2False, 0.0, 0.0, fmi2False, 0.0), "fmi2SetupExperiment", 0.0);
    check(m, m->enterInit(m->c), "fmi2EnterInitializationMode", 0.0);
    if (m->npar)
        check(m, m->setReal(m->c, m->par_vr, (size_t)m->npar, m->par_value), "fmi2SetReal", 0.0);
    check(m, m->exitInit(m->c), "fmi2ExitInitializationMode", 0.0);
}

static void stop(fmu *m)
{
    check(m, m->terminate(m->c), "fmi2Terminate", NAN);
    m->freeInstance(m->c);
    m->c = NULL;
}

/* pcvg_fmu.references.trajectories.PaperTwoLinkReference.evaluate, operation for operation. */
static void paper_reference(double a, double w, double t, int n, double *q, double *dq, double *ddq)
{
    double ex = exp(-a * t);
    double s = sin(w * t), c = cos(w * t);
    double env = 1.0 - ex, denv = a * ex, ddenv = -a * a * ex;
    double qv = env * s;
    double dqv = denv * s + env * w * c;
    double ddqv = ddenv * s + 2.0 * denv * w * c - env * w * w * s;
    int i;
    for (i = 0; i < n; i++) {
        q[i] = qv;
        dq[i] = dqv;
        ddq[i] = ddqv;
    }
}

static void print_rows(const config *cfg, const double *rows, long steps)
{
    int width = 1 + 2 * cfg->n, j;
    long k;
    if (cfg->out[0]) {
        FILE *f = fopen(cfg->out, "wb");
        if (!f || fwrite(rows, sizeof(double), (size_t)(steps * width), f) != (size_t)(steps * width))
            die("cannot write %s", cfg->out);
        fclose(f);
        return;
    }
    for (k = 0; k < steps; k++) {
        for (j = 0; j < width; j++)
            printf(j ? " %.17g" : "%.17g", rows[k * width + j]);
        putchar('\n');
    }
}

/* ------------------------------------------------------------------ modes */
static int mode_loop(config *cfg)
{
    int n = cfg->n, width = 1 + 2 * n, i;
    unsigned c_in[4 * MAXN];
    double in[4 * MAXN], q[MAXN], q_row[MAXN], tau[MAXN], tau_in[MAXN];
    double *rows, t0, t_init, t_loop, t = 0.0;
    long k;
    int mapped;
    if (cfg->have_c_tau != n || cfg->have_p_q != n || cfg->have_p_tau != n)
        die("loop: give n value references in c_tau, p_q and p_tau");
    pack_inputs(cfg, c_in);
    rows = (double *)malloc(sizeof(double) * (size_t)(cfg->steps * width));
    if (!rows)
        die("out of memory");
    t0 = now();
    load(&cfg->ctrl);
    load(&cfg->plant);
    start(&cfg->ctrl);
    start(&cfg->plant);
    check(&cfg->plant, cfg->plant.getReal(cfg->plant.c, cfg->p_q, (size_t)n, q), "fmi2GetReal", 0.0);
    t_init = now();
    for (k = 0; k < cfg->steps; k++) {
        t = 0.0 + (double)k * cfg->h;               /* the master's start_time + k * h */
        for (i = 0; i < n; i++)
            in[i] = q[i] + 0.0;                     /* the master adds the connection's offset (0.0) */
        paper_reference(cfg->decay, cfg->omega, t, n, in + n, in + 2 * n, in + 3 * n);
        check(&cfg->ctrl, cfg->ctrl.setReal(cfg->ctrl.c, c_in, (size_t)(4 * n), in), "fmi2SetReal", t);
        check(&cfg->ctrl, cfg->ctrl.doStep(cfg->ctrl.c, t, cfg->h, fmi2True), "fmi2DoStep", t);
        check(&cfg->ctrl, cfg->ctrl.getReal(cfg->ctrl.c, cfg->c_tau, (size_t)n, tau), "fmi2GetReal", t);
        for (i = 0; i < n; i++)
            tau_in[i] = tau[i] + 0.0;
        check(&cfg->plant, cfg->plant.setReal(cfg->plant.c, cfg->p_tau, (size_t)n, tau_in), "fmi2SetReal", t);
        check(&cfg->plant, cfg->plant.getReal(cfg->plant.c, cfg->p_q, (size_t)n, q_row), "fmi2GetReal", t);
        check(&cfg->plant, cfg->plant.doStep(cfg->plant.c, t, cfg->h, fmi2True), "fmi2DoStep", t);
        check(&cfg->plant, cfg->plant.getReal(cfg->plant.c, cfg->p_q, (size_t)n, q), "fmi2GetReal", t);
        rows[k * width] = t;
        memcpy(rows + k * width + 1, q_row, sizeof(double) * (size_t)n);
        memcpy(rows + k * width + 1 + n, tau, sizeof(double) * (size_t)n);
    }
    t_loop = now();
    mapped = libpython_mapped();        /* both FMUs loaded and run: did either bring Python in? */
    stop(&cfg->ctrl);
    stop(&cfg->plant);
    print_rows(cfg, rows, cfg->steps);
    printf("{\"mode\": \"loop\", \"steps\": %ld, \"n\": %d, \"init_s\": %.6g, \"loop_s\": %.6g, "
           "\"us_per_step\": %.6g, \"rss_kib\": %ld, \"libpython_mapped\": %d}\n", cfg->steps, n, t_init - t0,
           t_loop - t_init, 1e6 * (t_loop - t_init) / (double)cfg->steps, rss_kib(), mapped);
    free(rows);
    return 0;
}

static void fixed_inputs(const config *cfg, double *in)
{
    int k;
    for (k = 0; k < 4 * cfg->n; k++)
        in[k] = k < cfg->have_fixed ? cfg->fixed[k] : 0.0;
}

static int compare_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static int mode_time(config *cfg)
{
    enum { BLOCKS = 5 };
    int n = cfg->n, b;
    unsigned c_in[4 * MAXN];
    double in[4 * MAXN], tau[MAXN], step_us[BLOCKS], call_us[BLOCKS], t = 0.0, t0;
    long k, per = cfg->steps / BLOCKS, tick = 0;
    fmu *m = &cfg->ctrl;
    if (per < 1)
        die("time: steps must be >= %d", BLOCKS);
    if (cfg->have_c_tau != n)
        die("time: give n value references in c_tau");
    pack_inputs(cfg, c_in);
    fixed_inputs(cfg, in);
    load(m);
    start(m);
    check(m, m->setReal(m->c, c_in, (size_t)(4 * n), in), "fmi2SetReal", 0.0);
    for (k = 0; k < 1000; k++, tick++)                       /* warm-up */
        check(m, m->doStep(m->c, (double)tick * cfg->h, cfg->h, fmi2True), "fmi2DoStep", t);
    /* doStep alone */
    for (b = 0; b < BLOCKS; b++) {
        t0 = now();
        for (k = 0; k < per; k++, tick++) {
            t = (double)tick * cfg->h;
            if (m->doStep(m->c, t, cfg->h, fmi2True) != fmi2OK)
                check(m, fmi2Error, "fmi2DoStep", t);
        }
        step_us[b] = 1e6 * (now() - t0) / (double)per;
    }
    /* setReal(4n) + doStep + getReal(n): what a master does per step */
    for (b = 0; b < BLOCKS; b++) {
        t0 = now();
        for (k = 0; k < per; k++, tick++) {
            t = (double)tick * cfg->h;
            if (m->setReal(m->c, c_in, (size_t)(4 * n), in) != fmi2OK || m->doStep(m->c, t, cfg->h, fmi2True) != fmi2OK
                || m->getReal(m->c, cfg->c_tau, (size_t)n, tau) != fmi2OK)
                check(m, fmi2Error, "set/doStep/get", t);
        }
        call_us[b] = 1e6 * (now() - t0) / (double)per;
    }
    check(m, m->getReal(m->c, cfg->c_tau, (size_t)n, tau), "fmi2GetReal", t);
    for (k = 0; k < n; k++)
        if (!isfinite(tau[k]))
            die("time: tau[%ld] = %g is not finite", k + 1, tau[k]);
    stop(m);
    qsort(step_us, BLOCKS, sizeof(double), compare_double);
    qsort(call_us, BLOCKS, sizeof(double), compare_double);
    printf("{\"mode\": \"time\", \"n\": %d, \"steps\": %ld, \"us_per_dostep\": %.6g, \"us_per_dostep_median\": %.6g, "
           "\"us_per_set_dostep_get\": %.6g, \"us_per_set_dostep_get_median\": %.6g, \"tau1\": %.17g}\n",
           n, per * BLOCKS, step_us[0], step_us[BLOCKS / 2], call_us[0], call_us[BLOCKS / 2], tau[0]);
    return 0;
}

static int mode_soak(config *cfg)
{
    int n = cfg->n, i;
    unsigned c_in[4 * MAXN];
    double in[4 * MAXN], tau[MAXN], t = 0.0, t0, wall, max_tau = 0.0;
    long k, warm = cfg->steps / 100 > 10000 ? 10000 : cfg->steps / 100, rss_warm = -1, rss_end, bad = 0;
    fmu *m = &cfg->ctrl;
    if (cfg->have_c_tau != n)
        die("soak: give n value references in c_tau");
    pack_inputs(cfg, c_in);
    load(m);
    start(m);
    t0 = now();
    for (k = 0; k < cfg->steps; k++) {
        t = (double)k * cfg->h;
        /* a moving reference and a measured position close to it (a tracking arm) */
        paper_reference(cfg->decay, cfg->omega, t, n, in + n, in + 2 * n, in + 3 * n);
        for (i = 0; i < n; i++)
            in[i] = in[n + i] + 1e-3 * sin(0.7 * t + (double)i);
        if (m->setReal(m->c, c_in, (size_t)(4 * n), in) != fmi2OK || m->doStep(m->c, t, cfg->h, fmi2True) != fmi2OK
            || m->getReal(m->c, cfg->c_tau, (size_t)n, tau) != fmi2OK) {
            bad++;
            check(m, fmi2Error, "set/doStep/get", t);
        }
        for (i = 0; i < n; i++) {
            if (!isfinite(tau[i]))
                bad++;
            else if (fabs(tau[i]) > max_tau)
                max_tau = fabs(tau[i]);
        }
        if (k + 1 == warm)
            rss_warm = rss_kib();
    }
    wall = now() - t0;
    rss_end = rss_kib();
    stop(m);
    printf("{\"mode\": \"soak\", \"n\": %d, \"steps\": %ld, \"warmup_steps\": %ld, \"rss_warm_kib\": %ld, "
           "\"rss_end_kib\": %ld, \"not_ok_or_not_finite\": %ld, \"max_abs_tau\": %.6g, \"wall_s\": %.6g}\n",
           n, cfg->steps, warm, rss_warm, rss_end, bad, max_tau, wall);
    return bad ? 1 : 0;
}

static int mode_cycles(config *cfg)
{
    int n = cfg->n, k;
    unsigned c_in[4 * MAXN];
    double in[4 * MAXN], t0, wall;
    long c, warm = cfg->steps / 10 > 100 ? 100 : cfg->steps / 10, rss_warm = -1, rss_end;
    int with_inputs = cfg->have_c_in[0] == n;
    fmu *m = &cfg->ctrl;
    if (with_inputs)
        pack_inputs(cfg, c_in);
    fixed_inputs(cfg, in);
    load(m);
    t0 = now();
    for (c = 0; c < cfg->steps; c++) {
        start(m);
        if (with_inputs)
            check(m, m->setReal(m->c, c_in, (size_t)(4 * n), in), "fmi2SetReal", 0.0);
        for (k = 0; k < 10; k++)
            check(m, m->doStep(m->c, (double)k * cfg->h, cfg->h, fmi2True), "fmi2DoStep", (double)k * cfg->h);
        stop(m);
        if (c + 1 == warm)
            rss_warm = rss_kib();
    }
    wall = now() - t0;
    rss_end = rss_kib();
    printf("{\"mode\": \"cycles\", \"cycles\": %ld, \"warmup_cycles\": %ld, \"rss_warm_kib\": %ld, "
           "\"rss_end_kib\": %ld, \"us_per_cycle\": %.6g}\n", cfg->steps, warm, rss_warm, rss_end,
           1e6 * wall / (double)cfg->steps);
    return 0;
}

int main(int argc, char **argv)
{
    config *cfg;
    int status;
    if (argc != 3) {
        fprintf(stderr, "usage: %s loop|time|soak|cycles CONFIG\n", argv[0]);
        return 2;
    }
    cfg = (config *)malloc(sizeof *cfg);
    if (!cfg)
        return 2;
    read_config(argv[2], cfg);
    if (!strcmp(argv[1], "loop"))
        status = mode_loop(cfg);
    else if (!strcmp(argv[1], "time"))
        status = mode_time(cfg);
    else if (!strcmp(argv[1], "soak"))
        status = mode_soak(cfg);
    else if (!strcmp(argv[1], "cycles"))
        status = mode_cycles(cfg);
    else
        die("unknown mode %s (loop, time, soak or cycles)", argv[1]);
    fflush(stdout);
    free(cfg);
    return status;
}
