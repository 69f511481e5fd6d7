/* two_link.h: the paper's two-link plant (plant_models.two_link.TwoLinkParams' contract) over the rigid-body
 * engine (arm_engine.c): its chain is plant_models/data/two_link.urdf, its link figures the FMU's parameters. */
#ifndef TWO_LINK_H
#define TWO_LINK_H

#include "arm_engine.h"
#include "plant_drive.h"

#define TWO_LINK_STATES 4
#define TWO_LINK_MAX_STATES 10      /* q, dq, theta, dtheta, vf */

typedef struct {
    /* the chain from the parameters: joint 2 at l1 along link 1, the links before and after the payload step */
    double origin[2][3];
    double links_before[2][10], links_after[2][10];
    double t_step;              /* payload_step_time - EVENT_TIME_TOLERANCE */
    double fr[2][6];            /* friction per joint: s, a, b, c, k, d (JointFriction.as_tuple) */
    double dist[2][2][2];       /* disturbance[joint][term] = (amplitude, angular frequency) */
    double torque_limit[2];
    double gravity, max_substep;
    plant_drive drive;
    int nx, motor, memory;      /* states; offsets of the motor block and of the friction memory (-1: none) */
    /* state (TwoLinkArm.get_state) */
    double x[TWO_LINK_MAX_STATES];  /* q1, q2, dq1, dq2 [, theta1, theta2, dtheta1, dtheta2] [, vf1, vf2] */
    double t;
    double tau_applied[2];
    plant_channel channel;
} plant_model;

#endif
