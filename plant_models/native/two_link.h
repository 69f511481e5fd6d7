/* two_link.h: the planar two-link arm of plant_models.two_link (TwoLinkParams, TwoLinkArm) as plain data. */
#ifndef TWO_LINK_H
#define TWO_LINK_H

#include "plant_drive.h"

#define TWO_LINK_STATES 4
#define TWO_LINK_MAX_STATES 10      /* q, dq, theta, dtheta, vf */

typedef struct {
    /* constants of TwoLinkArm._rhs, computed from the parameters as the Python computes them */
    double m1lc1sq_I, l1sq_lc2sq, l1lc2, lc2sq, I2, g, lc2, m1lc1, l1;
    double t_step;              /* payload_step_time - EVENT_TIME_TOLERANCE */
    double m2a, m2b;            /* m2 before and after the payload step */
    double fr[2][6];            /* friction per joint: s, a, b, c, k, d (JointFriction.as_tuple) */
    double dist[2][2][2];       /* disturbance[joint][term] = (amplitude, angular frequency) */
    double torque_limit[2];
    double max_substep;
    double m1, lc1, l1_, lc2_, I1, I2_;     /* raw parameters for TwoLinkArm.mass_matrix */
    plant_drive drive;
    int nx, motor, memory;      /* states; offsets of the motor block and of the friction memory (-1: none) */
    /* state (TwoLinkArm.get_state) */
    double x[TWO_LINK_MAX_STATES];  /* q1, q2, dq1, dq2 [, theta1, theta2, dtheta1, dtheta2] [, vf1, vf2] */
    double t;
    double tau_applied[2];
    plant_channel channel;
} plant_model;

#endif
