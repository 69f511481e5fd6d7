"""Build the project's FMUs: one set of specs, one build path, rebuilt when their sources change.

Controller FMUs (this package): one per controller kind of the registry
(:mod:`pcvg_fmu.core.controllers.registry`) and joint count.  Plant FMUs
(the independent ``plant_models`` package): one per plant spec of
``plant_models.fmi.specs``.  The reference-trajectory FMU of the Elfin3
experiments.  Each FMU bundles its own copy of the code it runs under a
package name unique to that FMU and that version of the sources, and records
the sources' digest (``resources/pcvg_build.json``): :func:`ensure_fmus`
rebuilds an FMU whose digest no longer matches.

Start values: two-joint controller FMUs start with the paper's Section 4
case; six-joint ones with the gains tuned for the simulated Elfin3
(:func:`pcvg_fmu.studies.elfin.gains.elfin_controller_params`), whichever
path builds them; other joint counts repeat the paper's values per joint.
"""
from __future__ import annotations

import json
import sys
from dataclasses import dataclass
from pathlib import Path

from ..core.controllers.registry import BUILD_ORDER, KIND_ORDER, get_kind, family as kind_family
from . import packaging
from .compat import ENTRY_NAMESPACE_FIX
from .margins import margins_section
from .naming import NATIVE_SUFFIX, REFERENCE_MODEL_IDENTIFIER, UNITS, model_identifier

__all__ = ["ControllerSpec", "PlantSpec", "ReferenceSpec", "NativePlantSpec", "fmu_specs", "build_all", "ensure_fmus",
           "native_available",
           "default_start_values", "friction_start_values", "read_friction_file", "DEFAULT_OUT", "ELFIN_JOINTS", "main"]

DEFAULT_OUT = Path("dist") / "fmus"
#: The package folders whose files the FMUs bundle.
PACKAGE_DIR = Path(__file__).resolve().parent.parent
PLANT_DIR = Path(__import__("plant_models").__file__).resolve().parent
#: Joint count of the Elfin3 FMUs, whose start values are the gains tuned for that arm.
ELFIN_JOINTS = 6

#: What a controller FMU bundles (paths relative to pcvg_fmu/): the whole core, the compat module, the slave.
CONTROLLER_FILES = ("fmi/compat.py", "fmi/slaves/controller.py")
#: What the reference FMU bundles.
REFERENCE_FILES = ("references/trajectories.py", "references/kinematics.py", "references/cartesian.py",
                   "fmi/compat.py", "fmi/slaves/reference.py")
REFERENCE_DATA = ("data/elfin3.json",)
REFERENCE_EQUATIONS = """trajectory = 0: q_ref,i(t) = (1 - exp(-0.05 t)) sin(pi t), the two-link study's Section 4 reference
  trajectory = 1: q_ref,i(t) = start_i + amplitude_i (1 - cos(omega t))
  trajectory = 3, 4, 5: 100 mm square in a horizontal plane from the tool point of the start pose, each side a
  seven-phase jerk-limited S-curve (Case 3: 0.3 m/s, 0.6 m/s^2, 4 m/s^3; Cases 4-5: 0.6, 1.2, 8);
  joints 1-3 by inverse kinematics (wrist held), dq_ref = J^-1 p_d', ddq_ref = J^-1 (p_d'' - J' dq_ref)"""
#: The build code itself shapes every FMU: its changes make FMUs stale too.
_BUILD_CODE = (Path(__file__), Path(packaging.__file__))


def _core_files() -> tuple[str, ...]:
    return tuple(sorted(str(p.relative_to(PACKAGE_DIR)) for p in (PACKAGE_DIR / "core").rglob("*.py")))


def _digest(root: Path, files, data_files=(), extra: str = "") -> str:
    paths = [root / f for f in (*files, *data_files)]
    build = "".join(p.read_text(encoding="utf-8") for p in _BUILD_CODE)
    return packaging.source_digest(paths, root, extra + build)


def _entry(package: str, module: str, base: str, model_id: str, doc: str, body: str = "    pass\n") -> str:
    """The generated entry module of an FMU: the slave class, after pythonfmu workaround 2 (:mod:`.compat`)."""
    indented = "".join(f"    {line}\n" if line.strip() else "\n" for line in body.splitlines())
    return (f'"""FMU entry point: {doc} (generated)."""\n'
            f"{ENTRY_NAMESPACE_FIX}"
            f"from {package}.{module} import {base} as _Base\n\n"
            f"if locals() is not globals() and {model_id!r} in globals():\n"
            f"    {model_id} = globals()[{model_id!r}]   # re-executed by pythonfmu: the class, not a new copy\n"
            f"else:\n"
            f"    class {model_id}(_Base):\n{indented}")


@dataclass(frozen=True)
class ControllerSpec:
    """A controller FMU: ``kind`` for ``n_joints``, with baked-in start values (sorted (name, value) pairs)."""

    kind: str
    n_joints: int
    start_values: tuple = ()

    @property
    def model_identifier(self) -> str:
        return model_identifier(self.kind, self.n_joints)

    @property
    def files(self) -> tuple[str, ...]:
        return _core_files() + CONTROLLER_FILES

    @property
    def digest(self) -> str:
        return _digest(PACKAGE_DIR, self.files, extra=json.dumps(dict(self.start_values), sort_keys=True)
                       + f"{self.kind}{self.n_joints}")

    def build(self, out: Path) -> Path:
        kind = get_kind(self.kind)
        digest = self.digest
        pkg = f"pcvgcore_{self.model_identifier.lower()}_{digest}"
        source = _entry(pkg, "fmi.slaves.controller", "ControllerSlave", self.model_identifier,
                        f"{kind.title} for {self.n_joints} joints",
                        f"    KIND = {self.kind!r}\n    N_JOINTS = {self.n_joints}\n")
        values = dict(self.start_values)
        extra = {"start_values.json": json.dumps(values, indent=1)} if values else {}
        origin = ("the gains tuned for the simulated six-joint Elfin3 (pcvg_fmu.studies.elfin.gains)"
                  if self.n_joints == ELFIN_JOINTS else "the paper's Section 4 case (two-link arm)"
                  if self.n_joints == 2 else "the paper's Section 4 values repeated per joint")
        return packaging.build_fmu(self.model_identifier, source, PACKAGE_DIR, self.files, pkg, out, UNITS,
                                   f"{kind.title} controller, {self.n_joints} joints",
                                   f"{kind.summary} Start values: {origin}.",
                                   kind.equations + margins_section(self.kind, self.n_joints, values),
                                   generated_files=extra, build_info={"digest": digest})


@dataclass(frozen=True)
class PlantSpec:
    """A plant FMU from plant_models, by the name of its spec in ``plant_models.fmi.specs.PLANTS``."""

    name: str = "two_link"

    @property
    def spec(self):
        from plant_models.fmi.specs import PLANTS

        try:
            return PLANTS[self.name]
        except KeyError:
            raise ValueError(f"unknown plant {self.name!r}: choose from {sorted(PLANTS)}") from None

    @property
    def model_identifier(self) -> str:
        return self.spec.model_identifier

    @property
    def digest(self) -> str:
        s = self.spec
        return _digest(PLANT_DIR, s.modules, s.data_files)

    def build(self, out: Path) -> Path:
        s = self.spec
        digest = self.digest
        pkg = f"plantmodels_{s.model_identifier.lower()}_{digest}"
        module, _, cls = s.slave.partition(":")
        source = _entry(pkg, module, cls, s.model_identifier, f"plant {s.name}")
        return packaging.build_fmu(s.model_identifier, source, PLANT_DIR, s.modules, pkg, out, s.units, s.title,
                                   s.summary, s.equations, extra_files=s.data_files, build_info={"digest": digest},
                                   resource_files=s.resource_files())


@dataclass(frozen=True)
class NativePlantSpec:
    """The native (C) twin of a plant FMU for FMI version ``fmi``, built by plant_models' own native build."""

    name: str = "two_link"
    fmi: int = 2

    @property
    def model_identifier(self) -> str:
        return PlantSpec(self.name).model_identifier + NATIVE_SUFFIX[self.fmi]

    @property
    def digest(self) -> str:
        from plant_models.native.build import native_sources

        return packaging.source_digest(native_sources(self.name, self.fmi), None, f"{self.name}{self.fmi}")

    def build(self, out: Path) -> Path:
        from plant_models.native.build import build_native_plant

        info = {"model_identifier": self.model_identifier, "digest": self.digest, "native": True,
                "fmi_version": self.fmi}
        return build_native_plant(self.name, out, resources={packaging.BUILD_INFO: json.dumps(info, indent=1)},
                                  fmi_version=self.fmi)


def native_available() -> bool:
    """True if this machine can build the native FMUs (a C compiler and fmpy's FMI headers)."""
    from .ccompiler import find_compiler, fmi_headers

    try:
        fmi_headers()
    except (FileNotFoundError, ImportError):
        return False
    return find_compiler() is not None


def no_compiler_note() -> str:
    """What ``pcvg build`` says when it cannot build the native FMUs (the ``$CC`` value tried, if any)."""
    from .ccompiler import compiler_problem

    why = compiler_problem() or "fmpy's FMI headers are missing"
    return (f"{why}: building the Python (pythonfmu) FMUs only; install a C compiler (e.g. apt install gcc) or fix CC "
            "for the native FMUs")


@dataclass(frozen=True)
class ReferenceSpec:
    """The reference-trajectory FMU of the Elfin3 experiments (pcvg_fmu side)."""

    model_identifier: str = REFERENCE_MODEL_IDENTIFIER

    @property
    def digest(self) -> str:
        return _digest(PACKAGE_DIR, REFERENCE_FILES, REFERENCE_DATA)

    def build(self, out: Path) -> Path:
        digest = self.digest
        pkg = f"pcvgref_{self.model_identifier.lower()}_{digest}"
        source = _entry(pkg, "fmi.slaves.reference", "ReferenceSlave", self.model_identifier,
                        "Elfin3 reference trajectories")
        return packaging.build_fmu(self.model_identifier, source, PACKAGE_DIR, REFERENCE_FILES, pkg, out, UNITS,
                                   "Elfin3 reference trajectories",
                                   "Reference trajectories of the paper's Elfin3 experiments (Cases 1-5) as an FMI 2.0 "
                                   "co-simulation FMU: outputs q_ref, dq_ref, ddq_ref for six joints and the desired "
                                   "tool point.", REFERENCE_EQUATIONS, extra_files=REFERENCE_DATA,
                                   build_info={"digest": digest})


def read_friction_file(path):
    """``(FrictionModel, data)`` of a friction JSON (``pcvg identify-friction`` output); :class:`~pcvg_fmu.io.InputError`
    naming the file if it is missing, malformed or not a friction model."""
    from ..core.friction import FrictionModel
    from ..io import InputError, load_json_file

    data = load_json_file(path, "friction parameters file")
    try:
        return FrictionModel.from_dict(data), data
    except (ValueError, TypeError, KeyError, AttributeError) as exc:
        raise InputError(f"{path}: {' '.join(str(exc).split())}") from None


def friction_start_values(path, n_joints: int, joint: int | None = None) -> dict:
    """Controller parameters ``friction_g1[i]`` ... from a friction JSON (``pcvg identify-friction`` output).

    A file with n joints sets every joint; a one-joint file sets ``joint``
    (1-based), or the joint recorded in its fit section.  :class:`~pcvg_fmu.io.InputError` names the file
    (or the option) when it does not fit.
    """
    from ..core.friction import PARAMETER_NAMES
    from ..io import InputError

    model, data = read_friction_file(path)
    rows = model.rows()
    if model.n_joints == n_joints:
        targets = list(range(1, n_joints + 1))
    elif model.n_joints == 1:
        joint = joint or (data.get("fit") or {}).get("joint")
        if joint is None:
            raise InputError(f"{path} holds one joint's friction: say which joint it is for (--friction-joint N)")
        if not 1 <= int(joint) <= n_joints:
            raise InputError(f"--friction-joint {joint}: must be between 1 and {n_joints}")
        targets = [int(joint)]
    else:
        raise InputError(f"{path} holds {model.n_joints} joints' friction; the controller has {n_joints}")
    out = {}
    for j, row in zip(targets, rows):
        for name, value in zip(PARAMETER_NAMES, row):
            out[f"friction_{name}[{j}]"] = value
    return out


def default_start_values(kind: str, n_joints: int, friction=None, friction_joint=None) -> dict:
    """Start values baked into a controller FMU beyond the parameter defaults.

    Six-joint FMUs start with the gains tuned for the simulated Elfin3; a
    friction file (``pcvg identify-friction``) sets the PPC-VGFESO's friction
    model.  Every FMU with an observer starts it from the measured position
    (``observer_start = 1``), so that absolute joint angles work; the paper's
    studies pass their own ``observer_start = 0``.
    """
    values = {}
    family = kind_family(kind)                          # PPC-VGFESO-AS starts from PPC-VGFESO's gains
    if n_joints == ELFIN_JOINTS:
        from ..core.params import flat_params
        from ..gains import elfin_controller_params

        tuned = elfin_controller_params().get(family)        # a kind the Elfin3 study has not tuned: defaults
        if tuned is not None:
            values.update(flat_params(tuned))
    if friction is not None and family == "ppc_vgfeso":
        values.update(friction_start_values(friction, n_joints, friction_joint))
    from ..core.params import flat_params as _flat
    from ..core.controllers.registry import default_params

    if "observer_start" in _flat(default_params(kind, n_joints)):
        values["observer_start"] = 1.0      # the FMUs work with whatever angles a master feeds them
    return values


def start_values_for(kind: str, n_joints: int, values: dict) -> dict:
    """The entries of ``values`` (``{"k2[1]": 30, ...}``) that controller ``kind`` with ``n_joints`` has; {} if
    it lacks any of them (the file is for another controller or joint count)."""
    from ..core.controllers.registry import default_params
    from ..core.params import flat_params

    names = flat_params(default_params(kind, n_joints))
    return dict(values) if values and set(values) <= set(names) else {}


def fmu_specs(joints=(2, 6), kinds=BUILD_ORDER, plants=("two_link", "elfin3"), reference=True, friction=None,
              friction_joint=None, python=True, native=(2, 3), start_values=None, all_reals=False) -> list:
    """The specs of the FMUs to build: ``kinds`` x ``joints`` controllers, then ``plants`` and the reference.

    ``python``: the pythonfmu FMUs; ``native``: the FMI versions of the native (C) twins to add, ``()`` for
    none.  ``start_values``: controller start values (``pcvg tune``'s ``controller`` section) baked into the
    controller FMUs that have every one of those parameters.  ``all_reals``: also the FMI 2 native controllers
    with every variable a Real (``<id>_fmi2_reals.fmu``, for bridges such as ROS 2 fmi_adapter).
    """
    from .native_build import NativeControllerSpec

    specs = []
    for n in joints:
        for k in kinds:
            merged = default_start_values(k, n, friction, friction_joint)
            merged.update(start_values_for(k, n, start_values or {}))
            values = tuple(sorted(merged.items()))
            if python:
                specs.append(ControllerSpec(k, n, values))
            specs += [NativeControllerSpec(k, n, fmi, values) for fmi in native]
            if all_reals and 2 in native:
                specs.append(NativeControllerSpec(k, n, 2, values, all_reals=True))
    if python:
        specs += [PlantSpec(p) for p in plants]
    specs += [NativePlantSpec(p, fmi) for p in plants for fmi in native]
    if reference and python:
        specs.append(ReferenceSpec())
    return specs


def _is_current(spec, fmu_dir: Path) -> bool:
    info = packaging.read_build_info(fmu_dir / f"{spec.model_identifier}.fmu")
    return info is not None and info.get("digest") == spec.digest


def ensure_fmus(fmu_dir=DEFAULT_OUT, kinds=KIND_ORDER, joints=(2,), plants=("two_link",), reference=False,
                log=None, native=False) -> list[Path]:
    """Build the FMUs that are missing from ``fmu_dir`` or stale (built from other sources); return those built.

    ``native``: the native FMI 2 twins instead of the pythonfmu FMUs (CompilerMissing if there is no compiler).
    """
    fmu_dir = Path(fmu_dir)
    if native and not native_available():
        from .ccompiler import CompilerMissing, compiler_problem

        raise CompilerMissing(f"{compiler_problem() or 'fmpy FMI headers missing'}: the native FMUs cannot be built "
                              "(install a C compiler, e.g. apt install gcc, or fix CC; without --native the pythonfmu "
                              "FMUs need none)")
    specs = fmu_specs(joints, kinds, plants, reference, python=not native, native=(2,) if native else ())
    todo = [s for s in specs if not _is_current(s, fmu_dir)]
    built = []
    for k, spec in enumerate(todo, start=1):
        if log:
            log(f"[{k}/{len(todo)}] building {fmu_dir / spec.model_identifier}.fmu")
        built.append(spec.build(fmu_dir))
    return built


def build_all(out=DEFAULT_OUT, joints=(2, 6), kinds=BUILD_ORDER, plants=True, progress=None,
              friction=None, friction_joint=None, native=None, note=None, start_values=None,
              all_reals=False) -> list[Path]:
    """Build the controller FMUs for ``joints`` x ``kinds`` and (``plants``) the plant and reference FMUs into ``out``.

    ``friction``: a friction parameters JSON (``pcvg identify-friction``) whose
    values become the friction start values of the PPC-VGFESO FMUs.  ``native``: also the native twins
    (None: if a C compiler is found; ``note`` is told when it is not).
    """
    out = Path(out)
    from plant_models.fmi.specs import PLANTS

    if native is None:
        native = native_available()
        if not native and note:
            note(no_compiler_note())
    if start_values and not any(start_values_for(k, n, start_values) for k in kinds for n in joints):
        raise ValueError(f"the start values ({', '.join(sorted(start_values)[:4])}, ...) fit no controller of "
                         f"{', '.join(kinds)} for {', '.join(map(str, joints))} joints")
    specs = fmu_specs(joints, kinds, tuple(PLANTS) if plants else (), bool(plants), friction, friction_joint,
                      native=(2, 3) if native else (), start_values=start_values, all_reals=all_reals)
    built = []
    for k, spec in enumerate(specs, start=1):
        if progress:
            progress(k, len(specs), spec.model_identifier)
        built.append(spec.build(out))
    return built


def _print_progress(k, total, name):
    print(f"[{k}/{total}] building {name}.fmu", file=sys.stderr, flush=True)


def main(argv=None) -> int:
    """``python -m build_scripts.build_fmus``: the same as ``pcvg build``."""
    import argparse

    parser = argparse.ArgumentParser(description="Build every FMU of pcvg-fmu")
    parser.add_argument("--joints", type=int, nargs="+", default=[2, 6], help="joint counts of the controller FMUs")
    parser.add_argument("--out", default=str(DEFAULT_OUT), help="output folder (default dist/fmus)")
    parser.add_argument("--friction", help="friction parameters JSON for the PPC-VGFESO FMUs' start values")
    parser.add_argument("--friction-joint", type=int, help="joint of a one-joint friction file")
    args = parser.parse_args(argv)
    for path in build_all(args.out, tuple(args.joints), progress=_print_progress, friction=args.friction,
                          friction_joint=args.friction_joint, note=lambda m: print(m, file=sys.stderr)):
        print(path)
    return 0
