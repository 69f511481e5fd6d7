"""Native (C) controller FMUs, FMI 2.0 and FMI 3.0: the variables from the registry, the generated header,
the model descriptions, the compile and the archive.

The C sources are in ``pcvg_fmu/native/``, in the plant side's shape (one framework, one model per build):
``pcvg_law.h`` (the contract between the framework and a law), one law file each (``ppc_vgfeso.c`` and
``ppc_vgfeso_as.c`` over ``ppc_family.c``, ``adrc.c``, ``pid.c``: mirrors of :mod:`pcvg_fmu.core`, their data
one struct) over the shared kernels (``pcvg_kernels.c``), ``pcvg_model.c`` (variables, rules and doStep, the
twin of :mod:`pcvg_fmu.fmi.slaves.controller`) and one entry-point file per FMI version.  What differs from FMU to FMU
(kind, joint count, start values, the range table, the value-reference table, the instantiation token) is
generated here into ``pcvg_config.h``, from the same registry and validation table as the pythonfmu FMUs,
so the two twins have the same variables, units, descriptions, start values, bounds and rules.

FMI 2: one ScalarVariable per value, named and ordered exactly as in the pythonfmu FMU (``q[1]``,
value references from 0).  FMI 3: value reference 0 is ``time``; every per-joint quantity is one array
variable (``q``, ``tau``, ``k2``, ``friction_g1`` ... with ``<Dimension start="n"/>``).

The XML writers have one shape, the same in :mod:`plant_models.native.generate` (written in both, as neither
package imports the other): :func:`model_description` (kind, joint count, FMI version, values, variables,
identifier, token, sources) writes both FMI versions, the version a parameter, through one helper per part of
the file, in the file's order: ``_header`` (the root and its attributes), ``_cosim`` (``CoSimulation``, with FMI
2's ``SourceFiles``), ``_units`` (``UnitDefinitions`` of the units used), ``_common`` (``LogCategories`` and
``DefaultExperiment``), ``_variables`` (``ModelVariables``; it returns what ``ModelStructure`` refers to a
variable by) and ``_structure`` (``ModelStructure``); :func:`build_description` (identifier, sources, compiler
options) writes ``sources/buildDescription.xml``. Both files are serialised by ``_pretty`` (minidom, two-space
indent, UTF-8 declaration). tests/fmi/test_writer_shape.py keeps the two writers' output in the same shape.
"""
from __future__ import annotations

import json
import math
import shutil
import tempfile
import uuid
import zipfile
from dataclasses import dataclass
from pathlib import Path
from xml.dom.minidom import parseString
from xml.etree import ElementTree as ET

from ..core.controllers.registry import INPUTS, PARAMETER_BOUNDS, default_params, get_kind
from ..core.params import PARAMETER_RANGES, flat_params
from . import ccompiler, packaging
from .margins import margins_section
from .naming import UNITS, model_identifier

__all__ = ["NATIVE_DIR", "NATIVE_SOURCES", "LAW_SOURCES", "ALL_REALS_SUFFIX", "all_reals", "non_real_values", "Value", "controller_values", "fmi3_variables", "config_header",
           "model_description", "NativeControllerSpec", "HOST_NOTE", "STATE_VERSION"]

NATIVE_DIR = Path(__file__).resolve().parent.parent / "native"
#: What every native controller compiles: the floating-point contract, the law contract, the kernels the laws
#: share, the model (variables, rules, doStep) and the FMI-version-independent framework under both glue files.
NATIVE_SOURCES = ("pcvg_fp.h", "pcvg_law.h", "pcvg_kernels.h", "pcvg_kernels.c", "pcvg_model.h", "pcvg_model.c",
                  "pcvg_framework.h", "pcvg_framework.c")
_PPC_FAMILY = ("ppc_family.h", "ppc_family.c")
#: Each law's own files (pcvg_law.h: one law per build); the first header is the one pcvg_config.h includes.
LAW_SOURCES = {"ppc_vgfeso": ("ppc_vgfeso.h", "ppc_vgfeso.c", *_PPC_FAMILY),
               "ppc_vgfeso_as": ("ppc_vgfeso_as.h", "ppc_vgfeso_as.c", *_PPC_FAMILY),
               "adrc": ("adrc.h", "adrc.c"), "pid": ("pid.h", "pid.c")}
#: The thin FMI entry points of each version.
GLUE = {2: "fmi2_glue.c", 3: "fmi3_glue.c"}
#: Bumped when the layout of the state block changes (serialized states of another version are refused).
STATE_VERSION = 3

HOST_NOTE = ("This FMU is native: its binary is C99 compiled for linux64 and needs only libc and libm (no Python). "
             "Its C sources are in sources/ (with buildDescription.xml for FMI 3), so a tool can rebuild it for "
             "another platform.")

#: The doStep contract (pcvg_fmu.fmi.compat.StepContract, slaves.controller) as the C side needs it.
from .compat import StepContract  # noqa: E402
from .slaves.controller import INPUT_LIMITS, MAX_TICKS_PER_STEP, TICK_TOLERANCE  # noqa: E402

_FLOAT_MAX = 1.7976931348623157e308


@dataclass(frozen=True)
class Value:
    """One value of a controller FMU, by its flat index (parameters, inputs, outputs)."""

    name: str              # FMI 2 name, "k2[1]", "sample_period"
    base: str              # without the joint index
    joint: int | None      # 1-based, None for a scalar
    causality: str         # parameter, input, output
    variability: str       # fixed, continuous, discrete
    boolean: bool
    unit: str
    description: str
    start: float | None
    lo: float = -_FLOAT_MAX
    hi: float = _FLOAT_MAX
    lo_open: bool = False
    rule: str = "must be finite"
    init_deps: tuple = ()


def _joint(name: str) -> int | None:
    return int(name.partition("[")[2].rstrip("]")) if "[" in name else None


def controller_values(kind_key: str, n: int, start_values=None) -> list[Value]:
    """Every value of the controller FMU, in flat order (= the pythonfmu FMU's variable order)."""
    kind = get_kind(kind_key)
    par = flat_params(default_params(kind_key, n))
    for key, value in dict(start_values or {}).items():
        if key not in par:
            raise ValueError(f"start value for unknown parameter {key!r} of {kind_key}")
        par[key] = float(value)
    values = []
    for key, start in par.items():
        base, joint = key.partition("[")[0], _joint(key)
        unit, desc = kind.parameter_info(key)
        rng = PARAMETER_RANGES.get(base)
        extra = {}
        if rng is not None:
            extra = dict(lo=rng.lo, hi=min(rng.hi, _FLOAT_MAX) if rng.hi != math.inf else math.inf,
                         lo_open=rng.lo_open, rule=rng.rule + (" s" if base == "sample_period" else ""))
        values.append(Value(key, base, joint, "parameter", "fixed", False, unit,
                            desc + (f" of joint {joint}" if joint else ""), float(start), **extra))
    for sig in INPUTS:
        for i in range(1, n + 1):
            values.append(Value(f"{sig.name}[{i}]", sig.name, i, "input", "continuous", False, sig.unit,
                                f"{sig.description}, joint {i}", 0.0))
    for sig in kind.outputs:
        for i in range(1, n + 1):
            deps = tuple(f"{p}[{i}]" for p in ("mu0", "rho1", "rho2")) if sig.name.startswith(("e_upper", "e_lower")) else ()
            values.append(Value(f"{sig.name}[{i}]", sig.name, i, "output",
                                "discrete" if sig.boolean else "continuous", sig.boolean, sig.unit,
                                f"{sig.description}, joint {i}", None, init_deps=deps))
    return values


@dataclass(frozen=True)
class Variable:
    """One FMI variable over the flat values: ``count`` values from ``first`` with ``stride`` (first -1: time)."""

    vr: int
    name: str
    first: int
    count: int
    stride: int
    values: tuple          # the Value records it covers


def fmi2_variables(values) -> list[Variable]:
    return [Variable(k, v.name, k, 1, 1, (v,)) for k, v in enumerate(values)]


def fmi3_variables(values) -> list[Variable]:
    """Value reference 0 is time; then one array per per-joint quantity, in the order of first appearance."""
    groups: dict[str, list[int]] = {}
    for k, v in enumerate(values):
        groups.setdefault(v.base, []).append(k)
    out = [Variable(0, "time", -1, 1, 1, ())]
    for base, idx in groups.items():
        stride = idx[1] - idx[0] if len(idx) > 1 else 1
        if any(b - a != stride for a, b in zip(idx, idx[1:])):
            raise ValueError(f"{base}: its values are not evenly spaced in the flat order")
        out.append(Variable(len(out), base, idx[0], len(idx), stride, tuple(values[k] for k in idx)))
    return out


# ------------------------------------------------------------------ the generated header
def _c_double(x: float) -> str:
    if math.isinf(x):
        return "HUGE_VAL" if x > 0 else "-HUGE_VAL"
    return repr(float(x))


def _c_string(text: str) -> str:
    return json.dumps(text)        # a C string literal for ASCII text


def _signal_enum(name: str) -> str:
    return f"PCVG_SIG_{name.upper()}"


def config_header(kind_key: str, n: int, values, variables, identifier: str, token: str) -> str:
    """``pcvg_config.h`` for one FMU."""
    kind = get_kind(kind_key)
    params = [v for v in values if v.causality == "parameter"]

    def arr(ctype, name, items, per_line=6):
        rows = [", ".join(items[i:i + per_line]) for i in range(0, len(items), per_line)]
        return f"static const {ctype} {name}[] = {{\n    " + ",\n    ".join(rows) + "\n};\n"

    limits = [_c_double(INPUT_LIMITS[s.name]) for s in INPUTS]
    table = ",\n    ".join(
        f"{{{var.vr}, {var.first}, {var.count}, {var.stride}, "
        f"{'PCVG_TYPE_TIME' if var.first < 0 else 'PCVG_TYPE_BOOLEAN' if var.values[0].boolean else 'PCVG_TYPE_REAL'}}}"
        f"  /* {var.name} */" for var in variables)
    return f"""/* pcvg_config.h: generated by pcvg_fmu.fmi.native_build for {identifier}; do not edit. */
#ifndef PCVG_CONFIG_H
#define PCVG_CONFIG_H
#include <math.h>

#define PCVG_N {n}
#define PCVG_NPAR {len(params)}
#define PCVG_NOUT {len(kind.outputs)}
#define PCVG_MODEL_IDENTIFIER {_c_string(identifier)}
#define PCVG_TOKEN {_c_string(token)}
#define PCVG_STATE_VERSION {STATE_VERSION}u
#define PCVG_MAX_STEP {_c_double(StepContract.MAX_STEP)}
#define PCVG_TIME_TOLERANCE {_c_double(StepContract.TIME_TOLERANCE)}
#define PCVG_MAX_TICKS {MAX_TICKS_PER_STEP}
#define PCVG_TICK_TOLERANCE {_c_double(TICK_TOLERANCE)}

{arr("double", "pcvg_par_start", [_c_double(v.start) for v in params])}
{arr("double", "pcvg_par_lo", [_c_double(v.lo) for v in params])}
{arr("double", "pcvg_par_hi", [_c_double(v.hi) for v in params])}
{arr("unsigned char", "pcvg_par_lo_open", [str(int(v.lo_open)) for v in params], 20)}
{arr("char *const", "pcvg_par_name", [_c_string(v.name) for v in params], 8)}
{arr("char *const", "pcvg_par_rule", [_c_string(v.rule) for v in params], 3)}
{arr("int", "pcvg_out_signal", [_signal_enum(s.name) for s in kind.outputs], 4)}
{arr("unsigned char", "pcvg_out_boolean", [str(int(s.boolean)) for s in kind.outputs], 20)}
{arr("char *const", "pcvg_out_name", [_c_string(s.name) for s in kind.outputs], 8)}
{arr("double", "pcvg_input_limit", limits)}
enum {{ PCVG_TYPE_REAL = 0, PCVG_TYPE_BOOLEAN = 1, PCVG_TYPE_TIME = 2 }};
typedef struct {{ unsigned vr; int first; int count; int stride; int type; }} pcvg_var;
#define PCVG_NVARS {len(variables)}
static const pcvg_var pcvg_var_table[PCVG_NVARS] = {{
    {table}
}};

#include "{LAW_SOURCES[kind_key][0]}"
#endif
"""


# ------------------------------------------------------------------ model descriptions
# The writer's shape is plant_models.native.generate's (see the top of this module): model_description ->
# _header, _cosim, _units, _common, _variables, _structure, then _pretty; build_description -> _pretty.
def _num(x) -> str:
    return repr(float(x))


def _bounds(v: Value) -> dict:
    lo, hi = PARAMETER_BOUNDS.get(v.base, (None, None)) if v.causality == "parameter" else (None, None)
    out = {}
    if lo is not None:
        out["min"] = _num(lo)
    if hi is not None:
        out["max"] = _num(hi)
    return out


def _pretty(root: ET.Element) -> bytes:
    """The one serialisation of both files: minidom's pretty print, two-space indent, UTF-8 declaration."""
    return parseString(ET.tostring(root, encoding="utf-8")).toprettyxml(indent="  ", encoding="UTF-8")


def _header(fmi: int, identifier: str, token: str, description: str) -> ET.Element:
    """The root ``fmiModelDescription``: version, name, GUID (FMI 2) or instantiation token (FMI 3), description,
    the tool's header attributes, the naming convention (and FMI 2's event indicator count)."""
    from .metadata import header_attributes

    attrs = {"fmiVersion": f"{fmi}.0", "modelName": identifier,
             ("guid" if fmi == 2 else "instantiationToken"): token, "description": description,
             **header_attributes("native C build"), "variableNamingConvention": "structured"}
    if fmi == 2:
        attrs["numberOfEventIndicators"] = "0"
    return ET.Element("fmiModelDescription", attrs)


def _cosim(root, fmi: int, identifier: str, sources) -> None:
    """``CoSimulation`` with its capability flags; FMI 2 lists the C files in ``SourceFiles`` (FMI 3: in
    buildDescription.xml)."""
    attrs = {"modelIdentifier": identifier, "canHandleVariableCommunicationStepSize": "true",
             "canBeInstantiatedOnlyOncePerProcess": "false"}
    if fmi == 2:
        attrs.update(needsExecutionTool="false", canNotUseMemoryManagementFunctions="false",
                     canGetAndSetFMUstate="true", canSerializeFMUstate="true", canInterpolateInputs="false",
                     providesDirectionalDerivative="false", maxOutputDerivativeOrder="0")
    else:
        attrs.update(needsExecutionTool="false", canGetAndSetFMUState="true", canSerializeFMUState="true",
                     providesDirectionalDerivatives="false", providesAdjointDerivatives="false",
                     providesPerElementDependencies="false", hasEventMode="false",
                     providesIntermediateUpdate="false", canReturnEarlyAfterIntermediateUpdate="false",
                     maxOutputDerivativeOrder="0")
    node = ET.SubElement(root, "CoSimulation", attrs)
    if fmi == 2:
        files = ET.SubElement(node, "SourceFiles")
        for name in sources:
            if name.endswith(".c"):
                ET.SubElement(files, "File", name=name)


def _units(root, used) -> None:
    """``UnitDefinitions`` of the units the variables use, sorted; a unit without a definition is an error."""
    used = sorted(set(used))
    missing = set(used) - set(UNITS)
    if missing:
        raise ValueError(f"units without a definition: {sorted(missing)}")
    root.append(packaging.unit_definitions({u: UNITS[u] for u in used}))


def _common(root, fmi: int) -> None:
    """``LogCategories`` and ``DefaultExperiment``."""
    cats = ET.SubElement(root, "LogCategories")
    for name, text in (("logStatusWarning", "warnings"), ("logStatusDiscard", "refused steps (non-finite values)"),
                       ("logStatusError", "errors: bad parameters, bad calls"), ("logStatusFatal", "fatal errors"),
                       ("logAll", "every message")):
        ET.SubElement(cats, "Category", name=name, description=f"Log {text}.")
    ET.SubElement(root, "DefaultExperiment", startTime="0.0", stopTime="10.0", stepSize="0.001")


def _variables(root, fmi: int, variables) -> dict:
    """``ModelVariables``: FMI 2, one ScalarVariable per value; FMI 3, the time, then Float64 / Boolean scalars and
    arrays.  Returns what ``ModelStructure`` refers to a variable by: FMI 2, name -> index; FMI 3, name -> value
    reference."""
    mv = ET.SubElement(root, "ModelVariables")
    index_of = {}
    for var in variables:
        if var.first < 0:
            ET.SubElement(mv, "Float64", name="time", valueReference="0", causality="independent",
                          variability="continuous", description="simulation time", unit="s")
            continue
        v0 = var.values[0]
        attrs = {"name": var.name, "valueReference": str(var.vr),
                 "description": v0.description if fmi == 2 else v0.description.rsplit(" of joint", 1)[0].rsplit(
                     ", joint", 1)[0],
                 "causality": v0.causality, "variability": v0.variability}
        if fmi == 2:
            sv = ET.SubElement(mv, "ScalarVariable", attrs)
            index_of[var.name] = len(index_of) + 1
            typed = {} if v0.boolean else {"unit": v0.unit} if v0.unit else {}
            if v0.start is not None:
                typed["start"] = _num(v0.start)
            if not v0.boolean:
                typed.update(_bounds(v0))
            ET.SubElement(sv, "Boolean" if v0.boolean else "Real", typed)
        else:
            if not v0.boolean and v0.unit:
                attrs["unit"] = v0.unit
            if not v0.boolean:
                attrs.update(_bounds(v0))
            if v0.start is not None:
                attrs["start"] = " ".join(_num(v.start) for v in var.values)
            node = ET.SubElement(mv, "Boolean" if v0.boolean else "Float64", attrs)
            if v0.joint is not None:
                ET.SubElement(node, "Dimension", start=str(var.count))
    return index_of if fmi == 2 else {var.name: var.vr for var in variables}


def _structure(root, fmi: int, variables, ref) -> None:
    """``ModelStructure``: the outputs (no direct feedthrough) and the initial unknowns with their dependencies
    (FMI 2: ``Outputs`` / ``InitialUnknowns`` by index; FMI 3: ``Output`` / ``InitialUnknown`` by value reference)."""
    ms = ET.SubElement(root, "ModelStructure")
    outputs = [var for var in variables if var.first >= 0 and var.values[0].causality == "output"]
    if fmi == 2:
        out_node = ET.SubElement(ms, "Outputs")
        for var in outputs:
            ET.SubElement(out_node, "Unknown", index=str(ref[var.name]), dependencies="")
        init_node = ET.SubElement(ms, "InitialUnknowns")
        for var in outputs:
            deps = " ".join(str(ref[d]) for d in var.values[0].init_deps)
            ET.SubElement(init_node, "Unknown", index=str(ref[var.name]), dependencies=deps)
    else:
        for var in outputs:
            ET.SubElement(ms, "Output", valueReference=str(var.vr), dependencies="")
        for var in outputs:
            deps = sorted({ref[d.partition("[")[0]] for v in var.values for d in v.init_deps})
            ET.SubElement(ms, "InitialUnknown", valueReference=str(var.vr), dependencies=" ".join(map(str, deps)))


def model_description(kind_key: str, n: int, fmi: int, values, variables, identifier: str, token: str,
                      sources) -> bytes:
    """modelDescription.xml of the native FMU, FMI ``fmi`` (2 or 3)."""
    kind = get_kind(kind_key)
    description = f"{kind.title} joint controller for {n} joints (Chen et al., Symmetry 2024, 16, 423), native C"
    root = _header(fmi, identifier, token, description)
    _cosim(root, fmi, identifier, sources)
    _units(root, (v.unit for v in values if v.unit))
    _common(root, fmi)
    ref = _variables(root, fmi, variables)
    _structure(root, fmi, variables, ref)
    return _pretty(root)


#: buildDescription.xml's compilerOptions: what the arithmetic depends on (the sources state it too).
COMPILER_OPTIONS = "-ffp-contract=off"


def build_description(identifier: str, sources, compiler_options: str = COMPILER_OPTIONS) -> bytes:
    """sources/buildDescription.xml (FMI 3): how a tool rebuilds the binary (the C files, C99, libm)."""
    root = ET.Element("fmiBuildDescription", fmiVersion="3.0")
    cfg = ET.SubElement(root, "BuildConfiguration", modelIdentifier=identifier)
    attrs = {"language": "C99"}
    if compiler_options:
        attrs["compilerOptions"] = compiler_options
    files = ET.SubElement(cfg, "SourceFileSet", attrs)
    for name in sources:
        if name.endswith(".c"):
            ET.SubElement(files, "SourceFile", name=name)
    ET.SubElement(cfg, "Library", name="m")
    return _pretty(root)


def _doc_rows(values, variables, fmi: int):
    rows = []
    for var in variables:
        if var.first < 0:
            rows.append(("time", "Float64", "independent", "continuous", "s", "", "", "simulation time"))
            continue
        v0 = var.values[0]
        b = _bounds(v0)
        bounds = f"{b.get('min', '')} .. {b.get('max', '')}" if b else ""
        typ = ("Boolean" if v0.boolean else ("Real" if fmi == 2 else "Float64")) + (
            f"[{var.count}]" if fmi == 3 and v0.joint is not None else "")
        start = " ".join(_num(v.start) for v in var.values) if v0.start is not None else ""
        rows.append((var.name, typ, v0.causality, v0.variability, v0.unit, start, bounds, v0.description))
    return rows


# ------------------------------------------------------------------ the build
#: The model identifier's suffix of a controller FMU whose every variable is a Real.
ALL_REALS_SUFFIX = "_reals"


def non_real_values(values) -> list[Value]:
    """The values of an FMI 2 controller FMU that are not Reals (today: the Boolean outputs)."""
    return [v for v in values if v.boolean]


def all_reals(values) -> list[Value]:
    """``values`` with every Boolean output a Real output: 1.0 for true, 0.0 for false (same value reference)."""
    from dataclasses import replace

    return [replace(v, boolean=False, unit="1", description=f"{v.description} (1.0 = true, 0.0 = false)")
            if v.boolean else v for v in values]


def _digest(extra: str) -> str:
    core = Path(__file__).resolve().parent.parent / "core"
    files = [NATIVE_DIR / f for f in (*NATIVE_SOURCES,
                                      *sorted({f for law in LAW_SOURCES.values() for f in law}), *GLUE.values())]
    files += sorted(core.rglob("*.py")) + [Path(__file__), Path(packaging.__file__)]
    return packaging.source_digest(files, None, extra)


@dataclass(frozen=True)
class NativeControllerSpec:
    """The native twin of a controller FMU: ``kind`` for ``n_joints``, FMI version ``fmi`` (2 or 3)."""

    kind: str
    n_joints: int
    fmi: int = 2
    start_values: tuple = ()
    #: Every variable a Real (FMI 2 only): the Boolean outputs (``saturated[i]``, ``inside[i]``, ...) as 0.0 / 1.0,
    #: for FMU bridges that read every variable as a Real (ROS 2 fmi_adapter).  Model identifier ``..._reals``.
    all_reals: bool = False

    def __post_init__(self):
        if self.all_reals and self.fmi != 2:
            raise ValueError("all_reals: the FMI 2 twin only (FMI 3 bridges read Booleans as Booleans)")

    @property
    def model_identifier(self) -> str:
        return model_identifier(self.kind, self.n_joints, native=self.fmi) + (ALL_REALS_SUFFIX if self.all_reals else "")

    @property
    def digest(self) -> str:
        return _digest(json.dumps(dict(self.start_values), sort_keys=True) + f"{self.kind}{self.n_joints}{self.fmi}"
                       + ("reals" if self.all_reals else ""))

    def build(self, out: Path) -> Path:
        kind = get_kind(self.kind)
        ident, digest = self.model_identifier, self.digest
        token = "{" + str(uuid.uuid5(uuid.NAMESPACE_URL, f"pcvg-fmu:{ident}:{digest}")) + "}"
        values = controller_values(self.kind, self.n_joints, dict(self.start_values))
        if self.all_reals:
            values = all_reals(values)
        variables = (fmi2_variables if self.fmi == 2 else fmi3_variables)(values)
        law = LAW_SOURCES[self.kind]
        sources = (*NATIVE_SOURCES, *law, "pcvg_config.h", GLUE[self.fmi])
        out = Path(out)
        out.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryDirectory(prefix="pcvg_native_") as tmp:
            tmp = Path(tmp)
            src = tmp / "sources"
            src.mkdir()
            for name in (*NATIVE_SOURCES, *law, GLUE[self.fmi]):
                shutil.copyfile(NATIVE_DIR / name, src / name)
            (src / "pcvg_config.h").write_text(
                config_header(self.kind, self.n_joints, values, variables, ident, token), encoding="utf-8")
            binary = ccompiler.compile_shared([src / f for f in sources if f.endswith(".c")],
                                              tmp / f"{ident}.so", include_dirs=[src, ccompiler.fmi_headers()])
            md = model_description(self.kind, self.n_joints, self.fmi, values, variables, ident, token, sources)
            title = f"{kind.title} controller, {self.n_joints} joints (native, FMI {self.fmi}.0)"
            doc = packaging.documentation_page(title, kind.summary.replace("as an FMI 2.0 co-simulation FMU (pcvg-fmu)",
                                               f"as a native FMI {self.fmi}.0 co-simulation FMU (pcvg-fmu)"),
                                               HOST_NOTE, kind.equations + margins_section(self.kind, self.n_joints,
                                                                                           dict(self.start_values)),
                                               _doc_rows(values, variables, self.fmi))
            info = {"model_identifier": ident, "digest": digest, "native": True, "fmi_version": self.fmi,
                    "kind": self.kind, "n_joints": self.n_joints}
            platform = "linux64" if self.fmi == 2 else "x86_64-linux"
            final = out / f"{ident}.fmu"
            from ..io import atomic_path

            with atomic_path(final) as partial:
                with zipfile.ZipFile(partial, "w", zipfile.ZIP_DEFLATED) as zf:
                    zf.writestr("modelDescription.xml", md)
                    zf.write(binary, f"binaries/{platform}/{ident}.so")
                    for name in sources:
                        zf.write(src / name, f"sources/{name}")
                    if self.fmi == 3:
                        zf.writestr("sources/buildDescription.xml", build_description(ident, sources))
                    zf.writestr("documentation/index.html", doc)
                    zf.writestr(f"resources/{packaging.BUILD_INFO}", json.dumps(info, indent=1, sort_keys=True))
        return final
