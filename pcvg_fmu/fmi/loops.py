"""Closed loops through FMUs: controller FMU + plant FMU co-simulated by :mod:`pcvg_fmu.fmi.master`.

The results come back as :class:`~pcvg_fmu.simulation.ClosedLoopResult` with
the same column names as the pure-Python loop (``q[i]``, ``tau[i]``, ...),
so metrics, plots and the comparison with the pure-Python reference use one
code path.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from .build import NativePlantSpec, PlantSpec, ensure_fmus, friction_start_values
from .master import Cosimulation
from .start_values import REPORT_SECTION, load_start_values  # noqa: F401  (their home is start_values)
from .naming import fmu_file
from ..core.params import flat_params
from ..simulation import ClosedLoopResult, _structured

__all__ = ["DEFAULT_FMU_DIR", "LoopConfig", "fmu_path", "plant_path", "ensure_fmus", "cosimulate_closed_loop", "cosimulate_case",
           "simulate", "load_start_values", "MAX_STEPS", "check_run_length", "checked_fmu", "check_study_fmus"]

DEFAULT_FMU_DIR = Path("dist") / "fmus"



def fmu_path(fmu_dir, kind: str, n_joints: int, native: bool = False) -> Path:
    """The controller FMU of ``kind`` for ``n_joints`` in ``fmu_dir`` (``native``: its C twin, FMI 2)."""
    return fmu_file(fmu_dir, kind, n_joints, native=2 if native else None)


def plant_path(fmu_dir, name: str, native: bool = False) -> Path:
    """The plant FMU ``name`` (``two_link``, ``elfin3``) in ``fmu_dir`` (``native``: its C twin, FMI 2)."""
    spec = NativePlantSpec(name) if native else PlantSpec(name)
    return Path(fmu_dir) / f"{spec.model_identifier}.fmu"


@dataclass(frozen=True)
class LoopConfig:
    """One closed loop through FMUs: what :func:`cosimulate_closed_loop` runs.

    Connections: ``plant.q[i] -> controller.q[i]`` (plus ``q_offset[i]`` when
    given: the controller then sees positions from a zeroed home) and
    ``controller.tau[i] -> plant.tau[i]`` for i = 1..n, n from the reference.

    With ``reference=None`` and ``reference_fmu`` given, a reference FMU
    (outputs ``q_ref[i]``, ``dq_ref[i]``, ``ddq_ref[i]``) feeds the controller
    instead; it steps after the plant, so the controller at t reads the
    reference at t.  ``n_joints`` is then required.

    ``order``: ``"gauss-seidel"`` (controller, then plant: no loop delay) or
    ``"jacobi"`` (in parallel: the plant gets the torque one step late).
    """

    controller_fmu: object
    plant_fmu: object
    reference: object = None
    duration: float = 10.0
    step_size: float = 1e-3
    controller_params: dict | None = None
    plant_params: dict | None = None
    order: str = "gauss-seidel"
    q_offset: tuple | None = None
    reference_fmu: object = None
    reference_params: dict | None = None
    n_joints: int | None = None
    label: str = "co-simulation"
    controller_name: str = "controller"

    @property
    def joints(self) -> int:
        n = self.reference.n_joints if self.reference is not None else self.n_joints
        if n is None:
            raise ValueError("give a Python reference or n_joints with a reference FMU")
        return n


def cosimulate_closed_loop(config: LoopConfig, progress=None) -> ClosedLoopResult:
    """Run the loop of ``config`` (controller FMU <-> plant FMU); every output recorded."""
    c = config
    reference, q_offset, n = c.reference, c.q_offset, c.joints
    controller_fmu, plant_fmu, step_size, order = c.controller_fmu, c.plant_fmu, c.step_size, c.order
    with Cosimulation(step_size, order=order) as sim:
        ctrl = sim.add_fmu("controller", controller_fmu, c.controller_params)
        sim.add_fmu("plant", plant_fmu, c.plant_params)
        for i in range(1, n + 1):
            sim.connect(f"plant.q[{i}]", f"controller.q[{i}]", q_offset[i - 1] if q_offset is not None else 0.0)
            sim.connect(f"controller.tau[{i}]", f"plant.tau[{i}]")
        if reference is not None:
            sim.set_reference(reference, "controller")
        else:
            sim.add_fmu("ref", c.reference_fmu, c.reference_params)
            for base in ("q_ref", "dq_ref", "ddq_ref"):
                for i in range(1, n + 1):
                    sim.connect(f"ref.{base}[{i}]", f"controller.{base}[{i}]")
            sim.record([f"ref.{base}[{i}]" for base in ("q_ref", "dq_ref", "ddq_ref") for i in range(1, n + 1)])
        sim.record(["plant.*", "controller.*"])
        try:
            data = sim.run(c.duration, progress=progress, label=c.label)
        except Exception as exc:
            if getattr(exc, "partial", None) is not None:
                exc.partial = _rename(exc.partial)
            raise
        sample_period = sim.get("controller", ["sample_period"])[0] if "sample_period" in ctrl.vr else step_size
    return ClosedLoopResult(_rename(data), c.controller_name, n, sample_period,
                            {"engine": "fmu", "controller_fmu": str(controller_fmu), "plant_fmu": str(plant_fmu),
                             "step_size": step_size, "order": order})


def _rename(data):
    """``plant.q[1]`` -> ``q[1]``, ``controller.tau[1]`` -> ``tau[1]``, ``reference.q_ref[1]`` -> ``q_ref[1]``."""
    import numpy as np

    names = [c if c == "time" else c.partition(".")[2] for c in data.dtype.names]
    if len(set(names)) != len(names):
        dup = sorted({n for n in names if names.count(n) > 1})
        raise ValueError(f"controller and plant both have outputs named {', '.join(dup)}")
    table = np.column_stack([data[c] for c in data.dtype.names]) if len(data) else np.empty((0, len(names)))
    return _structured(table, names)


def cosimulate_case(case, kind: str, fmu_dir=None, progress=None, label: str | None = None,
                    step_size: float | None = None, order: str = "gauss-seidel",
                    native: bool = False) -> ClosedLoopResult:
    """The paper's two-link case for controller ``kind`` through FMUs (built if missing; ``native``: the C twins)."""
    fmu_dir = Path(fmu_dir or DEFAULT_FMU_DIR)
    ensure_fmus(fmu_dir, kinds=(kind,), joints=(2,), native=native)
    params = case.controller_params()[kind]
    plant = {"q0[1]": case.q0[0], "q0[2]": case.q0[1], "max_substep": case.plant_max_substep}
    config = LoopConfig(fmu_path(fmu_dir, kind, 2, native), plant_path(fmu_dir, "two_link", native),
                        case.reference(), case.duration, step_size or case.sample_period,
                        controller_params=flat_params(params), plant_params=plant, order=order,
                        label=label or f"{case.name} {kind} (fmu)", controller_name=kind)
    return cosimulate_closed_loop(config, progress)


#: Most communication steps one run of :func:`simulate` may take: every row is kept in memory.
MAX_STEPS = 10 ** 8


def check_positive(option: str, value) -> None:
    """``value`` (of ``option``, named in the message) a finite number > 0, else :class:`~pcvg_fmu.io.InputError`."""
    import math

    from ..io import InputError

    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or value <= 0:
        raise InputError(f"{option} {value!r}: must be a finite number > 0")


def check_run_length(stop_time, step_size, what=("--stop-time", "--step")) -> None:
    """A run's stop time and communication step: finite and > 0, the step no longer than the run, at most
    :data:`MAX_STEPS` steps; :class:`~pcvg_fmu.io.InputError` naming the option otherwise (``None``: not given)."""
    from ..io import InputError

    for option, value in zip(what, (stop_time, step_size)):
        if value is not None:
            check_positive(option, value)
    if stop_time is None or step_size is None:
        return
    if step_size > stop_time:
        raise InputError(f"{what[1]} {step_size:g} is longer than {what[0]} {stop_time:g}")
    if stop_time / step_size > MAX_STEPS:
        raise InputError(f"{what[0]} {stop_time:g} / {what[1]} {step_size:g}: more than {MAX_STEPS:.0e} steps "
                         "(every row is kept in memory)")


def checked_fmu(path):
    """fmpy's model description of the FMU file at ``path``, after :func:`pcvg_fmu.io.check_fmu_file`;
    :class:`~pcvg_fmu.io.InputError` naming the file if either finds it broken."""
    from fmpy import read_model_description

    from ..io import InputError, check_fmu_file

    check_fmu_file(path)
    try:
        return read_model_description(str(path))
    except Exception as exc:              # fmpy's schema or consistency checks
        raise InputError(f"{path}: invalid modelDescription.xml: {exc}") from None


def check_study_fmus(fmu_dir, joints, plants, native=False, log=None) -> None:
    """The FMUs a study needs in ``fmu_dir``: those there checked, the missing or stale ones built, then all
    checked again.  A corrupt FMU in the folder is reported (InputError), not silently replaced."""
    from ..core.controllers.registry import KIND_ORDER
    from ..io import InputError, check_fmu_file

    fmu_dir = Path(fmu_dir)
    if fmu_dir.exists() and not fmu_dir.is_dir():
        raise InputError(f"{fmu_dir}: --fmu-dir must be a folder")
    paths = [fmu_path(fmu_dir, kind, n, native) for n in joints for kind in KIND_ORDER]
    paths += [plant_path(fmu_dir, p, native) for p in plants]
    for path in paths:
        if path.exists():
            check_fmu_file(path)
    ensure_fmus(fmu_dir, joints=joints, plants=plants, log=log, native=native)
    for path in paths:
        check_fmu_file(path)


def simulate(controller_fmu, plant_fmu, reference, stop_time: float, step_size: float = 1e-3, *,
             controller_values: dict | None = None, plant_values: dict | None = None, order: str = "gauss-seidel",
             out=None, progress=None, reference_fmu=None, reference_values: dict | None = None,
             n_joints: int | None = None, reference_label: str | None = None,
             models: dict | None = None) -> ClosedLoopResult:
    """`pcvg simulate`: any controller FMU on any plant FMU; writes ``out`` (CSV) when given.

    Before anything runs, the joint counts of controller, plant and reference (FMU or Python reference, named
    ``reference_label`` in a message) are compared (:func:`pcvg_fmu.fmi.joints.loop_joints`; ``models``: the
    FMUs' model descriptions by role, when the caller has read them):
    :class:`~pcvg_fmu.fmi.joints.JointCountError` names the parts that differ.

    Before the run, ``out``'s folder is checked writable (:class:`pcvg_fmu.io.InputError`
    otherwise) and an older ``out`` and ``<out>.incomplete.csv`` are removed,
    so that whatever stops the run, no file there looks like its result.  On
    an FMU error the rows recorded so far are written to ``<out>.incomplete.csv``
    (and the error says so) before the error is raised again; a successful run
    writes ``out`` only.
    """
    from .master import CosimError
    from ..io import InputError, check_writable_folder
    from ..simulation import write_csv

    check_run_length(stop_time, step_size, ("stop time", "step size"))
    from fmpy import read_model_description

    from .joints import loop_joints
    from .start_values import check_start_values

    paths = {"controller": controller_fmu, "plant": plant_fmu}
    if reference_fmu is not None:
        paths["reference"] = reference_fmu
    models = {comp: (models or {}).get(comp) or read_model_description(str(p)) for comp, p in paths.items()}
    n = loop_joints(controller_fmu, plant_fmu, reference_fmu if reference is None else reference,
                    reference_label=reference_label, models=models)
    check_start_values({"controller": controller_values, "plant": plant_values, "reference": reference_values},
                       models, paths)
    if n_joints is not None and n_joints != n:
        raise InputError(f"n_joints = {n_joints}: the loop's FMUs have {n} joints")
    incomplete = None
    if out is not None:
        out = Path(out)
        incomplete = out.with_suffix(".incomplete.csv")
        check_writable_folder(out.parent)
        for old in (out, incomplete):
            if old.is_dir():
                raise InputError(f"{old}: is a folder, cannot be the result CSV")
            old.unlink(missing_ok=True)
    try:
        config = LoopConfig(controller_fmu, plant_fmu, reference, stop_time, step_size,
                            controller_params=controller_values, plant_params=plant_values, order=order,
                            label="simulate", reference_fmu=reference_fmu, reference_params=reference_values,
                            n_joints=n)
        result = cosimulate_closed_loop(config, progress)
    except CosimError as exc:
        if incomplete is not None and exc.partial is not None and len(exc.partial):
            write_csv(exc.partial, incomplete)
            exc.args = (f"{exc.args[0]} -- the {len(exc.partial)} rows before the failure are in {incomplete}",)
        raise
    if out is not None:
        write_csv(result.data, out)
    return result
