"""Theorem 1 diagnostic: the sufficient bandwidth bound omega >= 4 c ||P||.

The scaled estimation error eta_j = x~_j / omega^(j-1) obeys (17)

    eta' = omega A eta + (omega'/omega) B eta + C h/omega^2 + D F~f/omega,
    A = [[-3, 1, 0], [-3, 0, 1], [-1, 0, 0]],  B = diag(0, 1, 2).

The paper asks for P > 0 with A^T P + P A <= -I and B^T P + P B >= 0 (19).
The two cannot hold together (B^T P + P B >= 0 forces P12 = P13 = 0, and then
A^T P + P A is never negative definite), so this diagnostic solves
A^T P + P A = -I alone, which covers t > tL, where omega is constant and the B
term vanishes.  c is the Lipschitz constant of the friction model (20).
"""
from __future__ import annotations

import numpy as np

__all__ = ["ESO_ERROR_MATRIX", "lyapunov_matrix", "theorem1_diagnostic"]

#: A of eq. (18): the scaled error dynamics of a third-order ESO with poles at -omega.
ESO_ERROR_MATRIX = np.array([[-3.0, 1.0, 0.0], [-3.0, 0.0, 1.0], [-1.0, 0.0, 0.0]])


def lyapunov_matrix() -> np.ndarray:
    """P solving A^T P + P A = -I (scipy), symmetric positive definite."""
    from scipy.linalg import solve_continuous_lyapunov

    A = ESO_ERROR_MATRIX
    P = solve_continuous_lyapunov(A.T, -np.eye(3))
    return 0.5 * (P + P.T)


def theorem1_diagnostic(params) -> dict:
    """The bound 4 c ||P|| per joint beside omegaT, for PPC or observer parameters.

    Returns a dict with ``P_norm``, ``c`` (per joint), ``bound`` (per joint),
    ``omegaT``, ``satisfied`` (per joint) and a ``note`` on its scope.
    """
    P = lyapunov_matrix()
    p_norm = float(np.linalg.norm(P, 2))
    fr = getattr(params, "friction", None)
    n = params.n_joints
    c = fr.lipschitz_constant() if fr is not None else np.zeros(n)
    bound = 4.0 * c * p_norm
    omega = np.asarray(params.omegaT, dtype=float)
    return {"P_norm": p_norm, "c": [float(v) for v in c], "bound": [float(v) for v in bound],
            "omegaT": [float(v) for v in omega], "satisfied": [bool(v) for v in omega >= bound],
            "note": ("sufficient, very conservative condition of Theorem 1, with P from A^T P + P A = -I; "
                     "it covers t > tL only (the paper's pair of conditions (19) cannot hold together)")}
