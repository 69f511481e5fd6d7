/* elfin3.h: the six-joint Elfin3 arm of plant_models.elfin3 (Elfin3Params, Elfin3Arm) as plain data.
 *
 * The chain's fixed figures (joint frames, link inertias about the link origins, gear ratios, encoder
 * resolution, tool offset) are the generated constants ELFIN3_* of plant_config.h; what depends on the FMU's
 * parameters is here. */
#ifndef ELFIN3_H
#define ELFIN3_H

#include "plant_drive.h"

#define ELFIN3_JOINTS 6
#define ELFIN3_STATES 12
#define ELFIN3_MAX_STATES 30        /* q, dq, theta, dtheta, vf */

typedef struct {
    /* constants from the parameters (Elfin3Arm.__init__) */
    double last_before[10];     /* link 6 (m, h, I_O) with the payload before the step (add_point_mass) */
    double last_after[10];      /* ... and after it */
    double rotor[ELFIN3_JOINTS];            /* gear_ratio^2 rotor_inertia in M (0 for an elastic joint) */
    double motor_inertia[ELFIN3_JOINTS];    /* gear_ratio^2 rotor_inertia */
    plant_drive drive;
    int nx, motor, memory;                  /* states; offsets of the motor block and the memory (-1: none) */
    double friction[ELFIN3_JOINTS][6];      /* s, a, b, c, k, d per joint */
    double limit[ELFIN3_JOINTS];            /* effort limits */
    double gravity, max_substep, step_time;
    int has_step, quantise;
    /* state (Elfin3Arm.get_state) and the payload in force (Elfin3Arm._select_payload) */
    double t;
    double x[ELFIN3_MAX_STATES];            /* q[6], dq[6] [, theta[6], dtheta[6]] [, vf[6]] */
    double tau_applied[ELFIN3_JOINTS];
    plant_channel channel;
    int after;                              /* 1: the payload after the step is in force */
} plant_model;

#endif
