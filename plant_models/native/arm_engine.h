/* arm_engine.h: the rigid-body engine (arm_engine.c) of one generated chain (ARM_* of plant_config.h).
 *
 * Links are 10-vectors (m, m c, I_O: xx, yy, zz, xy, xz, yz about the frame origin, tensor entries); joint
 * frames sit at `origin` in their parent, then the fixed rotation ARM_R0, then move along their z.  The
 * contract models (arm.c, two_link.c) own the state; the engine only computes. */
#ifndef ARM_ENGINE_H
#define ARM_ENGINE_H

/* The chain's generated figures: joint origins, links without payload, gear ratios, encoder resolution,
 * tool point (arm contract), and the link table as pointers. */
extern const double ARM_ORIGIN[ARM_JOINTS][3];
extern const double ARM_LINK[ARM_JOINTS][10];
extern const double ARM_GEAR[ARM_JOINTS];
extern const double ARM_RESOLUTION[ARM_JOINTS];
extern const double ARM_TOOL[3];
extern const double *const ARM_LINK_TABLE[ARM_JOINTS];

/* kernels.add_point_mass: a point mass at `pt` added to the link `in`. */
void arm_add_point_mass(const double *in, double mass, const double *pt, double *out);
/* The joint frames at q: rotations (rows first) and origins in the parent (a prismatic joint's moved). */
void arm_frames(const double (*origin)[3], const double *q, double rot[ARM_JOINTS][9], double off[ARM_JOINTS][3]);
/* (M + diag(rotor)) ddq + C dq + G, gravity as an upward acceleration `gravity` of the base. */
void arm_rnea(const double *const links[ARM_JOINTS], const double *rotor, double rot[ARM_JOINTS][9],
              double off[ARM_JOINTS][3], const double *dq, const double *ddq, double gravity, double *tau);
/* M + diag(rotor). */
void arm_crba(const double *const links[ARM_JOINTS], const double *rotor, double rot[ARM_JOINTS][9],
              double off[ARM_JOINTS][3], double mass[ARM_JOINTS][ARM_JOINTS]);
/* x = M^-1 b by Cholesky; 1 (x NaN) when a pivot is not > 0. */
int arm_solve_spd(double m[ARM_JOINTS][ARM_JOINTS], const double *b, double *x);
/* The point `tool` of the last joint frame in the base frame. */
void arm_tool(const double (*origin)[3], const double *tool, const double *q, double *p);

/* The fixed chain's dynamics (ARM_ORIGIN), for arm_probe.c (tests and benchmarks; hidden in an FMU). */
void arm_mass_matrix(const double *const links[ARM_JOINTS], const double *rotor, const double *q,
                     double mass[ARM_JOINTS][ARM_JOINTS]);
void arm_bias(const double *const links[ARM_JOINTS], const double *rotor, const double *q, const double *dq,
              const double *ddq, double gravity, double *tau);
int arm_forward_dynamics(const double *const links[ARM_JOINTS], const double *rotor, const double *q,
                         const double *dq, const double *tau, double gravity, double *ddq);
void arm_tool_position(const double *q, double *p);

#endif
