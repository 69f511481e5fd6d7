/* plant_drive.c: plant_models.drive in C99, operation for operation (plant_drive.h). */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "plant.h"
#include "plant_drive.h"

#define SPLITMIX_GAMMA UINT64_C(0x9E3779B97F4A7C15)
#define SPLITMIX_M1 UINT64_C(0xBF58476D1CE4E5B9)
#define SPLITMIX_M2 UINT64_C(0x94D049BB133111EB)

void plant_drive_init(plant_drive *drive, int n, const double *p, const plant_drive_index *ix)
{
    int i;

    memset(drive, 0, sizeof *drive);
    drive->n = n;
    drive->seed = (uint64_t)p[ix->seed];
    drive->latency = (int)p[ix->latency];
    drive->encoder_side = (int)p[ix->encoder_side];
    drive->law = (int)p[ix->law];
    for (i = 0; i < n; i++) {
        drive->noise[i] = p[ix->noise[i]];
        drive->ripple_a[i] = p[ix->ripple_a[i]];
        drive->ripple_order[i] = p[ix->ripple_order[i]];
        drive->ripple_phase[i] = p[ix->ripple_phase[i]];
        drive->k[i] = p[ix->k[i]];
        drive->d[i] = p[ix->d[i]];
        drive->j[i] = ix->j ? p[ix->j[i]] : 0.0;
        drive->fs[i] = p[ix->fs[i]];
        drive->fc[i] = p[ix->fc[i]];
        drive->vs[i] = p[ix->vs[i]];
        drive->sigma2[i] = p[ix->sigma2[i]];
        drive->eps[i] = p[ix->eps[i]];
        drive->lag[i] = p[ix->lag[i]];
        drive->elastic[i] = isfinite(drive->k[i]);
        drive->any_elastic |= drive->elastic[i];
        drive->noisy |= drive->noise[i] > 0.0;
        drive->ripple |= drive->ripple_a[i] != 0.0;
        drive->memory |= drive->law == 1 && drive->lag[i] > 0.0;
    }
    drive->dynamics = drive->any_elastic || drive->ripple || drive->law == 1;
}

/* drive.splitmix64 */
static uint64_t splitmix64(uint64_t *state)
{
    uint64_t z;
    *state += SPLITMIX_GAMMA;
    z = *state;
    z = (z ^ (z >> 30)) * SPLITMIX_M1;
    z = (z ^ (z >> 27)) * SPLITMIX_M2;
    return z ^ (z >> 31);
}

/* drive.normal_pair */
static void normal_pair(uint64_t *state, double *a, double *b)
{
    uint64_t z1 = splitmix64(state), z2 = splitmix64(state);
    double u1 = (double)((z1 >> 11) + 1) * DRIVE_UNIT_53;
    double u2 = (double)(z2 >> 11) * DRIVE_UNIT_53;
    double r = sqrt(-2.0 * log(u1));
    double angle = DRIVE_TWO_PI * u2;
    *a = r * cos(angle);
    *b = r * sin(angle);
}

double plant_stribeck_torque(double v, double vf, double fs, double fc, double vs, double sigma2, double eps)
{
    double r = vf / vs;
    return (fc + (fs - fc) * exp(-(r * r))) * (v / sqrt(v * v + eps * eps)) + sigma2 * v;
}

/* MeasurementChannel.measure: noise, then quantisation. */
static void measure(plant_channel *ch, const plant_drive *drive, const double *angle, const double *velocity,
                    const double *resolution, double *a_out, double *v_out)
{
    double z[DRIVE_MAX_JOINTS + 1];
    int i;

    for (i = 0; i < drive->n; i++) a_out[i] = angle[i];
    if (drive->noisy) {
        for (i = 0; i < drive->n; i += 2) normal_pair(&ch->rng, &z[i], &z[i + 1]);
        for (i = 0; i < drive->n; i++) a_out[i] = a_out[i] + drive->noise[i] * z[i];
    }
    if (resolution)
        for (i = 0; i < drive->n; i++) a_out[i] = nearbyint(a_out[i] / resolution[i]) * resolution[i];
    for (i = 0; i < drive->n; i++) v_out[i] = velocity[i];
}

void plant_channel_reset(plant_channel *ch, const plant_drive *drive, const double *angle, const double *velocity,
                         const double *resolution)
{
    int k;

    memset(ch, 0, sizeof *ch);
    ch->rng = drive->seed;
    ch->count = drive->latency + 1;
    measure(ch, drive, angle, velocity, resolution, ch->angle[0], ch->velocity[0]);
    for (k = 1; k < ch->count; k++) {
        memcpy(ch->angle[k], ch->angle[0], sizeof ch->angle[0]);
        memcpy(ch->velocity[k], ch->velocity[0], sizeof ch->velocity[0]);
    }
    ch->head = 0;
}

void plant_channel_sample(plant_channel *ch, const plant_drive *drive, const double *angle, const double *velocity,
                          const double *resolution)
{
    measure(ch, drive, angle, velocity, resolution, ch->angle[ch->head], ch->velocity[ch->head]);
    ch->head = (ch->head + 1) % ch->count;
}

int plant_substep_problem(const plant_drive *drive, double max_substep, const double *inverse_mass_diagonal,
                          const double *motor_inertia, char *msg, size_t size)
{
    double h = max_substep, limit = DRIVE_RK4_STIFFNESS_LIMIT;
    char a[40], b[40];
    int i;

    for (i = 0; i < drive->n; i++) {
        if (drive->elastic[i]) {
            double k = drive->k[i], dmp = drive->d[i];
            double w = 1.0 / motor_inertia[i] + inverse_mass_diagonal[i];
            double rate = sqrt(k * w) + dmp * w;
            if (h * rate > limit) {
                snprintf(msg, size, "max_substep = %s s is too large for gear_stiffness[%d] = %s: the elastic mode "
                         "(|lambda| = %.6g 1/s, %.4g Hz at the initial pose) needs max_substep <= %.4g s",
                         plant_repr(h, a, sizeof a), i + 1, plant_repr(k, b, sizeof b), rate,
                         sqrt(k * w) / DRIVE_TWO_PI, limit / rate);
                return 1;
            }
        }
        if (drive->law == 1) {
            double fs = drive->fs[i], fc = drive->fc[i];
            double inv = drive->elastic[i] ? 1.0 / motor_inertia[i] : inverse_mass_diagonal[i];
            double rate = ((fc > fs ? fc : fs) / drive->eps[i] + drive->sigma2[i]) * inv;
            double lag = drive->lag[i];
            if (h * rate > limit) {
                snprintf(msg, size, "max_substep = %s s is too large for the Stribeck friction of joint %d (slope at "
                         "rest / inertia = %.6g 1/s): raise stribeck_smoothing[%d] or use max_substep <= %.4g s",
                         plant_repr(h, a, sizeof a), i + 1, rate, i + 1, limit / rate);
                return 1;
            }
            if (lag > 0.0 && h > limit * lag) {
                snprintf(msg, size, "max_substep = %s s is too large for friction_lag[%d] = %s s: needs max_substep "
                         "<= %.4g s", plant_repr(h, a, sizeof a), i + 1, plant_repr(lag, b, sizeof b), limit * lag);
                return 1;
            }
        }
    }
    return 0;
}

double plant_joint_drive(const plant_drive *d, int i, int n, int motor, int memory, const double *friction,
                         double motor_inertia, double applied, double ext, const double *x, double *dx)
{
    double th, v, fric, drive;
    if (d->elastic[i]) {
        th = x[motor + i];
        v = x[motor + n + i];
    } else {
        th = x[i];
        v = x[n + i];
    }
    if (d->law == 0) {
        const double *f = friction;
        fric = f[0] * (tanh(f[1] * v) - tanh(f[2] * v)) + f[3] * tanh(f[4] * v) + f[5] * v;
    } else {
        double lag = d->lag[i];
        double vf = lag > 0.0 ? x[memory + i] : v;
        fric = plant_stribeck_torque(v, vf, d->fs[i], d->fc[i], d->vs[i], d->sigma2[i], d->eps[i]);
        if (lag > 0.0) dx[memory + i] = (v - vf) / lag;
    }
    drive = applied;
    if (d->ripple) drive = drive + d->ripple_a[i] * sin(d->ripple_order[i] * th + d->ripple_phase[i]);
    if (d->elastic[i]) {
        double spring = d->k[i] * (th - x[i]) + d->d[i] * (v - x[n + i]);
        dx[motor + i] = v;
        dx[motor + n + i] = (drive - fric - spring) / motor_inertia;
        return spring + ext;
    }
    return drive + ext - fric;
}
