"""One spec per plant FMU: what a build bundles, how it names the FMU, and what it documents.

The build (build_scripts) reads :data:`PLANTS`.  For each spec it copies every
file of ``modules`` and ``data_files`` (paths relative to ``plant_models/``)
to the same relative path inside a package of a name unique to that FMU and
source version, writes empty stub ``__init__.py`` files for that package and
its sub-folders, and generates the FMU's entry module: a class named
``model_identifier`` deriving from ``slave`` ("module path relative to
plant_models:class name").  The bundled modules therefore import each other
with explicit relative imports of the module files, never through an
``__init__``.

This module needs neither pythonfmu nor the plants: it only describes them.
"""
from __future__ import annotations

from dataclasses import dataclass

from .units import ARM_UNITS, ELFIN3_UNITS, TWO_LINK_UNITS

__all__ = ["PlantFmuSpec", "PLANTS", "arm_spec"]


@dataclass(frozen=True)
class PlantFmuSpec:
    name: str                 # "two_link", "elfin3"
    model_identifier: str     # "TwoLinkArm", "Elfin3Arm"
    slave: str                # "fmi.two_link:TwoLinkSlave": module path relative to plant_models, colon, class
    modules: tuple[str, ...]  # files to bundle, paths relative to plant_models/
    data_files: tuple[str, ...]   # e.g. ("data/elfin3.json",)
    units: dict               # unit name -> SI base-unit exponents, e.g. {"N.m": dict(kg=1, m=2, s=-2)}
    title: str
    summary: str
    equations: str            # plain text, for the FMU's documentation

    def resource_files(self) -> dict:
        """File name -> text of what the FMU carries in ``resources/``: the drive presets."""
        from ..drive_presets import FILE_NAME, presets_json

        return {FILE_NAME: presets_json(self.name)}


DRIVE_EQUATIONS = """
Drive imperfections (plant_models.drive; every one off at its default):
  q, dq outputs = the measurement of measurement_latency steps ago (q_link: the true link position now)
  measurement: angle at the encoder (link; motor if encoder_side = 1 and the joint is elastic)
    -> + encoder_noise[i] N(0, 1) (splitmix64 + Box-Muller from noise_seed){quantise}
  tau_ripple,i = ripple_amplitude[i] sin(ripple_order[i] theta_i + ripple_phase[i]), added to sat(tau_i)
  elastic joint (gear_stiffness[i] = K finite; D = gear_damping[i]; J = {inertia}):
    J theta'' = sat(tau) + tau_ripple - F(dtheta) - K (theta - q) - D (dtheta - dq)
    link side: the equation above with the joint's drive torque replaced by K (theta - q) + D (dtheta - dq)
    theta(0) = q0 + G(q0) / K, dtheta(0) = dq0 (at rest)
  friction_law = 1: F = [Fc + (Fs - Fc) exp(-(v_f/vs)^2)] v / sqrt(v^2 + eps^2) + sigma2 v,
    v_f' = (v - v_f) / friction_lag (v_f = v when friction_lag = 0); Fs, Fc, vs, sigma2, eps = stribeck_static,
    stribeck_coulomb, stribeck_velocity, stribeck_viscous, stribeck_smoothing
  RK4 must resolve the stiff modes: max_substep |lambda| <= 2 (checked at initialisation)
{preset}"""
#: The presets paragraph of a plant with the "real" preset.
REAL_PRESET = """Presets: resources/drive_presets.json = {{"ideal": {{}}, "real": {{parameter name: value, ...}}}}, the values to set
  before exitInitializationMode; "real": harmonic-drive joints (see plant_models.drive_presets for the sources):
{values}"""
#: ... and of an arm without drive figures of its own.
IDEAL_PRESET_ONLY = """Presets: resources/drive_presets.json = {"ideal": {}} only: this arm's source gives no drive figures; set the
  drive parameters above to model its gears"""


def _preset_text(name: str) -> str:
    """The presets paragraph of the plant ``name``'s documentation, its "real" values listed."""
    from ..drive_presets import PRESETS

    items = [f"{k} = {v:g}" for k, v in PRESETS[name]["real"].items()]
    lines, line = [], "   "
    for item in items:
        if len(line) + len(item) > 110:
            lines.append(line.rstrip(","))
            line = "   "
        line += f" {item},"
    return REAL_PRESET.format(values="\n".join(lines + [line.rstrip(",")]))


TWO_LINK_EQUATIONS = """M(q) ddq + C(q, dq) dq + G(q) + F(dq) = sat(tau) + tau_d(t) + tau_ext      (1)
  M, C, G of the planar two-link arm (Chen et al. 2024, Table 1), angles from the horizontal
  F(v) = s (tanh(a v) - tanh(b v)) + c tanh(k v) + d v per joint
  tau_d,i(t) = sum_k disturbance_amplitude[i,k] sin(disturbance_frequency[i,k] t)
  m2 steps to m2_after_step at payload_step_time; RK4 with substeps <= max_substep""" + DRIVE_EQUATIONS.format(
    quantise="", inertia="motor_inertia[i]", preset=_preset_text("two_link"))

ELFIN3_EQUATIONS = """(M(q) + diag(gear^2 J_rotor)) ddq + C(q, dq) dq + G(q) = sat(tau) - F(dq) + tau_ext
  M by the composite-rigid-body algorithm, C dq + G by recursive Newton-Euler (URDF frames of the Elfin3)
  F(v) = s (tanh(a v) - tanh(b v)) + c tanh(k v) + d v per joint
  payload: point mass at the tool point (tool_offset_z along joint 6), optional step at payload_step_time
  q output rounded to 2 pi / (encoder counts x gear) when quantise_encoder = 1; RK4 substeps <= max_substep""" \
    + DRIVE_EQUATIONS.format(quantise=" -> quantisation (quantise_encoder)",
                             inertia="gear^2 rotor_inertia[i], then no longer in M", preset=_preset_text("elfin3"))

PLANTS: dict[str, PlantFmuSpec] = {
    "two_link": PlantFmuSpec(
        name="two_link",
        model_identifier="TwoLinkArm",
        slave="fmi.two_link:TwoLinkSlave",
        modules=("friction.py", "integrators.py", "two_link.py", "drive.py", "drive_presets.py", "fmi/base.py", "fmi/limits.py", "fmi/units.py",
                 "fmi/drive_params.py", "fmi/two_link.py"),
        data_files=(),
        units=TWO_LINK_UNITS,
        title="Two-link arm plant",
        summary="The planar two-link arm of Chen et al. 2024, Section 4, as an FMI 2.0 co-simulation FMU "
                "(plant_models): inputs tau, tau_ext; outputs q, dq, ddq.",
        equations=TWO_LINK_EQUATIONS,
    ),
    "elfin3": PlantFmuSpec(
        name="elfin3",
        model_identifier="Elfin3Arm",
        slave="fmi.elfin3:Elfin3Slave",
        modules=("friction.py", "integrators.py", "elfin3/params.py", "elfin3/kernels.py", "elfin3/arm.py",
                 "drive.py", "drive_presets.py", "fmi/base.py", "fmi/limits.py", "fmi/units.py", "fmi/drive_params.py",
                 "arms/description.py", "arms/elfin3.py", "fmi/arm.py", "fmi/elfin3.py"),
        data_files=("data/elfin3.json",),
        units=ELFIN3_UNITS,
        title="Elfin3 six-joint arm plant",
        summary="The six-joint Han's Robot Elfin3 arm (kinematic and inertial figures from the vendor's URDF) as an "
                "FMI 2.0 co-simulation FMU (plant_models): inputs tau, tau_ext; outputs q, dq and the tool point "
                "x, y, z.",
        equations=ELFIN3_EQUATIONS,
    ),
}

ARM_EQUATIONS = """(M(q) + diag(gear^2 J_rotor)) ddq + C(q, dq) dq + G(q) = sat(tau) - F(dq) + tau_ext
  M by the composite-rigid-body algorithm, C dq + G by recursive Newton-Euler, over the joint frames of
  {source} (base {base}, tip {tip}; each joint moves along its local z after the fixed rotation that turns the
  file's axis onto z; fixed and locked joints merged into their moving link)
  joints, base to tip: {joints}
  F(v) = s (tanh(a v) - tanh(b v)) + c tanh(k v) + d v per joint (c, d from <dynamics friction damping>)
  payload: point mass at the tool point {tool} of the last joint frame, optional step at payload_step_time
  q output rounded to 2 pi / (encoder counts x gear) when quantise_encoder = 1; RK4 substeps <= max_substep"""


def arm_spec(arm) -> PlantFmuSpec:
    """The spec of the plant FMU of an arm over the engine (:class:`plant_models.arms.ArmDescription`): it has
    no pythonfmu twin, so nothing is bundled."""
    joints = ", ".join(f"{name} ({kind})" for name, kind in zip(arm.joint_names, arm.joint_types))
    return PlantFmuSpec(
        name=arm.name, model_identifier=arm.name, slave="", modules=(), data_files=(), units=ARM_UNITS,
        title=f"{arm.name}: a {arm.n}-joint arm plant",
        summary=f"The serial arm of {arm.source} as an FMI co-simulation FMU (plant_models, the one rigid-body "
                "engine): inputs tau, tau_ext; outputs q, dq, the tool point x, y, z and q_link.",
        equations=ARM_EQUATIONS.format(source=arm.source, base=arm.base_link or "the root", tip=arm.tip_link or "-",
                                       joints=joints, tool=arm.tool_point)
        + DRIVE_EQUATIONS.format(quantise=" -> quantisation (quantise_encoder)",
                                 inertia="gear^2 rotor_inertia[i], then no longer in M", preset=IDEAL_PRESET_ONLY))
