"""Build every FMU of the project into dist/fmus/ (``python -m build_scripts.build_fmus`` or ``pcvg build``).

Controller FMUs (pcvg_fmu side): PPC-VGFESO, ADRC and PID for each joint count.
Plant FMUs (plant_models side): the two-link arm.  Each FMU bundles its own
copy of the code it runs under a package name unique to that FMU and that
version of the sources.
"""
from __future__ import annotations

import argparse
import sys
from dataclasses import dataclass
from pathlib import Path

from . import fmu_tools

__all__ = ["ControllerSpec", "PlantSpec", "controller_specs", "plant_specs", "build_all", "main",
           "DEFAULT_OUT", "model_identifier"]

DEFAULT_OUT = Path("dist") / "fmus"
ROOT = Path(__file__).resolve().parent.parent

CONTROLLER_MODULES = ("friction.py", "params.py", "performance.py", "differentiator.py", "observer.py",
                      "controllers.py", "fmu_common.py", "fmu_slave.py")
PLANT_MODULES = {"two_link": ("friction.py", "integrators.py", "two_link.py", "fmu_base.py", "fmu_slave.py"),
                 "elfin3": ("friction.py", "integrators.py", "six_dof.py", "fmu_base.py", "fmu_slave_elfin3.py")}
#: Per plant: model identifier, slave module (without .py), slave class, units table, data files, title, summary.
PLANTS = {
    "two_link": ("TwoLinkArm", "fmu_slave", "TwoLinkSlave", "PLANT_UNITS", (), "Two-link arm plant",
                 "The planar two-link arm of Chen et al. 2024, Section 4, as an FMI 2.0 co-simulation FMU "
                 "(plant_models): inputs tau, tau_ext; outputs q, dq, ddq."),
    "elfin3": ("Elfin3Arm", "fmu_slave_elfin3", "Elfin3Slave", "ELFIN3_UNITS", ("data/elfin3.json",),
               "Elfin3 six-joint arm plant",
               "The six-joint Han's Robot Elfin3 arm (kinematic and inertial figures from the vendor's URDF) as an "
               "FMI 2.0 co-simulation FMU (plant_models): inputs tau, tau_ext; outputs q, dq and the tool point "
               "x, y, z."),
}
KIND_IDS = {"ppc_vgfeso": "PpcVgfeso", "adrc": "Adrc", "pid": "Pid"}
KIND_TITLES = {"ppc_vgfeso": "PPC-VGFESO", "adrc": "ADRC", "pid": "PID"}

EQUATIONS = {
    "ppc_vgfeso": """Per joint, sampled every sample_period (zero-order hold), e = q - q_ref:
  mu(t) = (mu0 - mu_inf) exp(-l t) + mu_inf                                  (5)
  -rho1 mu < e < rho2 mu ;  z = 0.5 ln((lam + rho1)/(rho2 - lam)), lam = e/mu  (4), (8)
  r = (1/(2 mu)) [1/(lam + rho1) - 1/(lam - rho2)]                          (9)
  alpha1 = -k1 z r + dq_ref + e mu'/mu                                       (21)
  alpha1' estimated by Han's discrete tracking differentiator, bound R      (25)
  tau = sat( (-x3h + alpha1'_hat - z r - k2 (x2h - alpha1)) / b0 + Ff(x2h) ) (26)
  VGFESO, omega(t) = omega0 + (omegaT - omega0)(t/tL)^3 (t <= tL):           (14)
    x1h' = x2h + 3 omega (q - x1h)
    x2h' = x3h + 3 omega^2 (q - x1h) - b0 Ff(x2h) + b0 tau
    x3h' = omega^3 (q - x1h)                                                (15)
  Ff(v) = g1 (tanh(g2 v) - tanh(g3 v)) + g4 tanh(g5 v) + g6 v               (10)""",
    "adrc": """Per joint, sampled every sample_period (zero-order hold):
  u = [kp (q_ref - x1h) + kv (dq_ref - x2h) + ddq_ref - x3h] / b0, tau = sat(u)   (34)
  LESO (15) without friction model, bandwidth omega(t) of (14) (constant when tL = 0)""",
    "pid": """Per joint, sampled every sample_period (zero-order hold), e = q - q_ref:
  u = -(kp e + ki sum(e) Ts + kd de),  de = backward difference of e (optionally low-passed), tau = sat(u)""",
    "two_link": """M(q) ddq + C(q, dq) dq + G(q) + F(dq) = sat(tau) + tau_d(t) + tau_ext      (1)
  M, C, G of the planar two-link arm (Chen et al. 2024, Table 1), angles from the horizontal
  F(v) = s (tanh(a v) - tanh(b v)) + c tanh(k v) + d v per joint
  tau_d,i(t) = sum_k disturbance_amplitude[i,k] sin(disturbance_frequency[i,k] t)
  m2 steps to m2_after_step at payload_step_time; RK4 with substeps <= max_substep""",
    "reference": """trajectory = 1: q_ref,i(t) = start_i + amplitude_i (1 - cos(omega t))
  trajectory = 3, 4, 5: 100 mm square in a horizontal plane from the tool point of the start pose, each side a
  seven-phase jerk-limited S-curve (Case 3: 0.3 m/s, 0.6 m/s^2, 4 m/s^3; Cases 4-5: 0.6, 1.2, 8);
  joints 1-3 by inverse kinematics (wrist held), dq_ref = J^-1 p_d', ddq_ref = J^-1 (p_d'' - J' dq_ref)""",
    "elfin3": """(M(q) + diag(gear^2 J_rotor)) ddq + C(q, dq) dq + G(q) = sat(tau) - F(dq) + tau_ext
  M by the composite-rigid-body algorithm, C dq + G by recursive Newton-Euler (URDF frames of the Elfin3)
  F(v) = s (tanh(a v) - tanh(b v)) + c tanh(k v) + d v per joint
  payload: point mass at the tool point (tool_offset_z along joint 6), optional step at payload_step_time
  q output rounded to 2 pi / (encoder counts x gear) when quantise_encoder = 1; RK4 substeps <= max_substep""",
}


def model_identifier(kind: str, n_joints: int) -> str:
    return f"Pcvg{KIND_IDS[kind]}{n_joints}"


@dataclass(frozen=True)
class ControllerSpec:
    """A controller FMU: ``kind`` for ``n_joints``, with optional baked-in start values (name -> value)."""

    kind: str
    n_joints: int
    start_values: tuple = ()

    @property
    def model_identifier(self) -> str:
        return model_identifier(self.kind, self.n_joints)

    def build(self, out: Path) -> Path:
        import hashlib
        import json

        src = ROOT / "pcvg_fmu"
        values = dict(self.start_values)
        digest = fmu_tools.source_digest([src / m for m in CONTROLLER_MODULES])
        if values:
            digest = hashlib.sha256((digest + json.dumps(values, sort_keys=True)).encode()).hexdigest()[:8]
        pkg = f"pcvgcore_{self.model_identifier.lower()}_{digest}"
        source = (f'"""FMU entry point: {KIND_TITLES[self.kind]} for {self.n_joints} joints (generated)."""\n'
                  f"from {pkg}.fmu_slave import ControllerSlave as _Base\n\n\n"
                  f"class {self.model_identifier}(_Base):\n"
                  f"    KIND = {self.kind!r}\n    N_JOINTS = {self.n_joints}\n")
        from pcvg_fmu.fmu_slave import UNITS

        extra = {"start_values.json": json.dumps(values, indent=1)} if values else {}
        return _build(self.model_identifier, source, src, CONTROLLER_MODULES, pkg, out, UNITS,
                      f"{KIND_TITLES[self.kind]} controller, {self.n_joints} joints",
                      "Joint controller of Chen et al., Symmetry 2024, 16(4), 423, as an FMI 2.0 co-simulation "
                      "FMU (pcvg-fmu). Inputs: measured q and the reference q_ref, dq_ref, ddq_ref; output: the "
                      "saturated torque tau. Start values: " + (
                          "the gains tuned for the simulated six-joint Elfin3 (pcvg_fmu.elfin)."
                          if self.n_joints == ELFIN_JOINTS else "the paper's Section 4 case (two-link arm)."),
                      EQUATIONS[self.kind], extra)


@dataclass(frozen=True)
class PlantSpec:
    """A plant FMU from plant_models: ``"two_link"`` or ``"elfin3"``."""

    name: str = "two_link"

    @property
    def model_identifier(self) -> str:
        return PLANTS[self.name][0]

    def build(self, out: Path) -> Path:
        import importlib

        mid, module, cls, units_name, data_files, title, summary = PLANTS[self.name]
        src = ROOT / "plant_models"
        modules = PLANT_MODULES[self.name]
        digest = fmu_tools.source_digest([src / m for m in modules + data_files])
        pkg = f"plantmodels_{mid.lower()}_{digest}"
        source = (f'"""FMU entry point: plant {self.name} (generated)."""\n'
                  f"from {pkg}.{module} import {cls} as _Base\n\n\n"
                  f"class {mid}(_Base):\n    pass\n")
        units = getattr(importlib.import_module(f"plant_models.{module}"), units_name)
        return fmu_tools.build_fmu(mid, source, src, modules, pkg, out, units, title, summary,
                                   EQUATIONS[self.name], extra_files=data_files)


REFERENCE_MODULES = ("trajectories.py", "kinematics.py", "cartesian.py", "fmu_common.py", "reference_slave.py")


@dataclass(frozen=True)
class ReferenceSpec:
    """The reference-trajectory FMU of the Elfin3 experiments (pcvg_fmu side)."""

    model_identifier: str = "PcvgElfinReference"

    def build(self, out: Path) -> Path:
        from pcvg_fmu.reference_slave import REFERENCE_UNITS

        src = ROOT / "pcvg_fmu"
        data = ("data/elfin3.json",)
        digest = fmu_tools.source_digest([src / m for m in REFERENCE_MODULES + data])
        pkg = f"pcvgref_{self.model_identifier.lower()}_{digest}"
        source = (f'"""FMU entry point: Elfin3 reference trajectories (generated)."""\n'
                  f"from {pkg}.reference_slave import ReferenceSlave as _Base\n\n\n"
                  f"class {self.model_identifier}(_Base):\n    pass\n")
        return fmu_tools.build_fmu(self.model_identifier, source, src, REFERENCE_MODULES, pkg, out, REFERENCE_UNITS,
                                   "Elfin3 reference trajectories",
                                   "Reference trajectories of the paper's Elfin3 experiments (Cases 1-5) as an FMI 2.0 "
                                   "co-simulation FMU: outputs q_ref, dq_ref, ddq_ref for six joints and the desired "
                                   "tool point.", EQUATIONS["reference"], extra_files=data)


def _build(mid, source, src, modules, pkg, out, units, title, summary, equations, extra=None) -> Path:
    return fmu_tools.build_fmu(mid, source, src, modules, pkg, out, units, title, summary, equations,
                               generated_files=extra or {})


def controller_specs(joints=(2, 6), kinds=tuple(KIND_IDS), start_values=None) -> list[ControllerSpec]:
    """Specs for ``kinds`` x ``joints``; ``start_values(kind, n)`` gives baked-in start values (or None)."""
    return [ControllerSpec(k, n, tuple(sorted((start_values(k, n) or {}).items())) if start_values else ())
            for n in joints for k in kinds]


def plant_specs() -> list[PlantSpec]:
    return [PlantSpec(name) for name in PLANTS]


#: Joint count of the Elfin3 FMUs, whose start values are the gains tuned for that arm.
ELFIN_JOINTS = 6


def default_start_values(kind: str, n_joints: int, friction=None, friction_joint=None) -> dict:
    """Start values baked into a controller FMU beyond the parameter defaults.

    Six-joint FMUs start with the gains tuned for the simulated Elfin3
    (:func:`pcvg_fmu.elfin.elfin_controller_params`); a friction file
    (``pcvg identify-friction``) sets the PPC-VGFESO's friction model.
    """
    values = {}
    if n_joints == ELFIN_JOINTS:
        from pcvg_fmu.elfin import elfin_controller_params
        from pcvg_fmu.params import flat_params

        values.update(flat_params(elfin_controller_params()[kind]))
    if friction is not None and kind == "ppc_vgfeso":
        from pcvg_fmu.fmu_study import friction_start_values

        values.update(friction_start_values(friction, n_joints, friction_joint))
    return values


def build_all(out=DEFAULT_OUT, joints=(2, 6), kinds=tuple(KIND_IDS), plants=True, progress=None,
              friction=None, friction_joint=None) -> list[Path]:
    """Build the controller FMUs for ``joints`` x ``kinds`` and the plant FMUs into ``out``.

    ``friction``: a friction parameters JSON (``pcvg identify-friction``) whose
    values become the friction start values of the PPC-VGFESO FMUs.
    """
    out = Path(out)
    specs = controller_specs(joints, kinds, lambda kind, n: default_start_values(kind, n, friction, friction_joint))
    specs += plant_specs() + [ReferenceSpec()] if plants else []
    built = []
    for k, spec in enumerate(specs, start=1):
        if progress:
            progress(k, len(specs), spec.model_identifier)
        built.append(spec.build(out))
    return built


def _print_progress(k, total, name):
    print(f"[{k}/{total}] building {name}.fmu", file=sys.stderr, flush=True)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description="Build every FMU of pcvg-fmu")
    parser.add_argument("--joints", type=int, nargs="+", default=[2, 6], help="joint counts of the controller FMUs")
    parser.add_argument("--out", default=str(DEFAULT_OUT), help="output folder (default dist/fmus)")
    parser.add_argument("--friction", help="friction parameters JSON for the PPC-VGFESO FMUs' start values")
    parser.add_argument("--friction-joint", type=int, help="joint of a one-joint friction file")
    args = parser.parse_args(argv)
    for path in build_all(args.out, tuple(args.joints), progress=_print_progress, friction=args.friction,
                          friction_joint=args.friction_joint):
        print(path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
