"""pythonfmu adapter: the Elfin3 experiments' reference trajectories as an FMI 2.0 co-simulation FMU.

So that another tool can drive a controller FMU with the paper's references.
Outputs ``q_ref[i]``, ``dq_ref[i]``, ``ddq_ref[i]`` (i = 1..6) and the desired
tool point ``x_d``, ``y_d``, ``z_d``, at the end time of each step (at the
start time after initialisation).  Parameter ``trajectory``:

* 0: the two-link study's Section 4 reference (1 - exp(-0.05 t)) sin(pi t) on every joint (connect as
  many joints as the controller has);
* 1: joint space, q_ref,i = start[i] + amplitude[i] (1 - cos(omega t)) (Cases 1-2);
* 3, 4, 5: the 100 mm Cartesian square of Case 3 (300 mm/s, 600 mm/s^2,
  4000 mm/s^3) or Cases 4-5 (doubled), S-curve sides, joints by inverse
  kinematics from the start pose ``start[i]``.

In a Gauss-Seidel master put this FMU after the controller it feeds, so the
controller at t reads the outputs computed at t.
"""
from __future__ import annotations

import math

from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability
from pythonfmu.default_experiment import DefaultExperiment

from ...references.cartesian import DEFAULT_START_POSE, CartesianSquareReference
from ..compat import CheckedAccess, StepContract, fail_initialisation, register
from ...references.kinematics import forward_kinematics
from ...references.trajectories import CosineReference, PaperTwoLinkReference

__all__ = ["ReferenceSlave", "REFERENCE_UNITS"]

N = 6
REFERENCE_UNITS = {"rad": dict(rad=1), "rad/s": dict(rad=1, s=-1), "rad/s2": dict(rad=1, s=-2), "m": dict(m=1),
                   "1": {}}
JOINT_TRAJECTORY = 1
PAPER_TRAJECTORY = 0
CARTESIAN_CASES = (3, 4, 5)
#: Case 1 defaults: joints 2 and 3 move by 0.0873 (1 - cos(pi t)).
DEFAULT_AMPLITUDE = (0.0, 0.0873, 0.0873, 0.0, 0.0, 0.0)


#: Physical range of each parameter (inclusive): a value outside is refused at initialisation.
PARAMETER_RANGES = {"trajectory": (0.0, 5.0), "omega": (0.0, 1e3), "start": (-1e3, 1e3), "amplitude": (-10.0, 10.0)}


class ReferenceSlave(CheckedAccess, Fmi2Slave):
    """Reference-trajectory FMU (see the module docstring)."""

    author = "pcvg-fmu"
    license = "MIT"
    version = "0.1.0"
    description = "Reference trajectories of the Elfin3 experiments (Chen et al. 2024, Cases 1-5)"
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=4.0, step_size=1e-3)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.fmu_meta = {}
        self.p = {"trajectory": float(JOINT_TRAJECTORY), "omega": math.pi}
        for i in range(N):
            self.p[f"start[{i + 1}]"] = float(DEFAULT_START_POSE[i])
            self.p[f"amplitude[{i + 1}]"] = float(DEFAULT_AMPLITUDE[i])
        self.y = {"q_ref": [0.0] * N, "dq_ref": [0.0] * N, "ddq_ref": [0.0] * N, "p_d": [0.0] * 3}
        self.ref = None
        self.t0 = 0.0
        self.contract = StepContract()
        descs = {"trajectory": ("1", "0: the two-link study's Section 4 reference on every joint; 1: joint cosine; "
                                     "3, 4, 5: Cartesian square of that case"),
                 "omega": ("rad/s", "angular frequency of the joint cosine"),
                 "start": ("rad", "start position (joint trajectory) or start pose (Cartesian square)"),
                 "amplitude": ("rad", "amplitude A of q_ref = start + A (1 - cos(omega t))")}
        for key in self.p:
            base, _, idx = key.partition("[")
            unit, desc = descs[base]
            self._add(key, Fmi2Causality.parameter, Fmi2Variability.fixed, unit,
                      desc + (f", joint {idx.rstrip(']')}" if idx else ""),
                      getter=(lambda k=key: self.p[k]), setter=(lambda v, k=key: self.p.__setitem__(k, float(v))),
                      start=self.p[key], bounds=PARAMETER_RANGES[base])
        params = list(self.p)
        for name, unit, desc in (("q_ref", "rad", "reference joint position"),
                                 ("dq_ref", "rad/s", "reference joint velocity"),
                                 ("ddq_ref", "rad/s2", "reference joint acceleration")):
            for i in range(N):
                self._add(f"{name}[{i + 1}]", Fmi2Causality.output, Fmi2Variability.continuous, unit,
                          f"{desc}, joint {i + 1}", getter=(lambda s=self.y[name], i=i: s[i]), deps=[],
                          init_deps=params)
        for k, axis in enumerate("xyz"):
            self._add(f"{axis}_d", Fmi2Causality.output, Fmi2Variability.continuous, "m",
                      f"desired tool point {axis} (base frame)", getter=(lambda k=k: self.y["p_d"][k]), deps=[],
                      init_deps=params)

    def _add(self, name, *args, **kwargs):
        register(self, name, *args, **kwargs)

    @property
    def initialised(self) -> bool:
        return self.ref is not None

    def setup_experiment(self, start_time, stop_time=None, tolerance=None):
        self.t0 = float(start_time or 0.0)
        self.contract.time = self.t0

    def _build(self):
        for key, value in self.p.items():
            lo, hi = PARAMETER_RANGES[key.partition("[")[0]]
            if not (math.isfinite(value) and lo <= value <= hi):
                raise ValueError(f"{key} = {value}: must be >= {lo:g} and <= {hi:g}")
        kind = self.p["trajectory"]
        start = [self.p[f"start[{i + 1}]"] for i in range(N)]
        if kind == PAPER_TRAJECTORY:
            self.cartesian = False
            return PaperTwoLinkReference(n_joints=N)
        if kind == JOINT_TRAJECTORY:
            self.cartesian = False
            return CosineReference(start, [self.p[f"amplitude[{i + 1}]"] for i in range(N)], self.p["omega"])
        if kind in CARTESIAN_CASES:
            self.cartesian = True
            return CartesianSquareReference.case(int(kind), start_pose=start)
        raise ValueError(f"trajectory = {kind}: must be 0 (Section 4), 1 (joint cosine) or 3, 4, 5 (Cartesian square "
                         "case)")

    def _publish(self, t) -> bool:
        """Outputs at ``t``; False (and the outputs unchanged) if any would not be finite."""
        previous = {k: list(v) for k, v in self.y.items()}
        try:
            self._evaluate(t)
        except (ArithmeticError, ValueError):
            pass
        if all(math.isfinite(v) for vs in self.y.values() for v in vs):
            return True
        for k, v in previous.items():
            self.y[k][:] = v
        return False

    def _evaluate(self, t):
        q, dq, ddq = self.ref.evaluate(t - self.t0)
        self.y["q_ref"][:], self.y["dq_ref"][:], self.y["ddq_ref"][:] = q, dq, ddq
        p = self.ref.cartesian(t - self.t0) if self.cartesian else forward_kinematics(q).tolist()
        self.y["p_d"][:] = [float(v) for v in p]

    def exit_initialization_mode(self):
        try:
            self.ref = self._build()
        except ValueError as exc:
            fail_initialisation(self, exc)
        self.contract.time = self.t0
        if not self._publish(self.t0):
            self.ref = None
            fail_initialisation(self, ValueError(f"the reference is not finite at t = {self.t0:g} s"))
        return True

    def do_step(self, current_time, step_size):
        from pythonfmu.enums import Fmi2Status

        if self.ref is None:
            self.log("doStep before a successful initialisation", Fmi2Status.error)
            return False
        refusal = self.contract.refusal(current_time, step_size)
        if refusal is not None:
            self.log(refusal, Fmi2Status.error)
            return False
        if not self._publish(current_time + step_size):
            self.log(f"the reference at t = {current_time + step_size:g} s is not finite: the step is refused "
                     "and the outputs keep their last finite values", Fmi2Status.error)
            return False
        self.contract.time = current_time + step_size
        return True

    def _get_fmu_state(self):
        return {"p": dict(self.p), "y": {k: list(v) for k, v in self.y.items()}, "t0": self.t0,
                "time": self.contract.time, "terminated": self.contract.terminated}

    def _set_fmu_state(self, state):
        self.p.update(state["p"])
        for k, v in state["y"].items():
            self.y[k][:] = v
        self.t0 = state["t0"]
        self.contract.time, self.contract.terminated = float(state["time"]), bool(state["terminated"])
        self.ref = self._build()
