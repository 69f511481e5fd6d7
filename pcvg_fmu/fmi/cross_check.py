"""The FMI Cross-Check layout (modelica/fmi-cross-check, rules 4.1) for our native FMUs.

``write_cross_check(root, fmu_dir)`` writes, per FMU,
``root/fmus/<fmiVersion>/cs/linux64/pcvg-fmu/<version>/<Model>/`` with ``<Model>.fmu``, ``<Model>_ref.csv``
(at most :data:`MAX_SIGNALS` signals), ``<Model>_ref.opt``, ``<Model>_in.csv``, ``README.md`` and
``<Model>_cc.log``.

What is in them:

- Controllers (two joints, PPC-VGFESO, ADRC, PID): the input is a recorded closed loop -- the FMI 2 twin of
  the controller on the native two-link plant in our master (:class:`pcvg_fmu.fmi.master.Cosimulation`),
  the paper's reference, the plant starting at the paper's q(0) = (0.5, 0.5) -- its ``q`` and the
  reference at every communication point.  The controller keeps its own start values.
- Plants (two-link and Elfin3): a torque step per joint (:data:`TORQUE_STEP`) from :data:`STEP_TIME` on; the
  disturbance inputs ``tau_ext[i]`` held at 0 (every input has a column).
- ``_ref.csv``: the FMU alone in our master, fed the ``_in.csv`` table by a Python block.  The FMI 3 twin
  gets the FMI 2 twin's reference (the twins are equal bit for bit; the test proves the FMI 3 FMU against it).
- Timing: :data:`STOP_TIME` / :data:`STEP_SIZE` = 1000 steps, and the FMUs' default-experiment step is
  :data:`STEP_SIZE`: an importer that communicates at ``StepSize`` and fmpy's cross-check runner (the
  default-experiment step, doubled until at most 1000 steps) make the same steps.  Input rows sit on that
  grid, and each torque step falls between two grid points, so linear interpolation of the inputs gives
  the table's values exactly.

FMI 3 has no official cross-check folder (the repository's rules and tree are FMI 1 / 2); the
``fmus/3.0/cs/linux64`` tree follows the same layout, with FMI 3 arrays in the CSV as fmpy writes them
(one column per array, its elements separated by spaces).

The compliance log: the FMU Compliance Checker cannot be installed here, so ``_cc.log`` holds what we can
run -- fmpy's model-description validation, fmpy's ``validate_test_fmu`` on the folder, our own
:func:`pcvg_fmu.io.check_fmu_file` (FMI 2), and a run of the folder's files in fmpy judged by the rules'
criterion (:func:`fmpy.cross_check.validate_result`).  Each README says so.
"""
from __future__ import annotations

import shutil
from dataclasses import dataclass
from pathlib import Path

import numpy as np

__all__ = ["TOOL", "STOP_TIME", "STEP_SIZE", "MAX_SIGNALS", "CrossCheckModel", "cross_check_models",
           "model_dir", "write_cross_check", "read_table", "run_in_fmpy", "flatten", "judge", "tool_version"]

TOOL = "pcvg-fmu"
STOP_TIME = 1.0
STEP_SIZE = 1e-3
REL_TOL = 1e-6
#: The rules' limits: signals in ``_ref.csv``, bytes of each CSV.
MAX_SIGNALS = 10
MAX_CSV_BYTES = 1_000_000
#: The plants' torque input: 0 until STEP_TIME, then TORQUE_STEP[i] on joint i (N.m).
STEP_TIME = 0.1005
TORQUE_STEP = (2.0, 1.0, 2.0, 1.0, 0.5, 0.2)
#: The paper's two-link start (Section 4), for the closed loop whose q the controllers are fed.
PAPER_Q0 = (0.5, 0.5)
CONTROLLER_KINDS = ("ppc_vgfeso", "adrc", "pid")
PLANTS = ("two_link", "elfin3")


def tool_version() -> str:
    """Our package version (the ``<version>`` folder of the tree)."""
    from .metadata import package_version

    return package_version()


@dataclass(frozen=True)
class CrossCheckModel:
    """One FMU of the cross-check: ``role`` "controller" (``name`` a kind) or "plant" (``name`` a plant)."""

    role: str
    name: str
    fmi: int

    @property
    def identifier(self) -> str:
        from .build import NativePlantSpec
        from .naming import model_identifier

        if self.role == "controller":
            return model_identifier(self.name, 2, native=self.fmi)
        return NativePlantSpec(self.name, self.fmi).model_identifier


def cross_check_models(fmi_versions=(2, 3)) -> list[CrossCheckModel]:
    return [CrossCheckModel(role, name, fmi) for fmi in fmi_versions
            for role, names in (("controller", CONTROLLER_KINDS), ("plant", PLANTS)) for name in names]


def model_dir(root, model: CrossCheckModel, version: str | None = None) -> Path:
    return (Path(root) / "fmus" / f"{model.fmi}.0" / "cs" / "linux64" / TOOL / (version or tool_version())
            / model.identifier)


# ------------------------------------------------------------------ tables
def _grid() -> np.ndarray:
    n = int(round(STOP_TIME / STEP_SIZE))
    return np.arange(n + 1) * STEP_SIZE


def _structured(columns: dict) -> np.ndarray:
    """A structured array from {name: 1-D or 2-D (rows x elements) array}."""
    dtype = [(k, np.float64, (v.shape[1],)) if v.ndim == 2 else (k, np.float64) for k, v in columns.items()]
    n = len(next(iter(columns.values())))
    out = np.zeros(n, dtype=dtype)
    for k, v in columns.items():
        out[k] = v
    return out


def _grouped(columns: dict) -> dict:
    """``{"q[1]": a, "q[2]": b}`` -> ``{"q": [[a, b], ...]}`` (FMI 3 arrays); ``time`` stays a scalar."""
    groups: dict = {}
    for k, v in columns.items():
        groups.setdefault(k.partition("[")[0], []).append(v)
    return {k: (v[0] if k == "time" else np.column_stack(v)) for k, v in groups.items()}


def _format(x) -> str:
    return repr(float(x))


def write_table(path, data: np.ndarray) -> None:
    """CSV as the rules ask (Appendix B): a header of the variable names in double quotes, then unquoted
    numbers, comma separated; an FMI 3 array is one column whose elements are separated by spaces (fmpy's
    convention)."""
    names = data.dtype.names
    lines = [",".join(f'"{n}"' for n in names)]
    for row in data:
        cells = []
        for k in names:
            v = row[k]
            cells.append(" ".join(map(_format, v)) if np.ndim(v) else _format(v))
        lines.append(",".join(cells))
    Path(path).write_text("\n".join(lines) + "\n", encoding="utf-8")


def read_table(path) -> np.ndarray:
    from fmpy.util import read_csv

    return read_csv(str(path))


def flatten(data: np.ndarray) -> np.ndarray:
    """Array columns split into scalar columns ``q[1]``, ``q[2]`` (for the rules' criterion, which is per signal)."""
    cols = {}
    for k in data.dtype.names:
        v = data[k]
        if v.ndim == 2:
            for i in range(v.shape[1]):
                cols[f"{k}[{i + 1}]"] = v[:, i]
        else:
            cols[k] = v
    return _structured(cols)


# ------------------------------------------------------------------ runs in our master
def _run_fed(fmu, table: dict, outputs, parameters=None) -> dict:
    """``fmu`` alone in our master, its inputs fed ``table`` ({name: values on the grid}); rows at the grid.

    The master's row at t holds, for a sampled FMU (a controller), the outputs after the step from t; for
    the others, the outputs at t.  The importer's row at t holds the outputs at t: the controller's rows are
    shifted by one step, its first row being the outputs after initialisation.
    """
    from .master import Cosimulation

    grid = _grid()
    names = [k for k in table if k != "time"]
    rows = {round(t / STEP_SIZE): k for k, t in enumerate(grid)}

    def feed(t, _inputs):
        return [float(table[n][rows[round(t / STEP_SIZE)]]) for n in names]

    with Cosimulation(STEP_SIZE) as sim:
        sim.add_block("inputs", feed, (), names)          # first: the FMU steps from t with the inputs at t
        inst = sim.add_fmu("fmu", fmu, parameters)
        for n in names:
            sim.connect(f"inputs.{n}", f"fmu.{n}")
        sim.record([f"fmu.{o}" for o in outputs])
        sim.initialize()
        first = sim.get("fmu", list(outputs))
        if inst.sampled:
            data = sim.run(STOP_TIME)
            values = {o: np.concatenate([[first[j]], data[f"fmu.{o}"]]) for j, o in enumerate(outputs)}
        else:
            data = sim.run(STOP_TIME + STEP_SIZE)
            values = {o: data[f"fmu.{o}"] for o in outputs}
    return {"time": grid, **values}


def closed_loop_input(fmu_dir, kind: str) -> dict:
    """q of a closed loop of controller ``kind`` (FMI 2 twin) on the native two-link plant, with the reference."""
    from ..references.trajectories import PaperTwoLinkReference
    from .build import NativePlantSpec
    from .master import Cosimulation
    from .naming import fmu_file

    fmu_dir = Path(fmu_dir)
    reference = PaperTwoLinkReference()            # the paper's Section 4 reference
    plant = fmu_dir / f"{NativePlantSpec('two_link', 2).model_identifier}.fmu"
    with Cosimulation(STEP_SIZE) as sim:
        sim.add_fmu("controller", fmu_file(fmu_dir, kind, 2, native=2))
        sim.add_fmu("plant", plant, {"q0[1]": PAPER_Q0[0], "q0[2]": PAPER_Q0[1]})
        for i in (1, 2):
            sim.connect(f"plant.q[{i}]", f"controller.q[{i}]")
            sim.connect(f"controller.tau[{i}]", f"plant.tau[{i}]")
        sim.set_reference(reference, "controller")
        sim.record(["plant.q[1]", "plant.q[2]"])
        data = sim.run(STOP_TIME + STEP_SIZE)
    out = {"time": _grid()}
    for i in (1, 2):
        out[f"q[{i}]"] = data[f"plant.q[{i}]"]
    for k, base in enumerate(("q_ref", "dq_ref", "ddq_ref")):
        for i in (1, 2):
            out[f"{base}[{i}]"] = data[f"reference.{base}[{i}]"]
    return out


def torque_input(n_joints: int, other_inputs=()) -> dict:
    """The plants' input: the torque step on ``tau[i]``; ``other_inputs`` (the disturbance torques) held at 0."""
    grid = _grid()
    table = {"time": grid, **{f"tau[{i + 1}]": np.where(grid > STEP_TIME, TORQUE_STEP[i], 0.0)
                              for i in range(n_joints)}}
    table.update({name: np.zeros_like(grid) for name in other_inputs if name not in table})
    return table


def _joints(fmu) -> int:
    from fmpy import read_model_description

    return sum(v.name.startswith("tau[") and v.causality == "input"
               for v in read_model_description(str(fmu)).modelVariables)


def _real_inputs(fmu) -> list[str]:
    from fmpy import read_model_description

    return [v.name for v in read_model_description(str(fmu)).modelVariables
            if v.causality == "input" and v.type == "Real"]


def _reference_signals(fmu) -> list[str]:
    """At most MAX_SIGNALS Real outputs of an FMI 2 FMU: ``tau`` (or ``q``) first, whole per-joint groups."""
    from fmpy import read_model_description

    md = read_model_description(str(fmu))
    outs = [v.name for v in md.modelVariables if v.causality == "output" and v.type == "Real"]
    first = "tau" if any(o.startswith("tau[") for o in outs) else "q"
    bases = [first] + [b for b in dict.fromkeys(o.partition("[")[0] for o in outs) if b != first]
    chosen = []
    for b in bases:
        group = [o for o in outs if o.partition("[")[0] == b]
        if len(chosen) + len(group) <= MAX_SIGNALS:
            chosen += group
    return chosen


# ------------------------------------------------------------------ the importer's side
def run_in_fmpy(folder) -> np.ndarray:
    """Run ``<Model>.fmu`` of a cross-check folder from the folder's files alone, as an importer does:
    ``_ref.opt`` for the times, ``_in.csv`` for the inputs, the ``_ref.csv`` columns as outputs."""
    from fmpy import simulate_fmu
    from fmpy.util import read_ref_opt_file

    folder = Path(folder)
    name = folder.name
    opt = read_ref_opt_file(str(folder / f"{name}_ref.opt"))
    ref = read_table(folder / f"{name}_ref.csv")
    inputs = folder / f"{name}_in.csv"
    return simulate_fmu(str(folder / f"{name}.fmu"), start_time=opt["StartTime"], stop_time=opt["StopTime"],
                        step_size=opt["StepSize"], relative_tolerance=opt["RelTol"],
                        input=read_table(inputs) if inputs.is_file() else None,
                        output=list(ref.dtype.names[1:]))


def judge(folder, result=None) -> str | None:
    """The rules' criterion on a run of ``folder``'s FMU against its ``_ref.csv``: None if it passes, else why."""
    from fmpy.cross_check import validate_result
    from fmpy.util import read_ref_opt_file

    folder = Path(folder)
    name = folder.name
    opt = read_ref_opt_file(str(folder / f"{name}_ref.opt"))
    result = run_in_fmpy(folder) if result is None else result
    reference = flatten(read_table(folder / f"{name}_ref.csv"))
    return validate_result(result=flatten(np.asarray(result)), reference=reference, t_start=opt["StartTime"],
                           t_stop=opt["StopTime"])


def compliance_log(folder, fmi: int) -> str:
    from fmpy import read_model_description
    from fmpy.cross_check.validate_vendor_repo import validate_test_fmu
    from fmpy.validation import validate_fmu

    folder = Path(folder)
    fmu = folder / f"{folder.name}.fmu"
    import fmpy

    lines = [f"Compliance log of {fmu.name} (written by pcvg-fmu {tool_version()}, fmpy {fmpy.__version__}).",
             "The FMU Compliance Checker is not installable here; these are the checks that ran:"]
    problems = validate_fmu(str(fmu))
    lines.append(f"[fmpy.validation.validate_fmu] {'OK' if not problems else 'PROBLEMS'}")
    lines += [f"  {p}" for p in problems]
    md = read_model_description(str(fmu), validate=True)
    lines.append(f"[fmpy.read_model_description(validate=True)] OK: FMI {md.fmiVersion}, "
                 f"{len(md.modelVariables)} variables")
    problems = validate_test_fmu(str(folder))
    lines.append(f"[fmpy.cross_check.validate_vendor_repo.validate_test_fmu] {'OK' if not problems else 'PROBLEMS'}")
    lines += [f"  {p}" for p in problems]
    if fmi == 2:
        from ..io import check_fmu_file

        info = check_fmu_file(fmu)
        lines.append(f"[pcvg_fmu.io.check_fmu_file] OK: {info['model_identifier']}, FMI {info['fmi_version']}")
    result = run_in_fmpy(folder)
    why = judge(folder, result)
    lines.append(f"[simulate_fmu with {folder.name}_in.csv and _ref.opt, {len(result)} rows; "
                 f"fmpy.cross_check.validate_result against {folder.name}_ref.csv] "
                 f"{'passed' if why is None else 'FAILED: ' + why}")
    return "\n".join(lines) + "\n"


def _readme(model: CrossCheckModel, signals, version: str) -> str:
    what = (f"the {model.name} controller for two joints (native C, FMI {model.fmi}.0)" if model.role == "controller"
            else f"the {model.name} plant (native C, FMI {model.fmi}.0)")
    if model.role == "controller":
        inputs = (f"a recorded closed loop: q from the FMI 2 twin of this controller on the native two-link plant in "
                  f"pcvg-fmu's master (q(0) = {PAPER_Q0}), and the paper's reference q_ref, dq_ref, ddq_ref at every "
                  "communication point; the FMU keeps its own start values")
    else:
        inputs = (f"a torque step: tau = 0 until t = {STEP_TIME} s, then {TORQUE_STEP[:2]} ... N.m per joint; the plant "
                  "keeps its own start values")
    fmi3 = ("\nFMI 3.0 has no official cross-check folder; this tree follows the FMI 2.0 layout. Arrays are one "
            "CSV column each, their elements separated by spaces (fmpy's convention). The reference is the FMI 2.0 "
            "twin's (the twins are equal bit for bit).\n" if model.fmi == 3 else "")
    return f"""# {model.identifier}

Exported by pcvg-fmu {version}: {what}.

- Simulation: StartTime 0, StopTime {STOP_TIME}, StepSize {STEP_SIZE} ({int(round(STOP_TIME / STEP_SIZE))} steps,
  equal to the FMU's default-experiment step, so fmpy's cross-check runner and importers that use StepSize
  make the same steps).
- `{model.identifier}_in.csv`: {inputs}. Rows are on the communication grid.
- `{model.identifier}_ref.csv`: {', '.join(signals)}, computed by pcvg-fmu's own master (fmpy's FMU2Slave
  underneath), the FMU fed the `_in.csv` table.
- `{model.identifier}_cc.log`: the FMU Compliance Checker is not installable on the exporting machine. The log
  holds fmpy {_fmpy_version()}'s model-description validation, fmpy's `validate_test_fmu` on this folder,
  pcvg-fmu's own FMU check (FMI 2.0 only) and a run of this folder's files in fmpy judged by the rules'
  criterion (`fmpy.cross_check.validate_result`). It is not the Compliance Checker's output.
- Reproduce this folder: `pcvg build --cross-check DIR` (pcvg-fmu {version}; `pcvg_fmu.fmi.cross_check`).
{fmi3}"""


def _fmpy_version() -> str:
    import fmpy

    return fmpy.__version__


def write_cross_check(root, fmu_dir, fmi_versions=(2, 3), log=None) -> list[Path]:
    """Write the cross-check tree under ``root`` for the native FMUs in ``fmu_dir``; return the model folders."""
    root, fmu_dir = Path(root), Path(fmu_dir)
    version = tool_version()
    models = cross_check_models(fmi_versions)
    inputs, refs, written = {}, {}, []
    for model in models:
        key = (model.role, model.name)
        if key not in inputs:
            twin2 = fmu_dir / f"{CrossCheckModel(model.role, model.name, 2).identifier}.fmu"
            if model.role == "controller":
                inputs[key] = closed_loop_input(fmu_dir, model.name)
            else:
                inputs[key] = torque_input(_joints(twin2), _real_inputs(twin2))
            signals = _reference_signals(twin2)
            refs[key] = _run_fed(twin2, inputs[key], signals)
        folder = model_dir(root, model, version)
        if folder.exists():
            shutil.rmtree(folder)
        folder.mkdir(parents=True)
        ident = model.identifier
        shutil.copyfile(fmu_dir / f"{ident}.fmu", folder / f"{ident}.fmu")
        shape = _grouped if model.fmi == 3 else dict
        write_table(folder / f"{ident}_in.csv", _structured(shape(inputs[key])))
        write_table(folder / f"{ident}_ref.csv", _structured(shape(refs[key])))
        (folder / f"{ident}_ref.opt").write_text(
            f"StartTime, 0.0\nStopTime, {STOP_TIME}\nStepSize, {STEP_SIZE}\nRelTol, {REL_TOL}\n", encoding="utf-8")
        signals = [k for k in refs[key] if k != "time"]
        (folder / "README.md").write_text(_readme(model, signals, version), encoding="utf-8")
        for suffix in ("_in.csv", "_ref.csv"):
            size = (folder / f"{ident}{suffix}").stat().st_size
            if size > MAX_CSV_BYTES:
                raise ValueError(f"{ident}{suffix}: {size} bytes, over the rules' 1 MB")
        (folder / f"{ident}_cc.log").write_text(compliance_log(folder, model.fmi), encoding="utf-8")
        if log:
            log(str(folder))
        written.append(folder)
    return written
