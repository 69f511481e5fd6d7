/* arm.h: the arm plant (arm.c, over the engine arm_engine.c) as plain data: any serial chain of revolute and
 * prismatic joints described by plant_models.arms.ArmDescription.
 *
 * The chain's fixed figures (joint frames, link inertias about the link origins, joint types, gear ratios,
 * encoder resolution, tool point) are the generated constants ARM_* of plant_config.h; what depends on the
 * FMU's parameters is here. */
#ifndef ARM_H
#define ARM_H

#include "arm_engine.h"
#include "plant_drive.h"

#define ARM_STATES (2 * ARM_JOINTS)
#define ARM_MAX_STATES (5 * ARM_JOINTS)     /* q, dq, theta, dtheta, vf */

typedef struct {
    /* constants from the parameters */
    double last_before[10];     /* the last link (m, h, I_O) with the payload before the step (add_point_mass) */
    double last_after[10];      /* ... and after it */
    double rotor[ARM_JOINTS];            /* gear_ratio^2 rotor_inertia in M (0 for an elastic joint) */
    double motor_inertia[ARM_JOINTS];    /* gear_ratio^2 rotor_inertia */
    plant_drive drive;
    int nx, motor, memory;               /* states; offsets of the motor block and the memory (-1: none) */
    double friction[ARM_JOINTS][6];      /* s, a, b, c, k, d per joint */
    double limit[ARM_JOINTS];            /* effort limits */
    double gravity, max_substep, step_time;
    int has_step, quantise;
    /* state and the payload in force */
    double t;
    double x[ARM_MAX_STATES];            /* q[n], dq[n] [, theta[n], dtheta[n]] [, vf[n]] */
    double tau_applied[ARM_JOINTS];
    plant_channel channel;
    int after;                           /* 1: the payload after the step is in force */
} plant_model;

#endif
