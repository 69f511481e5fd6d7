/* arm_engine.c: the one rigid-body engine of the plant FMUs: the dynamics of any serial chain of revolute and
 * prismatic joints (plant_models.arms.ArmDescription, from a URDF file, the Elfin3's data or the two-link's
 * parameters), in C99 with no allocation and no globals but the chain's generated constant tables.
 *
 *     (M(q) + diag(Jr)) ddq + C(q, dq) dq + G(q) = tau
 *
 * M by the composite-rigid-body algorithm, C dq + G by recursive Newton-Euler in link coordinates, the
 * acceleration by a Cholesky solve (measured faster here than pinocchio's articulated-body pass: see
 * pcvg bench --plant); every joint moves along its local z after a fixed rotation (the description turns a
 * URDF axis onto z).  For the Elfin3 (all joints revolute) the operations are those of plant_models.elfin3
 * (kernels.py: link_rotations, rnea, crba, solve_spd, add_point_mass; arm.py: link_poses), operation for
 * operation, so that its native plant agrees with the Python plant to the bit.
 *
 * The contracts over it: arm.c (the arm plants: the Elfin3, any URDF arm) and two_link.c (the paper's two-link
 * plant, whose link figures are FMU parameters).
 */
#include <math.h>
#include <string.h>

#include "plant.h"

#define N ARM_JOINTS

static const double R0[N][9] = ARM_R0;                  /* the fixed rotation of each joint frame, rows first */
const double ARM_ORIGIN[N][3] = ARM_ORIGIN_XYZ;          /* the joint frame's origin in its parent */
static const int HAS_OFFSET[N] = ARM_HAS_OFFSET;         /* origin away from the parent's (prismatic: always) */
static const int PRISMATIC[N] = ARM_PRISMATIC;           /* 1: the joint slides along its z; 0: it turns */
const double ARM_LINK[N][10] = ARM_LINKS;               /* inertia_about_origin of each link, no payload */
const double ARM_GEAR[N] = ARM_GEAR_RATIO;
const double ARM_RESOLUTION[N] = ARM_ENCODER_RESOLUTION;
const double ARM_TOOL[3] = ARM_TOOL_POINT;              /* the tool point in the last joint frame */

/* kernels.add_point_mass(inertial, mass, point) */
void arm_add_point_mass(const double *in, double mass, const double *pt, double *out)
{
    double px = pt[0], py = pt[1], pz = pt[2];
    out[0] = in[0] + mass;
    out[1] = in[1] + mass * px;
    out[2] = in[2] + mass * py;
    out[3] = in[3] + mass * pz;
    out[4] = in[4] + mass * (py * py + pz * pz);
    out[5] = in[5] + mass * (px * px + pz * pz);
    out[6] = in[6] + mass * (px * px + py * py);
    out[7] = in[7] - mass * px * py;
    out[8] = in[8] - mass * px * pz;
    out[9] = in[9] - mass * py * pz;
}

/* The joint frames at q (kernels.link_rotations for the revolute joints): R_i = R0_i Rz(q_i) for a revolute
 * joint, R0_i for a prismatic one, rows first; the origin of frame i in frame i - 1, off_i = origin_xyz_i,
 * plus q_i times R0_i's z column for a prismatic joint. */
void arm_frames(const double (*origin)[3], const double *q, double rot[N][9], double off[N][3])
{
    int i;
    for (i = 0; i < N; i++) {
        const double *b = R0[i];
        if (PRISMATIC[i]) {
            int k;
            for (k = 0; k < 9; k++) rot[i][k] = b[k];
            off[i][0] = origin[i][0] + q[i] * b[2];
            off[i][1] = origin[i][1] + q[i] * b[5];
            off[i][2] = origin[i][2] + q[i] * b[8];
        } else {
            double c = cos(q[i]), s = sin(q[i]);
            rot[i][0] = c * b[0] + s * b[1];
            rot[i][1] = c * b[1] - s * b[0];
            rot[i][2] = b[2];
            rot[i][3] = c * b[3] + s * b[4];
            rot[i][4] = c * b[4] - s * b[3];
            rot[i][5] = b[5];
            rot[i][6] = c * b[6] + s * b[7];
            rot[i][7] = c * b[7] - s * b[6];
            rot[i][8] = b[8];
            off[i][0] = origin[i][0];
            off[i][1] = origin[i][1];
            off[i][2] = origin[i][2];
        }
    }
}

/* kernels.rnea: (M + diag(Jr)) ddq + C dq + G, moments about the link origins, gravity as an upward
 * acceleration of the base.  A revolute joint's torque is the moment about its z, a prismatic joint's force
 * the force along it. */
void arm_rnea(const double *const links[N], const double *rotor, double rot[N][9], double off[N][3],
                 const double *dq, const double *ddq, double gravity, double *tau)
{
    double wx = 0.0, wy = 0.0, wz = 0.0, dwx = 0.0, dwy = 0.0, dwz = 0.0;
    double ax = 0.0, ay = 0.0, az = gravity;
    double forces[N][6];
    double fx, fy, fz, nx, ny, nz;
    int i, last = N - 1;

    for (i = 0; i < N; i++) {
        const double *r = rot[i];
        double a00 = r[0], a01 = r[1], a02 = r[2], a10 = r[3], a11 = r[4], a12 = r[5], a20 = r[6], a21 = r[7],
               a22 = r[8];
        double bx, by, bz, cx, cy, cz, ux, uy, uz, v, ex, ey, lx, ly, lz;
        const double *L = links[i];
        double m = L[0], hx = L[1], hy = L[2], hz = L[3], ixx = L[4], iyy = L[5], izz = L[6], ixy = L[7],
               ixz = L[8], iyz = L[9];
        if (HAS_OFFSET[i]) {
            double px = off[i][0], py = off[i][1], pz = off[i][2];
            cx = wy * pz - wz * py;
            cy = wz * px - wx * pz;
            cz = wx * py - wy * px;
            bx = ax + dwy * pz - dwz * py + wy * cz - wz * cy;
            by = ay + dwz * px - dwx * pz + wz * cx - wx * cz;
            bz = az + dwx * py - dwy * px + wx * cy - wy * cx;
        } else {
            bx = ax;
            by = ay;
            bz = az;
        }
        ax = a00 * bx + a10 * by + a20 * bz;
        ay = a01 * bx + a11 * by + a21 * bz;
        az = a02 * bx + a12 * by + a22 * bz;
        ux = a00 * wx + a10 * wy + a20 * wz;
        uy = a01 * wx + a11 * wy + a21 * wz;
        uz = a02 * wx + a12 * wy + a22 * wz;
        v = dq[i];
        if (PRISMATIC[i]) {
            /* the slide adds its Coriolis term 2 w x (v z) and its acceleration along z */
            ex = a00 * dwx + a10 * dwy + a20 * dwz;
            ey = a01 * dwx + a11 * dwy + a21 * dwz;
            dwz = a02 * dwx + a12 * dwy + a22 * dwz;
            dwx = ex;
            dwy = ey;
            wx = ux;
            wy = uy;
            wz = uz;
            ax = ax + 2.0 * wy * v;
            ay = ay - 2.0 * wx * v;
            az = az + ddq[i];
        } else {
            ex = a00 * dwx + a10 * dwy + a20 * dwz + uy * v;
            ey = a01 * dwx + a11 * dwy + a21 * dwz - ux * v;
            dwz = a02 * dwx + a12 * dwy + a22 * dwz + ddq[i];
            dwx = ex;
            dwy = ey;
            wx = ux;
            wy = uy;
            wz = uz + v;
        }
        /* force m a_com = m a + dw x h + w x (w x h) */
        cx = wy * hz - wz * hy;
        cy = wz * hx - wx * hz;
        cz = wx * hy - wy * hx;
        forces[i][0] = m * ax + dwy * hz - dwz * hy + wy * cz - wz * cy;
        forces[i][1] = m * ay + dwz * hx - dwx * hz + wz * cx - wx * cz;
        forces[i][2] = m * az + dwx * hy - dwy * hx + wx * cy - wy * cx;
        /* moment about the origin I dw + w x (I w) + h x a */
        lx = ixx * wx + ixy * wy + ixz * wz;
        ly = ixy * wx + iyy * wy + iyz * wz;
        lz = ixz * wx + iyz * wy + izz * wz;
        forces[i][3] = ixx * dwx + ixy * dwy + ixz * dwz + wy * lz - wz * ly + hy * az - hz * ay;
        forces[i][4] = ixy * dwx + iyy * dwy + iyz * dwz + wz * lx - wx * lz + hz * ax - hx * az;
        forces[i][5] = ixz * dwx + iyz * dwy + izz * dwz + wx * ly - wy * lx + hx * ay - hy * ax;
    }
    fx = forces[last][0];
    fy = forces[last][1];
    fz = forces[last][2];
    nx = forces[last][3];
    ny = forces[last][4];
    nz = forces[last][5];
    tau[last] = (PRISMATIC[last] ? fz : nz) + rotor[last] * ddq[last];
    for (i = last - 1; i >= 0; i--) {
        const double *r = rot[i + 1];
        double a00 = r[0], a01 = r[1], a02 = r[2], a10 = r[3], a11 = r[4], a12 = r[5], a20 = r[6], a21 = r[7],
               a22 = r[8];
        double px = off[i + 1][0], py = off[i + 1][1], pz = off[i + 1][2];
        double gx = a00 * fx + a01 * fy + a02 * fz;
        double gy = a10 * fx + a11 * fy + a12 * fz;
        double gz = a20 * fx + a21 * fy + a22 * fz;
        double lx = forces[i][0], ly = forces[i][1], lz = forces[i][2];
        double mx = forces[i][3], my = forces[i][4], mz = forces[i][5];
        double kx = mx + a00 * nx + a01 * ny + a02 * nz + py * gz - pz * gy;
        double ky = my + a10 * nx + a11 * ny + a12 * nz + pz * gx - px * gz;
        double kz = mz + a20 * nx + a21 * ny + a22 * nz + px * gy - py * gx;
        nx = kx;
        ny = ky;
        nz = kz;
        fx = lx + gx;
        fy = ly + gy;
        fz = lz + gz;
        tau[i] = (PRISMATIC[i] ? fz : nz) + rotor[i] * ddq[i];
    }
}

/* The spatial force (f, n about the origin) of a unit motion of joint i on the composite body (m, h, I) about
 * frame i's origin: a unit turn about z gives f = z x h, n = I z; a unit slide along z gives f = m z,
 * n = h x z. */
static void unit_motion_force(int i, double cm, double chx, double chy, double cxz, double cyz, double czz,
                              double *f)
{
    if (PRISMATIC[i]) {
        f[0] = 0.0;
        f[1] = 0.0;
        f[2] = cm;
        f[3] = chy;
        f[4] = -chx;
        f[5] = 0.0;
    } else {
        f[0] = -chy;
        f[1] = chx;
        f[2] = 0.0;
        f[3] = cxz;
        f[4] = cyz;
        f[5] = czz;
    }
}

/* kernels.crba: M + diag(Jr), one sweep from the tool to the base carrying the composite body and the
 * spatial forces of unit motions of the joints further out; entry (i, j) is the component of joint j's
 * force along joint i's motion (the moment about z of a revolute joint i, the force along z of a prismatic
 * one). */
void arm_crba(const double *const links[N], const double *rotor, double rot[N][9], double off[N][3],
                 double mass[N][N])
{
    double pending[N][6];
    const double *comp = links[N - 1];
    double cm = comp[0], chx = comp[1], chy = comp[2], chz = comp[3], cxx = comp[4], cyy = comp[5],
           czz = comp[6], cxy = comp[7], cxz = comp[8], cyz = comp[9];
    int i, j;

    memset(mass, 0, sizeof(double) * N * N);
    mass[N - 1][N - 1] = (PRISMATIC[N - 1] ? cm : czz) + rotor[N - 1];
    unit_motion_force(N - 1, cm, chx, chy, cxz, cyz, czz, pending[N - 1]);
    for (i = N - 2; i >= 0; i--) {
        const double *r = rot[i + 1];
        double a00 = r[0], a01 = r[1], a02 = r[2], a10 = r[3], a11 = r[4], a12 = r[5], a20 = r[6], a21 = r[7],
               a22 = r[8];
        int offset = HAS_OFFSET[i + 1];
        double px = off[i + 1][0], py = off[i + 1][1], pz = off[i + 1][2];
        double hx, hy, hz, t00, t01, t02, t10, t11, t12, t20, t21, t22, jxx, jyy, jzz, jxy, jxz, jyz;
        const double *L = links[i];
        if (i) {
            for (j = i + 1; j < N; j++) {
                double *f = pending[j];
                double fx = f[0], fy = f[1], fz = f[2], nx = f[3], ny = f[4], nz = f[5];
                double gx = a00 * fx + a01 * fy + a02 * fz;
                double gy = a10 * fx + a11 * fy + a12 * fz;
                double gz = a20 * fx + a21 * fy + a22 * fz;
                double ex = a00 * nx + a01 * ny + a02 * nz;
                double ey = a10 * nx + a11 * ny + a12 * nz;
                double ez = a20 * nx + a21 * ny + a22 * nz;
                if (offset) {
                    ex += py * gz - pz * gy;
                    ey += pz * gx - px * gz;
                    ez += px * gy - py * gx;
                }
                f[0] = gx;
                f[1] = gy;
                f[2] = gz;
                f[3] = ex;
                f[4] = ey;
                f[5] = ez;
                mass[i][j] = mass[j][i] = PRISMATIC[i] ? gz : ez;
            }
        } else {
            for (j = 1; j < N; j++) {
                const double *f = pending[j];
                double fx = f[0], fy = f[1], fz = f[2], nx = f[3], ny = f[4], nz = f[5];
                double ez;
                if (PRISMATIC[0]) {
                    ez = a20 * fx + a21 * fy + a22 * fz;
                } else {
                    ez = a20 * nx + a21 * ny + a22 * nz;
                    if (offset)
                        ez += px * (a10 * fx + a11 * fy + a12 * fz) - py * (a00 * fx + a01 * fy + a02 * fz);
                }
                mass[0][j] = mass[j][0] = ez;
            }
        }
        /* the child composite (about its origin p, child axes) into this frame */
        hx = a00 * chx + a01 * chy + a02 * chz;
        hy = a10 * chx + a11 * chy + a12 * chz;
        hz = a20 * chx + a21 * chy + a22 * chz;
        t00 = a00 * cxx + a01 * cxy + a02 * cxz;
        t01 = a00 * cxy + a01 * cyy + a02 * cyz;
        t02 = a00 * cxz + a01 * cyz + a02 * czz;
        t10 = a10 * cxx + a11 * cxy + a12 * cxz;
        t11 = a10 * cxy + a11 * cyy + a12 * cyz;
        t12 = a10 * cxz + a11 * cyz + a12 * czz;
        t20 = a20 * cxx + a21 * cxy + a22 * cxz;
        t21 = a20 * cxy + a21 * cyy + a22 * cyz;
        t22 = a20 * cxz + a21 * cyz + a22 * czz;
        jxx = t00 * a00 + t01 * a01 + t02 * a02;
        jyy = t10 * a10 + t11 * a11 + t12 * a12;
        jzz = t20 * a20 + t21 * a21 + t22 * a22;
        jxy = t00 * a10 + t01 * a11 + t02 * a12;
        jxz = t00 * a20 + t01 * a21 + t02 * a22;
        jyz = t10 * a20 + t11 * a21 + t12 * a22;
        if (offset) {
            /* I_A = I_B + (2 h.p - m|p|^2) E - h p^T - p h^T + m p p^T, h about A */
            double s;
            hx += cm * px;
            hy += cm * py;
            hz += cm * pz;
            s = 2.0 * (hx * px + hy * py + hz * pz) - cm * (px * px + py * py + pz * pz);
            jxx += s - 2.0 * hx * px + cm * px * px;
            jyy += s - 2.0 * hy * py + cm * py * py;
            jzz += s - 2.0 * hz * pz + cm * pz * pz;
            jxy += cm * px * py - hx * py - px * hy;
            jxz += cm * px * pz - hx * pz - px * hz;
            jyz += cm * py * pz - hy * pz - py * hz;
        }
        cm = L[0] + cm;
        chx = L[1] + hx;
        chy = L[2] + hy;
        chz = L[3] + hz;
        cxx = L[4] + jxx;
        cyy = L[5] + jyy;
        czz = L[6] + jzz;
        cxy = L[7] + jxy;
        cxz = L[8] + jxz;
        cyz = L[9] + jyz;
        mass[i][i] = (PRISMATIC[i] ? cm : czz) + rotor[i];
        unit_motion_force(i, cm, chx, chy, cxz, cyz, czz, pending[i]);
    }
}

/* kernels.solve_spd: Cholesky M = L L^T (lower triangle read) and two triangular solves, in the order of
 * the Python's unrolled form.  Returns 0, or 1 when a pivot is not > 0 (x is then NaN). */
int arm_solve_spd(double m[N][N], const double *b, double *x)
{
    double l[N][N], inv[N], y[N];
    int i, j, k;

    for (j = 0; j < N; j++) {
        double d = m[j][j];
        for (k = 0; k < j; k++) d = d - l[j][k] * l[j][k];
        if (!(d > 0.0)) {
            for (i = 0; i < N; i++) x[i] = NAN;
            return 1;
        }
        inv[j] = 1.0 / sqrt(d);
        for (i = j + 1; i < N; i++) {
            double s = m[i][j];
            for (k = 0; k < j; k++) s = s - l[i][k] * l[j][k];
            l[i][j] = s * inv[j];
        }
    }
    for (i = 0; i < N; i++) {
        double s = b[i];
        for (k = 0; k < i; k++) s = s - l[i][k] * y[k];
        y[i] = s * inv[i];
    }
    for (i = N - 1; i >= 0; i--) {
        double s = y[i];
        for (k = i + 1; k < N; k++) s = s - l[k][i] * x[k];
        x[i] = s * inv[i];
    }
    return 0;
}

/* The tool point (Elfin3Arm.forward_kinematics(q) over Elfin3Arm.link_poses(q)): kernels.matmul3 sums from 0 as Python's
 * sum() does (Python 3.12 and later sum floats with compensation: there x, y, z agree to rounding). */
static void matmul3(const double a[3][3], const double b[3][3], double out[3][3])
{
    int r, c;
    for (r = 0; r < 3; r++)
        for (c = 0; c < 3; c++) out[r][c] = 0.0 + a[r][0] * b[0][c] + a[r][1] * b[1][c] + a[r][2] * b[2][c];
}

void arm_tool(const double (*origin)[3], const double *tool, const double *q, double *p)
{
    double rot[3][3] = {{1.0, 0.0, 0.0}, {0.0, 1.0, 0.0}, {0.0, 0.0, 1.0}};
    double at[3] = {0.0, 0.0, 0.0};
    int i, r;

    for (i = 0; i < N; i++) {
        double fixed[3][3], rz[3][3], tmp[3][3], offset[3];
        double c = cos(q[i]), s = sin(q[i]);
        for (r = 0; r < 3; r++) {
            fixed[r][0] = R0[i][3 * r];
            fixed[r][1] = R0[i][3 * r + 1];
            fixed[r][2] = R0[i][3 * r + 2];
            offset[r] = rot[r][0] * origin[i][0] + rot[r][1] * origin[i][1] + rot[r][2] * origin[i][2];
        }
        for (r = 0; r < 3; r++) at[r] = at[r] + offset[r];
        if (PRISMATIC[i]) {     /* slide along the new z */
            matmul3((const double (*)[3])rot, (const double (*)[3])fixed, tmp);
            memcpy(rot, tmp, sizeof rot);
            for (r = 0; r < 3; r++) at[r] = at[r] + rot[r][2] * q[i];
            continue;
        }
        rz[0][0] = c;
        rz[0][1] = -s;
        rz[0][2] = 0.0;
        rz[1][0] = s;
        rz[1][1] = c;
        rz[1][2] = 0.0;
        rz[2][0] = 0.0;
        rz[2][1] = 0.0;
        rz[2][2] = 1.0;
        matmul3((const double (*)[3])rot, (const double (*)[3])fixed, tmp);
        matmul3((const double (*)[3])tmp, (const double (*)[3])rz, rot);
    }
    for (r = 0; r < 3; r++) p[r] = at[r] + (rot[r][0] * tool[0] + rot[r][1] * tool[1] + rot[r][2] * tool[2]);
}

/* The engine's dynamics for arm_probe.c (tests and benchmarks; hidden in an FMU). */
const double *const ARM_LINK_TABLE[ARM_JOINTS] = ARM_LINK_POINTERS;

void arm_mass_matrix(const double *const links[N], const double *rotor, const double *q, double mass[N][N])
{
    double rot[N][9], off[N][3];
    arm_frames(ARM_ORIGIN, q, rot, off);
    arm_crba(links, rotor, rot, off, mass);
}

void arm_bias(const double *const links[N], const double *rotor, const double *q, const double *dq,
              const double *ddq, double gravity, double *tau)
{
    double rot[N][9], off[N][3];
    arm_frames(ARM_ORIGIN, q, rot, off);
    arm_rnea(links, rotor, rot, off, dq, ddq, gravity, tau);
}

int arm_forward_dynamics(const double *const links[N], const double *rotor, const double *q, const double *dq,
                         const double *tau, double gravity, double *ddq)
{
    static const double zero[N];
    double rot[N][9], off[N][3], bias[N], rhs[N], mass[N][N];
    int i;
    arm_frames(ARM_ORIGIN, q, rot, off);
    arm_rnea(links, rotor, rot, off, dq, zero, gravity, bias);
    for (i = 0; i < N; i++) rhs[i] = tau[i] - bias[i];
    arm_crba(links, rotor, rot, off, mass);
    return arm_solve_spd(mass, rhs, ddq);
}

void arm_tool_position(const double *q, double *p)
{
    arm_tool(ARM_ORIGIN, ARM_TOOL, q, p);
}

