"""Friction identification from constant-velocity joint runs (Section 5.2 of Chen et al., 2024).

The paper identifies the six parameters of the friction model, eq. (10),

    Ff(v) = g1 (tanh(g2 v) - tanh(g3 v)) + g4 tanh(g5 v) + g6 v,

in two steps: (i) the joint is driven at several constant velocities, the velocity is
taken by backward difference and a second-order Butterworth low-pass, and the steady
torque of each run gives one point of a friction-velocity map; (ii) g1..g6 are fitted
to the map by Differential Evolution (DE).  This package does both, end to end:

:mod:`.logs`
    the data records :class:`JointLog`, :class:`Segment`, :class:`FrictionMap`, their
    checks, and CSV input/output: ``read_joint_log`` / ``read_friction_map`` (``t, q,
    tau`` for one joint, ``t, q[N], tau[N]`` for several, or a prepared map ``velocity,
    friction``) and ``save_joint_log``.
:mod:`.filtering`
    ``estimate_velocity``: backward difference, then a zero-phase second-order
    Butterworth low-pass (forward-backward); the uniform sample period it needs.
:mod:`.segmentation`
    ``commanded_segments``: the constant-velocity segments of a log that carries its
    commanded speed ``v_ref`` (as ``pcvg experiment friction`` writes); ``detect_segments``:
    automatic detection of steady segments in a log without it; ``friction_map``: one map
    point per segment and direction, with the position-dependent torque (gravity, gear
    ripple) removed by forward/backward pairing averaged over position (default), a user
    model, or not at all.
:mod:`.fitting`
    ``fit_friction``: seeded, separable DE fit of eq. (10) to a map (DE over the three
    rates, the amplitudes by bounded least squares), in the search box
    :class:`ParameterBounds` (default ``DEFAULT_BOUNDS``); returns a frozen
    :class:`FitResult`.
:mod:`.plots`
    ``plot_friction_fit``: a Figure-6-like plot of map and fit (matplotlib on use).
:mod:`.pipeline`
    ``identify_friction``: CSV in, parameter JSON (and optionally the PNG) out; nothing
    is written unless every step succeeded.
:mod:`.synthetic`
    ``synthetic_friction_log``: a noisy, quantised, gravity-loaded test log from a known
    parameter set.
:mod:`.errors`
    every problem with the data raises :class:`IdentificationError` (a ``ValueError``)
    whose message names the problem.

The thresholds of each step (``SEGMENT_*``, ``PAIR_*``, ``DE_*``, ``MIN_SAMPLES``,
``MIN_SPEEDS``, ...) are constants of the module that uses them.

Units: t in s, q in rad, velocity in rad/s, tau and friction in N m.
"""
from .errors import IdentificationError
from .filtering import estimate_velocity
from .fitting import DEFAULT_BOUNDS, FitResult, ParameterBounds, fit_friction
from .logs import FrictionMap, JointLog, Segment, read_friction_map, read_joint_log, save_joint_log
from .pipeline import identify_friction
from .plots import plot_friction_fit
from .segmentation import commanded_segments, detect_segments, friction_map
from .synthetic import synthetic_friction_log

__all__ = [
    "IdentificationError",
    "JointLog",
    "Segment",
    "FrictionMap",
    "ParameterBounds",
    "FitResult",
    "DEFAULT_BOUNDS",
    "read_joint_log",
    "read_friction_map",
    "estimate_velocity",
    "detect_segments",
    "commanded_segments",
    "friction_map",
    "fit_friction",
    "identify_friction",
    "plot_friction_fit",
    "synthetic_friction_log",
    "save_joint_log",
]

