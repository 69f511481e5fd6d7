"""Pure kinematic and dynamic kernels of a six-joint serial chain, on plain Python floats.

Nothing here holds state: the arm (:mod:`.arm`) precomputes its constant
figures once and passes them in.  The chain's constants are

* ``fixed_rows``: per joint, the fixed rotation ``R0`` of its frame in the
  parent link, rows first, as a 9-tuple;
* ``offsets``: per joint, the origin of its frame in the parent link (m), and
  ``has_offset``: whether that origin is non-zero (skips work on the hot path);
* ``links``: per link, ``(m, h, I_O)`` = mass, first moment ``m c`` and inertia
  about the link origin, as the 10-tuple of :func:`inertia_about_origin`;
* ``rotor``: per joint, the reflected rotor inertia added to ``M``'s diagonal.

Numerics.  ``M`` comes from the composite-rigid-body algorithm (:func:`crba`)
and ``C q' + G`` from one recursive Newton-Euler pass (:func:`rnea`), both in
link coordinates on plain Python floats (numpy's per-call overhead dominates
at this size); the acceleration is solved with a small Cholesky factorisation
(:func:`solve_spd`) of the symmetric positive definite ``M + diag(Jr)``.
"""
from __future__ import annotations

import math
from typing import Sequence

from .params import N_JOINTS, QUARTER_TURN

__all__ = ["rpy_matrix", "matmul3", "matvec3", "rot_z", "inertia_about_origin", "add_point_mass",
           "link_rotations", "rnea", "crba", "solve_spd"]


def _cos_sin(angle: float) -> tuple[float, float]:
    """cos and sin, exact (0, +-1) at multiples of pi/2."""
    turns = round(angle / QUARTER_TURN)
    if angle == turns * QUARTER_TURN:
        return ((1.0, 0.0), (0.0, 1.0), (-1.0, 0.0), (0.0, -1.0))[turns % 4]
    return math.cos(angle), math.sin(angle)


def rpy_matrix(rpy: Sequence[float]) -> tuple[tuple[float, float, float], ...]:
    """URDF fixed-axis rotation ``R = Rz(yaw) Ry(pitch) Rx(roll)``.

    Parameters
    ----------
    rpy : sequence of 3 floats
        ``(roll, pitch, yaw)`` in rad.  Exact multiples of pi/2 give exact
        entries 0 and +-1.

    Returns
    -------
    tuple of 3 row tuples
        The rotation matrix, rows first.
    """
    cr, sr = _cos_sin(rpy[0])
    cp, sp = _cos_sin(rpy[1])
    cy, sy = _cos_sin(rpy[2])
    return ((cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr),
            (sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr),
            (-sp, cp * sr, cp * cr))


def matmul3(a, b):
    return tuple(tuple(sum(a[r][k] * b[k][c] for k in range(3)) for c in range(3)) for r in range(3))


def matvec3(a, v):
    return tuple(a[r][0] * v[0] + a[r][1] * v[1] + a[r][2] * v[2] for r in range(3))


def rot_z(angle: float):
    c, s = math.cos(angle), math.sin(angle)
    return ((c, -s, 0.0), (s, c, 0.0), (0.0, 0.0, 1.0))


def inertia_about_origin(mass, com, inertia_com):
    """(m, h = m c, I_O) with I_O = I_c + m (|c|^2 E - c c^T), entries (xx, yy, zz, xy, xz, yz)."""
    ixx, ixy, ixz, iyy, iyz, izz = inertia_com
    cx, cy, cz = com
    return (mass, mass * cx, mass * cy, mass * cz,
            ixx + mass * (cy * cy + cz * cz),
            iyy + mass * (cx * cx + cz * cz),
            izz + mass * (cx * cx + cy * cy),
            ixy - mass * cx * cy,
            ixz - mass * cx * cz,
            iyz - mass * cy * cz)


def add_point_mass(inertial, mass, point):
    """Add a point mass at ``point`` to an (m, h, I_O) tuple."""
    m, hx, hy, hz, ixx, iyy, izz, ixy, ixz, iyz = inertial
    px, py, pz = point
    return (m + mass, hx + mass * px, hy + mass * py, hz + mass * pz,
            ixx + mass * (py * py + pz * pz), iyy + mass * (px * px + pz * pz),
            izz + mass * (px * px + py * py),
            ixy - mass * px * py, ixz - mass * px * pz, iyz - mass * py * pz)


def link_rotations(fixed_rows, q: Sequence[float]) -> list[tuple[float, ...]]:
    """Rows-first R_i = R0_i Rz(q_i) (link i axes in its parent) as 9-tuples."""
    cos, sin = math.cos, math.sin
    out = []
    for (b00, b01, b02, b10, b11, b12, b20, b21, b22), angle in zip(fixed_rows, q):
        c, s = cos(angle), sin(angle)
        out.append((c * b00 + s * b01, c * b01 - s * b00, b02,
                    c * b10 + s * b11, c * b11 - s * b10, b12,
                    c * b20 + s * b21, c * b21 - s * b20, b22))
    return out


def rnea(links, offsets, has_offset, rotor, rotations, dq, ddq, gravity) -> list[float]:
    """Recursive Newton-Euler in link coordinates, moments about the link origins.

    Gravity enters as an upward acceleration of the base.  Returns
    ``(M + diag(Jr)) ddq + C dq + G``.
    """
    wx = wy = wz = dwx = dwy = dwz = 0.0
    ax, ay, az = 0.0, 0.0, gravity
    forces = []
    for i in range(N_JOINTS):
        a00, a01, a02, a10, a11, a12, a20, a21, a22 = rotations[i]
        if has_offset[i]:
            px, py, pz = offsets[i]
            cx, cy, cz = wy * pz - wz * py, wz * px - wx * pz, wx * py - wy * px
            bx = ax + dwy * pz - dwz * py + wy * cz - wz * cy
            by = ay + dwz * px - dwx * pz + wz * cx - wx * cz
            bz = az + dwx * py - dwy * px + wx * cy - wy * cx
        else:
            bx, by, bz = ax, ay, az
        ax = a00 * bx + a10 * by + a20 * bz
        ay = a01 * bx + a11 * by + a21 * bz
        az = a02 * bx + a12 * by + a22 * bz
        ux = a00 * wx + a10 * wy + a20 * wz
        uy = a01 * wx + a11 * wy + a21 * wz
        uz = a02 * wx + a12 * wy + a22 * wz
        v = dq[i]
        ex = a00 * dwx + a10 * dwy + a20 * dwz + uy * v
        ey = a01 * dwx + a11 * dwy + a21 * dwz - ux * v
        dwz = a02 * dwx + a12 * dwy + a22 * dwz + ddq[i]
        dwx, dwy = ex, ey
        wx, wy, wz = ux, uy, uz + v
        m, hx, hy, hz, ixx, iyy, izz, ixy, ixz, iyz = links[i]
        # force m a_com = m a + dw x h + w x (w x h)
        cx, cy, cz = wy * hz - wz * hy, wz * hx - wx * hz, wx * hy - wy * hx
        fx = m * ax + dwy * hz - dwz * hy + wy * cz - wz * cy
        fy = m * ay + dwz * hx - dwx * hz + wz * cx - wx * cz
        fz = m * az + dwx * hy - dwy * hx + wx * cy - wy * cx
        # moment about the origin I dw + w x (I w) + h x a
        lx = ixx * wx + ixy * wy + ixz * wz
        ly = ixy * wx + iyy * wy + iyz * wz
        lz = ixz * wx + iyz * wy + izz * wz
        forces.append((fx, fy, fz,
                       ixx * dwx + ixy * dwy + ixz * dwz + wy * lz - wz * ly + hy * az - hz * ay,
                       ixy * dwx + iyy * dwy + iyz * dwz + wz * lx - wx * lz + hz * ax - hx * az,
                       ixz * dwx + iyz * dwy + izz * dwz + wx * ly - wy * lx + hx * ay - hy * ax))
    tau = [0.0] * N_JOINTS
    last = N_JOINTS - 1
    fx, fy, fz, nx, ny, nz = forces[last]
    tau[last] = nz + rotor[last] * ddq[last]
    for i in range(last - 1, -1, -1):
        a00, a01, a02, a10, a11, a12, a20, a21, a22 = rotations[i + 1]
        px, py, pz = offsets[i + 1]
        gx = a00 * fx + a01 * fy + a02 * fz
        gy = a10 * fx + a11 * fy + a12 * fz
        gz = a20 * fx + a21 * fy + a22 * fz
        lx, ly, lz, mx, my, mz = forces[i]
        nx, ny, nz = (mx + a00 * nx + a01 * ny + a02 * nz + py * gz - pz * gy,
                      my + a10 * nx + a11 * ny + a12 * nz + pz * gx - px * gz,
                      mz + a20 * nx + a21 * ny + a22 * nz + px * gy - py * gx)
        fx, fy, fz = lx + gx, ly + gy, lz + gz
        tau[i] = nz + rotor[i] * ddq[i]
    return tau


def crba(links, offsets, has_offset, rotor, rotations) -> list[list[float]]:
    """Composite-rigid-body algorithm in link coordinates; returns ``M + diag(Jr)``.

    One sweep from the tool to the base.  At frame ``i`` the composite
    body of links i..6 is formed (mass, first moment and inertia about
    origin i), and the spatial forces ``(f, n)`` that unit motions of the
    joints j >= i produce on their composites are carried into frame i:
    ``M_ij = n_z``.  Frame 1 needs only ``n_z``.
    """
    n = N_JOINTS
    mass = [[0.0] * n for _ in range(n)]
    comp = links[n - 1]
    cm, chx, chy, chz, cxx, cyy, czz, cxy, cxz, cyz = comp
    mass[n - 1][n - 1] = czz + rotor[n - 1]
    # joint motion s = (z, 0) at the origin: n = I_O z, f = z x h
    pending = [(-chy, chx, 0.0, cxz, cyz, czz)]
    for i in range(n - 2, -1, -1):
        a00, a01, a02, a10, a11, a12, a20, a21, a22 = rotations[i + 1]
        offset = has_offset[i + 1]
        px, py, pz = offsets[i + 1]
        row = mass[i]
        if i:
            moved = []
            for j, (fx, fy, fz, nx, ny, nz) in enumerate(pending, i + 1):
                gx = a00 * fx + a01 * fy + a02 * fz
                gy = a10 * fx + a11 * fy + a12 * fz
                gz = a20 * fx + a21 * fy + a22 * fz
                ex = a00 * nx + a01 * ny + a02 * nz
                ey = a10 * nx + a11 * ny + a12 * nz
                ez = a20 * nx + a21 * ny + a22 * nz
                if offset:
                    ex += py * gz - pz * gy
                    ey += pz * gx - px * gz
                    ez += px * gy - py * gx
                moved.append((gx, gy, gz, ex, ey, ez))
                row[j] = mass[j][i] = ez
            pending = moved
        else:
            for j, (fx, fy, fz, nx, ny, nz) in enumerate(pending, 1):
                ez = a20 * nx + a21 * ny + a22 * nz
                if offset:
                    ez += px * (a10 * fx + a11 * fy + a12 * fz) - py * (a00 * fx + a01 * fy + a02 * fz)
                row[j] = mass[j][0] = ez
        # the child composite (about its origin p, child axes) into this frame
        hx = a00 * chx + a01 * chy + a02 * chz
        hy = a10 * chx + a11 * chy + a12 * chz
        hz = a20 * chx + a21 * chy + a22 * chz
        t00 = a00 * cxx + a01 * cxy + a02 * cxz
        t01 = a00 * cxy + a01 * cyy + a02 * cyz
        t02 = a00 * cxz + a01 * cyz + a02 * czz
        t10 = a10 * cxx + a11 * cxy + a12 * cxz
        t11 = a10 * cxy + a11 * cyy + a12 * cyz
        t12 = a10 * cxz + a11 * cyz + a12 * czz
        t20 = a20 * cxx + a21 * cxy + a22 * cxz
        t21 = a20 * cxy + a21 * cyy + a22 * cyz
        t22 = a20 * cxz + a21 * cyz + a22 * czz
        jxx = t00 * a00 + t01 * a01 + t02 * a02
        jyy = t10 * a10 + t11 * a11 + t12 * a12
        jzz = t20 * a20 + t21 * a21 + t22 * a22
        jxy = t00 * a10 + t01 * a11 + t02 * a12
        jxz = t00 * a20 + t01 * a21 + t02 * a22
        jyz = t10 * a20 + t11 * a21 + t12 * a22
        if offset:
            # move the reference point from the child origin p to this origin:
            # I_A = I_B + (2 h.p - m|p|^2) E - h p^T - p h^T + m p p^T, h about A
            hx += cm * px
            hy += cm * py
            hz += cm * pz
            s = 2.0 * (hx * px + hy * py + hz * pz) - cm * (px * px + py * py + pz * pz)
            jxx += s - 2.0 * hx * px + cm * px * px
            jyy += s - 2.0 * hy * py + cm * py * py
            jzz += s - 2.0 * hz * pz + cm * pz * pz
            jxy += cm * px * py - hx * py - px * hy
            jxz += cm * px * pz - hx * pz - px * hz
            jyz += cm * py * pz - hy * pz - py * hz
        m, ohx, ohy, ohz, oxx, oyy, ozz, oxy, oxz, oyz = links[i]
        cm, chx, chy, chz = m + cm, ohx + hx, ohy + hy, ohz + hz
        cxx, cyy, czz, cxy, cxz, cyz = oxx + jxx, oyy + jyy, ozz + jzz, oxy + jxy, oxz + jxz, oyz + jyz
        row[i] = czz + rotor[i]
        pending.insert(0, (-chy, chx, 0.0, cxz, cyz, czz))
    return mass


def solve_spd(matrix: Sequence[Sequence[float]], rhs: Sequence[float]) -> list[float]:
    """Solve ``matrix x = rhs`` for a symmetric positive definite 6x6 ``matrix``.

    Cholesky factorisation ``matrix = L L^T`` (lower triangle read) and two
    triangular solves, written out for n = ``N_JOINTS`` = 6: on plain floats
    the unrolled form is about five times faster than loops.

    Raises
    ------
    ValueError
        ``matrix`` is not positive definite.
    """
    sqrt = math.sqrt
    ((m00, _, _, _, _, _),
     (m10, m11, _, _, _, _),
     (m20, m21, m22, _, _, _),
     (m30, m31, m32, m33, _, _),
     (m40, m41, m42, m43, m44, _),
     (m50, m51, m52, m53, m54, m55)) = matrix
    d0 = m00
    if not d0 > 0.0:
        raise ValueError(f"mass matrix not positive definite (pivot 0 = {d0})")
    l00 = sqrt(d0)
    i0 = 1.0 / l00
    l10, l20, l30, l40, l50 = m10 * i0, m20 * i0, m30 * i0, m40 * i0, m50 * i0
    d1 = m11 - l10 * l10
    if not d1 > 0.0:
        raise ValueError(f"mass matrix not positive definite (pivot 1 = {d1})")
    i1 = 1.0 / sqrt(d1)
    l21 = (m21 - l20 * l10) * i1
    l31 = (m31 - l30 * l10) * i1
    l41 = (m41 - l40 * l10) * i1
    l51 = (m51 - l50 * l10) * i1
    d2 = m22 - l20 * l20 - l21 * l21
    if not d2 > 0.0:
        raise ValueError(f"mass matrix not positive definite (pivot 2 = {d2})")
    i2 = 1.0 / sqrt(d2)
    l32 = (m32 - l30 * l20 - l31 * l21) * i2
    l42 = (m42 - l40 * l20 - l41 * l21) * i2
    l52 = (m52 - l50 * l20 - l51 * l21) * i2
    d3 = m33 - l30 * l30 - l31 * l31 - l32 * l32
    if not d3 > 0.0:
        raise ValueError(f"mass matrix not positive definite (pivot 3 = {d3})")
    i3 = 1.0 / sqrt(d3)
    l43 = (m43 - l40 * l30 - l41 * l31 - l42 * l32) * i3
    l53 = (m53 - l50 * l30 - l51 * l31 - l52 * l32) * i3
    d4 = m44 - l40 * l40 - l41 * l41 - l42 * l42 - l43 * l43
    if not d4 > 0.0:
        raise ValueError(f"mass matrix not positive definite (pivot 4 = {d4})")
    i4 = 1.0 / sqrt(d4)
    l54 = (m54 - l50 * l40 - l51 * l41 - l52 * l42 - l53 * l43) * i4
    d5 = m55 - l50 * l50 - l51 * l51 - l52 * l52 - l53 * l53 - l54 * l54
    if not d5 > 0.0:
        raise ValueError(f"mass matrix not positive definite (pivot 5 = {d5})")
    i5 = 1.0 / sqrt(d5)
    b0, b1, b2, b3, b4, b5 = rhs
    y0 = b0 * i0
    y1 = (b1 - l10 * y0) * i1
    y2 = (b2 - l20 * y0 - l21 * y1) * i2
    y3 = (b3 - l30 * y0 - l31 * y1 - l32 * y2) * i3
    y4 = (b4 - l40 * y0 - l41 * y1 - l42 * y2 - l43 * y3) * i4
    y5 = (b5 - l50 * y0 - l51 * y1 - l52 * y2 - l53 * y3 - l54 * y4) * i5
    x5 = y5 * i5
    x4 = (y4 - l54 * x5) * i4
    x3 = (y3 - l43 * x4 - l53 * x5) * i3
    x2 = (y2 - l32 * x3 - l42 * x4 - l52 * x5) * i2
    x1 = (y1 - l21 * x2 - l31 * x3 - l41 * x4 - l51 * x5) * i1
    x0 = (y0 - l10 * x1 - l20 * x2 - l30 * x3 - l40 * x4 - l50 * x5) * i0
    return [x0, x1, x2, x3, x4, x5]
