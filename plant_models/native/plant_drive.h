/* plant_drive.h: the drive imperfections of plant_models.drive in C99 (DriveParams, splitmix64, normal_pair,
 * stribeck_torque, ripple_torque, MeasurementChannel, substep_problem), shared by the plant models.
 * Every operation mirrors the Python's, so that the native plants agree with the Python plants to the bit. */
#ifndef PLANT_DRIVE_H
#define PLANT_DRIVE_H

#include <stddef.h>
#include <stdint.h>

#define DRIVE_MAX_JOINTS 12      /* the engine's longest chain (plant_models.arms: ARM_MAX_JOINTS) */
#define DRIVE_MAX_LATENCY 8

/* DriveParams, and which features are on. */
typedef struct {
    int n;
    double noise[DRIVE_MAX_JOINTS];
    uint64_t seed;
    int latency, encoder_side, law;
    double ripple_a[DRIVE_MAX_JOINTS], ripple_order[DRIVE_MAX_JOINTS], ripple_phase[DRIVE_MAX_JOINTS];
    double k[DRIVE_MAX_JOINTS], d[DRIVE_MAX_JOINTS], j[DRIVE_MAX_JOINTS];
    double fs[DRIVE_MAX_JOINTS], fc[DRIVE_MAX_JOINTS], vs[DRIVE_MAX_JOINTS], sigma2[DRIVE_MAX_JOINTS],
        eps[DRIVE_MAX_JOINTS], lag[DRIVE_MAX_JOINTS];
    int elastic[DRIVE_MAX_JOINTS];
    int any_elastic, noisy, ripple, memory, dynamics;
} plant_drive;

/* MeasurementChannel: the generator state and the ring of the last latency + 1 measurements. */
typedef struct {
    uint64_t rng;
    int head;                   /* the oldest measurement (the output) */
    int count;                  /* latency + 1 */
    double angle[DRIVE_MAX_LATENCY + 1][DRIVE_MAX_JOINTS];
    double velocity[DRIVE_MAX_LATENCY + 1][DRIVE_MAX_JOINTS];
} plant_channel;

/* The per-joint parameter indices of one plant (PLANT_P_* families of plant_config.h; motor_inertia may be
 * NULL: the model fills drive->j itself). */
typedef struct {
    const int *noise, *ripple_a, *ripple_order, *ripple_phase, *k, *d, *j, *fs, *fc, *vs, *sigma2, *eps, *lag;
    int seed, latency, encoder_side, law;
} plant_drive_index;

void plant_drive_init(plant_drive *drive, int n, const double *p, const plant_drive_index *ix);

double plant_stribeck_torque(double v, double vf, double fs, double fc, double vs, double sigma2, double eps);

/* MeasurementChannel.reset / sample: `resolution` NULL, or the quantisation steps (after the noise). */
void plant_channel_reset(plant_channel *ch, const plant_drive *drive, const double *angle, const double *velocity,
                         const double *resolution);
void plant_channel_sample(plant_channel *ch, const plant_drive *drive, const double *angle, const double *velocity,
                          const double *resolution);

/* One joint's drive imperfections in a plant's derivative (Elfin3Arm._derivative_drive, TwoLinkArm._rhs_drive):
 * joint i of n, the state x laid out as q[n], dq[n] [, theta[n] at `motor`, dtheta[n] after it] [, vf[n] at
 * `memory`]; `friction` the joint's (s, a, b, c, k, d) of the tanh law; `applied` sat(tau_i), `ext` tau_ext,i.
 * Writes the motor's and the friction memory's derivatives into dx and returns the torque on the link (all but
 * the rigid-body terms). */
double plant_joint_drive(const plant_drive *d, int i, int n, int motor, int memory, const double *friction,
                         double motor_inertia, double applied, double ext, const double *x, double *dx);

/* drive.substep_problem: 0, or 1 with the message. */
int plant_substep_problem(const plant_drive *drive, double max_substep, const double *inverse_mass_diagonal,
                          const double *motor_inertia, char *msg, size_t size);

#endif
