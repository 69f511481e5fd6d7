"""What the native plant FMUs are made of besides their C sources, generated from the Python plants.

Nothing is retyped: the variables (names, value references, causality, variability, units, descriptions,
start values, bounds, dependencies) are read from an instance of the Python plant's pythonfmu slave class
(``plant_models.fmi.specs.PLANTS[name].slave``), the parameter limits from :mod:`plant_models.fmi.limits`,
the doStep contract from :mod:`plant_models.fmi.base`, and the Elfin3's kinematic and inertial figures
from its parameter class and kernels, written as ``repr`` of the floats (exact).

* :func:`plant_table`: the variables and the model's attributes, as plain data;
* :func:`fmi_variables`: the FMU's variables: FMI 2, the Python FMU's scalars; FMI 3, the time and the
  per-joint variables as arrays;
* :func:`config_header`: ``plant_config.h``, the header the C framework and model are compiled with;
* :func:`model_description` (FMI 2.0 and 3.0) and :func:`build_description` (FMI 3.0): ``modelDescription.xml``
  and ``sources/buildDescription.xml``;
* :func:`documentation_html`: ``documentation/index.html``.

The XML writers have one shape, the same in ``pcvg_fmu.fmi.native_build`` (written in both, as neither package
imports the other): :func:`model_description` (table, FMI version, identifier, token, sources) writes both FMI
versions, the version a parameter, through one helper per part of the file, in the file's order: ``_header``
(the root and its attributes), ``_cosim`` (``CoSimulation``, with FMI 2's ``SourceFiles``), ``_units``
(``UnitDefinitions`` of the units used), ``_common`` (``LogCategories`` and ``DefaultExperiment``),
``_variables`` (``ModelVariables``; it returns what ``ModelStructure`` refers to a variable by) and
``_structure`` (``ModelStructure``); :func:`build_description` (identifier, sources, compiler options) writes
``sources/buildDescription.xml``. Both files are serialised by ``_pretty`` (minidom, two-space indent, UTF-8
declaration). tests/fmi/test_writer_shape.py keeps the two writers' output in the same shape.
"""
from __future__ import annotations

import dataclasses
import html
import importlib
import itertools
import math
import re
import tempfile
from dataclasses import dataclass
from xml.dom.minidom import parseString
from xml.etree import ElementTree as ET

__all__ = ["Variable", "PlantTable", "FmiVariable", "NativeModel", "NATIVE_MODELS", "plant_table", "fmi_variables",
           "config_header", "model_description", "build_description", "documentation_html",
           "GENERATION_TOOL"]

GENERATION_TOOL = "plant_models.native"
#: The copyright line of every plant model description.
COPYRIGHT = "Copyright (c) 2026 the plant_models authors (MIT license)"


def generation_date() -> str:
    """xs:dateTime in UTC: ``SOURCE_DATE_EPOCH`` (the reproducible-builds convention) if set, else now.  Never part
    of the build digest or the GUID, which are of the sources."""
    import os
    import time

    epoch = os.environ.get("SOURCE_DATE_EPOCH")
    seconds = int(epoch) if epoch and epoch.strip().isdigit() else int(time.time())
    return time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime(seconds))


def header_attributes(table) -> dict:
    """author, version, license, copyright, generationTool (with the version) and generationDateAndTime."""
    return {"author": table.author, "version": table.version, "license": table.license, "copyright": COPYRIGHT,
            "generationTool": f"{GENERATION_TOOL} {table.version} (native C build)",
            "generationDateAndTime": generation_date()}
BASE_UNITS = ("kg", "m", "s", "A", "K", "mol", "cd", "rad")
#: The log categories the FMUs know (those of the Python plant FMUs).
LOG_CATEGORIES = (("logStatusWarning", "Log messages with fmi2Warning status."),
                  ("logStatusDiscard", "Log messages with fmi2Discard status."),
                  ("logStatusError", "Log messages with fmi2Error status."),
                  ("logStatusFatal", "Log messages with fmi2Fatal status."),
                  ("logAll", "Log all messages."))


@dataclass(frozen=True)
class NativeModel:
    """The C model of a plant: its source and header in ``plant_models/native/``."""

    source: str
    header: str


#: The one rigid-body engine: every arm described by an ArmDescription (the Elfin3, any URDF arm).
ENGINE = NativeModel("arm.c", "arm.h")
#: The engine's own sources, compiled into every plant over it.
ENGINE_SOURCES = ("arm_engine.c",)
ENGINE_HEADERS = ("arm_engine.h",)
#: plant name (a key of plant_models.fmi.specs.PLANTS) -> its C model.
NATIVE_MODELS = {"two_link": NativeModel("two_link.c", "two_link.h"), "elfin3": ENGINE}
#: The two-link plant's chain for the engine (relative to plant_models/; its link figures are the FMU's parameters).
TWO_LINK_CHAIN = "data/two_link.urdf"
#: The engine's longest chain (DRIVE_MAX_JOINTS of plant_drive.h).
ARM_MAX_JOINTS = 12


@dataclass(frozen=True)
class Variable:
    """One scalar variable of the Python plant FMU, in its value-reference order."""

    name: str
    value_reference: int
    causality: str              # "parameter", "input", "output"
    variability: str            # "fixed", "continuous"
    description: str
    unit: str
    start: float | None         # the start value the description states (None: calculated output)
    value: float                # what the Python slave holds at instantiation (the outputs' initial values)
    min: float | None
    max: float | None
    deps: tuple | None          # outputs: the inputs they depend on directly
    init_deps: tuple | None     # outputs: what they depend on at initialisation

    @property
    def base(self) -> str:
        """``q0[2]`` -> ``q0``."""
        return self.name.partition("[")[0]

    @property
    def indices(self) -> tuple[int, ...]:
        """``q0[2]`` -> ``(2,)``, ``disturbance_amplitude[1,2]`` -> ``(1, 2)``, ``m1`` -> ``()``."""
        inside = self.name.partition("[")[2].rstrip("]")
        return tuple(int(k) for k in inside.split(",")) if inside else ()


@dataclass(frozen=True)
class PlantTable:
    """A plant FMU as plain data: the spec, the slave class's attributes and its variables."""

    name: str
    spec: object                # plant_models.fmi.specs.PlantFmuSpec
    description: str
    author: str
    license: str
    version: str
    default_experiment: dict    # startTime, stopTime, stepSize (floats)
    variables: tuple[Variable, ...]
    arm: object = None          # plant_models.arms.ArmDescription of an arm over the engine (arm.c), else None
    python_twin: bool = True    # whether a pythonfmu FMU of the same variables exists

    def of(self, causality: str) -> list[Variable]:
        return [v for v in self.variables if v.causality == causality]


@dataclass(frozen=True)
class FmiVariable:
    """One variable of a native FMU: a Python scalar (FMI 2), or an array of them or the time (FMI 3)."""

    name: str
    value_reference: int
    causality: str              # "parameter", "input", "output", "independent"
    variability: str
    description: str
    unit: str | None
    elements: tuple             # the Python Variables, row-major ((): the independent variable)
    shape: tuple = ()           # () for a scalar, (n,) or (n, m) for an FMI 3 array

    def _same(self, attr):
        values = {getattr(e, attr) for e in self.elements}
        if len(values) != 1:
            raise ValueError(f"{self.name}: its elements differ in {attr}: {sorted(map(repr, values))}")
        return values.pop()

    @property
    def min(self):
        return self._same("min") if self.elements else None

    @property
    def max(self):
        return self._same("max") if self.elements else None

    def check(self) -> "FmiVariable":
        """Raise ValueError unless the elements share their bounds (one min and max per FMI 3 array)."""
        if self.elements:
            self._same("min")
            self._same("max")
        return self

    @property
    def starts(self):
        """The elements' start values, or None (calculated outputs, the independent variable)."""
        starts = [e.start for e in self.elements]
        return None if not starts or any(s is None for s in starts) else starts


#: FMI 3: the independent variable (value reference 0).
TIME_DESCRIPTION = "simulation time"


def _placeholder_description(members, shape) -> str:
    """The description of an array from its elements': ``joint 1`` -> ``joint i``, ``1st`` -> ``k-th``."""
    from ..fmi.base import ordinal

    first = members[0].description
    names = None
    if len(shape) == 1:     # "joint 1 (shoulder_pan_joint)": the joints' names move into a list at the end
        found = [re.search(rf"joint {m.indices[0]} \(([^()]*)\)", m.description) for m in members]
        if all(found):
            names = [f.group(1) for f in found]
            first = first.replace(f" ({names[0]})", "", 1)
            members = [dataclasses.replace(m, description=m.description.replace(f" ({n})", "", 1))
                       for m, n in zip(members, names)]
    template = first.replace("joint 1", "joint i") if shape else first
    if len(shape) == 2:
        template = template.replace("1st", "k-th")
    for m in members:
        expected = template.replace("joint i", f"joint {m.indices[0]}")
        if len(shape) == 2:
            expected = expected.replace("k-th", ordinal(m.indices[1]))
        if expected != m.description:
            raise ValueError(f"{m.name}: description {m.description!r} does not follow {template!r}")
    if names is not None:
        template += "; joints i = 1.." + str(len(names)) + ": " + ", ".join(names)
    return template + (" (element [i, k])" if len(shape) == 2 else "")


def fmi_variables(table, fmi_version: int = 2) -> list[FmiVariable]:
    """The variables of the native FMU: FMI 2, the Python FMU's scalars (same value references); FMI 3, the
    time (value reference 0), then one scalar or array per name of the Python FMU, in order of appearance."""
    if fmi_version == 2:
        return [FmiVariable(v.name, v.value_reference, v.causality, v.variability, v.description, v.unit, (v,))
                for v in table.variables]
    if fmi_version != 3:
        raise ValueError(f"fmi_version = {fmi_version!r}: 2 or 3")
    groups: dict[str, list] = {}
    for v in table.variables:
        groups.setdefault(v.base, []).append(v)
    out = [FmiVariable("time", 0, "independent", "continuous", TIME_DESCRIPTION, "s", ())]
    for base, members in groups.items():
        members = sorted(members, key=lambda v: v.indices)
        dims = {len(m.indices) for m in members}
        if len(dims) != 1:
            raise ValueError(f"{base}: a mix of scalar and indexed names")
        shape = tuple(max(m.indices[d] for m in members) for d in range(dims.pop()))
        if [m.indices for m in members] != list(itertools.product(*(range(1, n + 1) for n in shape))):
            raise ValueError(f"{base}: the indices of its elements do not fill a {shape} array")
        for attr in ("causality", "variability"):
            if len({getattr(m, attr) for m in members}) != 1:
                raise ValueError(f"{base}: its elements differ in {attr}")
        first = members[0]
        description = _placeholder_description(members, shape) if shape else first.description
        unit = first.unit
        if len({m.unit for m in members}) != 1:     # an arm with revolute and prismatic joints: one unit per element
            if len(shape) != 1:
                raise ValueError(f"{base}: its elements differ in unit")
            unit = None
            description += "; units per element: " + ", ".join(m.unit for m in members)
        out.append(FmiVariable(base if shape else first.name, len(out), first.causality, first.variability,
                               description, unit, tuple(members), shape).check())
    return out


def _enum_value(x) -> str:
    return getattr(x, "name", str(x))


def plant_table(name: str) -> PlantTable:
    """The variables and attributes of the Python plant FMU ``name``, read from an instance of its slave class."""
    from ..fmi.specs import PLANTS

    try:
        spec = PLANTS[name]
    except KeyError:
        raise ValueError(f"unknown plant {name!r}: choose from {sorted(PLANTS)}") from None
    module, _, cls_name = spec.slave.partition(":")
    cls = getattr(importlib.import_module(f"plant_models.{module}"), cls_name)
    return _slave_table(name, spec, cls, arm=getattr(cls, "ARM", None))


def arm_table(arm) -> PlantTable:
    """The variables of the plant FMU of an arm (:class:`plant_models.arms.ArmDescription`) over the engine:
    the arm contract of :class:`plant_models.fmi.arm.ArmSlave` for its joints."""
    from ..fmi.arm import arm_slave_class
    from ..fmi.specs import arm_spec

    if arm.n > ARM_MAX_JOINTS:
        raise ValueError(f"{arm.source}: {arm.n} moving joints: the engine takes at most {ARM_MAX_JOINTS} "
                         "(lock some with --joints)")
    return _slave_table(arm.name, arm_spec(arm), arm_slave_class(arm), arm=arm, python_twin=False)


def _slave_table(name, spec, cls, arm=None, python_twin=True) -> PlantTable:
    cls_name = cls.__name__
    with tempfile.TemporaryDirectory(prefix="plant_native_") as resources:
        slave = cls(instance_name="build", resources=resources)
    variables = []
    for vr, var in sorted(slave.vars.items()):
        if type(var).__name__ != "Real":
            raise ValueError(f"{cls_name}: {var.name} is a {type(var).__name__}: the native plants have Real "
                             "variables only")
        meta = slave.fmu_meta[var.name]
        causality = _enum_value(var.causality)
        start = getattr(var, "start", None)
        variables.append(Variable(
            name=var.name, value_reference=int(vr), causality=causality, variability=_enum_value(var.variability),
            description=var.description, unit=meta["unit"], start=None if start is None else float(start),
            value=float(var.getter()), min=meta["min"], max=meta["max"],
            deps=None if meta["deps"] is None else tuple(meta["deps"]),
            init_deps=None if meta["init_deps"] is None else tuple(meta["init_deps"])))
    refs = [v.value_reference for v in variables]
    if refs != list(range(len(refs))):
        raise ValueError(f"{cls_name}: value references {refs} are not 0, 1, 2, ...")
    ex = cls.default_experiment
    return PlantTable(name=name, spec=spec, description=cls.description, author=cls.author, license=cls.license,
                      version=cls.version,
                      default_experiment=dict(startTime=float(ex.start_time), stopTime=float(ex.stop_time),
                                              stepSize=float(ex.step_size)),
                      variables=tuple(variables), arm=arm, python_twin=python_twin)


# ------------------------------------------------------------------------------------------ plant_config.h
def _c_name(name: str) -> str:
    """``friction_stiction[1]`` -> ``FRICTION_STICTION_1``."""
    return re.sub(r"[^0-9A-Za-z]+", "_", name).strip("_").upper()


def _c_float(v: float) -> str:
    v = float(v)
    if math.isnan(v):
        return "NAN"
    if math.isinf(v):
        return "INFINITY" if v > 0 else "(-INFINITY)"
    return repr(v)


def _c_string(s: str) -> str:
    return '"' + s.replace("\\", "\\\\").replace('"', '\\"') + '"'


def _c_list(items, per_line: int = 4, indent: str = "    ") -> str:
    items = list(items)
    lines = [", ".join(items[k:k + per_line]) for k in range(0, len(items), per_line)]
    return "{ \\\n" + ", \\\n".join(indent + line for line in lines) + " \\\n}"


def _accepts(key: str, value: float) -> bool:
    from ..fmi.limits import check_parameters

    try:
        check_parameters({key: value})
    except ValueError:
        return False
    return True


def _limit_entry(key: str) -> str:
    from ..fmi.limits import LIMITS

    limit = LIMITS.get(key.partition("[")[0])
    if limit is None:
        return '{0, 0.0, 0.0, 0, 0, 0, 0, ""}'
    return (f"{{1, {_c_float(limit.lo)}, {_c_float(limit.hi)}, {int(limit.lo_open)}, "
            f"{int(_accepts(key, math.inf))}, {int(_accepts(key, -math.inf))}, {int(limit.integer)}, "
            f"{_c_string(limit.rule)}}}")


def _families(prefix: str, variables) -> list[str]:
    """``#define PLANT_P_Q0 {P_Q0_1, ...}`` for every indexed family (1-D, or 2-D as rows)."""
    groups: dict[str, list] = {}
    for v in variables:
        if v.indices:
            groups.setdefault(v.base, []).append(v)
    lines = []
    for base, members in groups.items():
        dims = len(members[0].indices)
        ordered = sorted(members, key=lambda v: v.indices)
        names = [f"{prefix}_{_c_name(v.name)}" for v in ordered]
        if dims == 1:
            body = "{" + ", ".join(names) + "}"
        else:
            rows = sorted({v.indices[0] for v in ordered})
            body = "{" + ", ".join("{" + ", ".join(f"{prefix}_{_c_name(v.name)}" for v in ordered
                                                     if v.indices[0] == r) + "}" for r in rows) + "}"
        lines.append(f"#define PLANT_{prefix}_{_c_name(base)} {body}")
    return lines


def two_link_chain():
    """The two-link plant's chain for the engine: ``plant_models/data/two_link.urdf`` (its figures are
    replaced by the FMU's parameters at initialisation)."""
    from pathlib import Path

    from ..arms.urdf import read_urdf

    return read_urdf(Path(__file__).resolve().parent.parent / TWO_LINK_CHAIN, name="TwoLinkArm")


def _two_link_constants() -> list[str]:
    from ..two_link import EVENT_TIME_TOLERANCE, TwoLinkParams

    chain = two_link_chain()
    l1 = TwoLinkParams().l1
    along = tuple(x / l1 for x in chain.origin_xyz[1])
    if chain.n != 2 or chain.has_offset[0] or sum(a * a for a in along) != 1.0:
        raise ValueError(f"{chain.source}: not the two-link chain this plant expects (joint 2 at l1 along link 1)")
    return (["/* plant_models.two_link: the chain of data/two_link.urdf; the links and joint 2's origin come from the",
             "   parameters (TWO_LINK_ALONG: the links' length direction in their engine frames) */",
             f"#define TWO_LINK_EVENT_TIME_TOLERANCE {_c_float(EVENT_TIME_TOLERANCE)}",
             "#define TWO_LINK_ALONG {" + ", ".join(_c_float(a) for a in along) + "}"]
            + _arm_constants(chain, "TwoLinkArm", effort_finite=False))


def _arm_constants(arm, class_name: str, effort_finite: bool) -> list[str]:
    """The engine's tables of one arm (:class:`plant_models.arms.ArmDescription`), written exactly."""
    from ..elfin3.params import PAYLOAD_TIME_TOL

    def table(values):
        return _c_list(("{" + ", ".join(_c_float(x) for x in row) + "}" for row in values), per_line=1)

    def row(values):
        return "{" + ", ".join(values) + "}"

    return [f"/* the arm {arm.name} ({arm.source}): plant_models.arms.ArmDescription; joints base to tip: "
            + ", ".join(arm.joint_names).replace("*/", "* /") + " */",
            f"#define ARM_JOINTS {arm.n}",
            f"#define ARM_CLASS {_c_string(class_name)}",
            f"#define ARM_EFFORT_FINITE {int(effort_finite)}",
            f"#define ARM_R0 {table(arm.fixed_rows)}",
            f"#define ARM_ORIGIN_XYZ {table(arm.origin_xyz)}",
            "#define ARM_HAS_OFFSET " + row(str(int(h)) for h in arm.has_offset),
            "#define ARM_PRISMATIC " + row(str(int(t == "prismatic")) for t in arm.joint_types),
            f"#define ARM_LINKS {table(arm.links)}",
            "#define ARM_LINK_POINTERS " + row(f"ARM_LINK[{i}]" for i in range(arm.n)),
            "#define ARM_GEAR_RATIO " + row(_c_float(g) for g in arm.gear_ratio),
            "#define ARM_ENCODER_RESOLUTION " + row(_c_float(r) for r in arm.encoder_resolution),
            "#define ARM_TOOL_POINT " + row(_c_float(x) for x in arm.tool_point),
            f"#define ARM_PAYLOAD_TIME_TOL {_c_float(PAYLOAD_TIME_TOL)}"]


def _drive_constants() -> list[str]:
    from ..drive import RK4_STIFFNESS_LIMIT, TWO_PI, UNIT_53

    return ["/* plant_models.drive */",
            f"#define DRIVE_UNIT_53 {_c_float(UNIT_53)}",
            f"#define DRIVE_TWO_PI {_c_float(TWO_PI)}",
            f"#define DRIVE_RK4_STIFFNESS_LIMIT {_c_float(RK4_STIFFNESS_LIMIT)}"]


_CLASS = {"parameter": ("PLANT_PARAMETER", "P"), "input": ("PLANT_INPUT", "U"), "output": ("PLANT_OUTPUT", "Y"),
          "independent": ("PLANT_INDEPENDENT", "T")}


def config_header(table: PlantTable, model_identifier: str, guid: str, fmi_version: int = 2) -> str:
    """``plant_config.h`` for the FMU ``model_identifier``: the variables of :func:`fmi_variables`, the
    parameters', inputs' and outputs' elements (the Python scalars), defaults, limits and model constants."""
    from ..fmi.base import MAX_STEP, TIME_TOLERANCE

    params, inputs, outputs = table.of("parameter"), table.of("input"), table.of("output")
    if len(params) + len(inputs) + len(outputs) != len(table.variables):
        raise ValueError(f"{table.name}: a variable is neither a parameter, an input nor an output")
    index = {}
    for group in (params, inputs, outputs):
        for k, v in enumerate(group):
            index[v.name] = k
    variables = fmi_variables(table, fmi_version)
    entries, elements, first = [], [], 0
    for var in variables:
        count = max(1, len(var.elements))
        entries.append(f"{{{_c_string(var.name)}, {_CLASS[var.causality][0]}, {first}, {count}}}")
        elements += [str(index[e.name]) for e in var.elements] or ["0"]
        first += count
    vr_table = ["-1"] * (max(v.value_reference for v in variables) + 1)
    for k, var in enumerate(variables):
        vr_table[var.value_reference] = str(k)
    lines = [f"/* plant_config.h: generated by {GENERATION_TOOL}.generate from plant_models ({table.name}); "
             "do not edit. */",
             "#ifndef PLANT_CONFIG_H", "#define PLANT_CONFIG_H", "", "#include <math.h>", "",
             f"#define PLANT_MODEL_IDENTIFIER {_c_string(model_identifier)}",
             f"#define PLANT_GUID {_c_string(guid)}", f"#define PLANT_FMI_VERSION {fmi_version}",
             f"#define PLANT_N_PARAMS {len(params)}", f"#define PLANT_N_INPUTS {len(inputs)}",
             f"#define PLANT_N_OUTPUTS {len(outputs)}", f"#define PLANT_N_VARIABLES {len(variables)}",
             f"#define PLANT_N_ELEMENTS {len(elements)}", f"#define PLANT_VR_COUNT {len(vr_table)}", "",
             "/* plant_models.fmi.base: the doStep contract */",
             f"#define PLANT_MAX_STEP {_c_float(MAX_STEP)}", f"#define PLANT_TIME_TOLERANCE {_c_float(TIME_TOLERANCE)}",
             "", "/* the elements: the Python plant's scalars, by class */"]
    for group, (_, prefix) in ((params, _CLASS["parameter"]), (inputs, _CLASS["input"]),
                               (outputs, _CLASS["output"])):
        items = [f"{prefix}_{_c_name(v.name)} = {k}" for k, v in enumerate(group)]
        lines.append("enum {\n" + ",\n".join("    " + ", ".join(items[k:k + 4]) for k in range(0, len(items), 4))
                     + "\n};")
    lines.append("")
    for group, (_, prefix) in ((params, _CLASS["parameter"]), (inputs, _CLASS["input"]),
                               (outputs, _CLASS["output"])):
        lines += _families(prefix, group)
    lines += ["", f"/* the FMI {fmi_version} variables {{name, class, first element, element count}}, their elements "
                  "(indices into p, u, y) and value reference -> variable */",
              "#define PLANT_VARIABLES " + _c_list(entries, per_line=2),
              "#define PLANT_ELEMENTS " + _c_list(elements, per_line=16),
              "#define PLANT_VR_TABLE " + _c_list(vr_table, per_line=16)]
    for group, what in ((params, "PARAM"), (inputs, "INPUT"), (outputs, "OUTPUT")):
        lines.append(f"#define PLANT_{what}_NAMES " + _c_list((_c_string(v.name) for v in group), per_line=4))
    lines += ["/* the values the Python slave holds at instantiation */",
              "#define PLANT_PARAM_DEFAULTS " + _c_list((_c_float(v.value) for v in params)),
              "#define PLANT_INPUT_START " + _c_list((_c_float(v.value) for v in inputs)),
              "#define PLANT_OUTPUT_INITIAL " + _c_list((_c_float(v.value) for v in outputs)),
              "/* outputs that depend directly on the inputs (computed when read) */",
              "#define PLANT_OUTPUT_FEEDTHROUGH " + _c_list((str(int(bool(v.deps))) for v in outputs), per_line=16),
              "/* plant_models.fmi.limits: {has limit, lo, hi, lo open, +inf accepted, -inf accepted, rule} */",
              "#define PLANT_PARAM_LIMITS " + _c_list((_limit_entry(v.name) for v in params), per_line=1), ""]
    if table.arm is not None:
        # the Elfin3's parameter class refuses an infinite effort limit; a URDF arm's is inf where the file has none
        lines += _arm_constants(table.arm, "Elfin3Arm" if table.name == "elfin3" else table.arm.name,
                                effort_finite=table.name == "elfin3")
        header = ENGINE.header
    else:
        lines += _two_link_constants()
        header = NATIVE_MODELS[table.name].header
    lines += _drive_constants()
    lines += ["", f'#include "{header}"', "", "#endif", ""]
    return "\n".join(lines)


# ------------------------------------------------------------------------------------ modelDescription.xml
# The writer's shape is pcvg_fmu.fmi.native_build's (see the top of this module): model_description ->
# _header, _cosim, _units, _common, _variables, _structure, then _pretty; build_description -> _pretty.
def _xml_float(v: float) -> str:
    """xs:double: repr, with INF / -INF / NaN for the non-finite values."""
    v = float(v)
    if math.isnan(v):
        return "NaN"
    if math.isinf(v):
        return "INF" if v > 0 else "-INF"
    return repr(v)


def _pretty(root: ET.Element) -> bytes:
    """The one serialisation of both files: minidom's pretty print, two-space indent, UTF-8 declaration."""
    return parseString(ET.tostring(root, encoding="utf-8")).toprettyxml(indent="  ", encoding="UTF-8")


def _header(fmi: int, table: PlantTable, identifier: str, token: str) -> ET.Element:
    """The root ``fmiModelDescription``: version, name, GUID (FMI 2) or instantiation token (FMI 3), description,
    the tool's header attributes, the naming convention (and FMI 2's event indicator count)."""
    attrs = {"fmiVersion": f"{fmi}.0", "modelName": identifier,
             ("guid" if fmi == 2 else "instantiationToken"): token, "description": table.description,
             **header_attributes(table), "variableNamingConvention": "structured"}
    if fmi == 2:
        attrs["numberOfEventIndicators"] = "0"
    return ET.Element("fmiModelDescription", attrs)


def _cosim(root, fmi: int, identifier: str, sources) -> None:
    """``CoSimulation`` with its capability flags; FMI 2 lists the C files in ``SourceFiles`` (FMI 3: in
    buildDescription.xml)."""
    if fmi == 2:
        attrs = dict(modelIdentifier=identifier, needsExecutionTool="false",
                     canHandleVariableCommunicationStepSize="true", canInterpolateInputs="false",
                     maxOutputDerivativeOrder="0", canRunAsynchronuously="false",
                     canBeInstantiatedOnlyOncePerProcess="false", canNotUseMemoryManagementFunctions="true",
                     canGetAndSetFMUstate="true", canSerializeFMUstate="true", providesDirectionalDerivative="false")
    else:
        attrs = dict(modelIdentifier=identifier, needsExecutionTool="false",
                     canBeInstantiatedOnlyOncePerProcess="false", canGetAndSetFMUState="true",
                     canSerializeFMUState="true", providesDirectionalDerivatives="false",
                     providesAdjointDerivatives="false", providesPerElementDependencies="false",
                     canHandleVariableCommunicationStepSize="true", maxOutputDerivativeOrder="0",
                     providesIntermediateUpdate="false", mightReturnEarlyFromDoStep="false",
                     canReturnEarlyAfterIntermediateUpdate="false", hasEventMode="false")
    node = ET.SubElement(root, "CoSimulation", attrs)
    if fmi == 2:
        files = ET.SubElement(node, "SourceFiles")
        for name in sources:
            if name.endswith(".c"):
                ET.SubElement(files, "File", name=name)


def _units(root, table: PlantTable, used) -> None:
    """``UnitDefinitions`` of the units the variables use, sorted; a unit without a definition is an error."""
    units, used = table.spec.units, set(used)
    missing = used - set(units)
    if missing:
        raise ValueError(f"{table.name}: units without a definition: {sorted(missing)}")
    node = ET.SubElement(root, "UnitDefinitions")
    for name in sorted(used):
        unit = ET.SubElement(node, "Unit", name=name)
        ET.SubElement(unit, "BaseUnit", {k: str(v) for k, v in units[name].items() if k in BASE_UNITS and v})


def _common(root, fmi: int, table: PlantTable) -> None:
    """``LogCategories`` and ``DefaultExperiment``."""
    categories = ET.SubElement(root, "LogCategories")
    for name, text in LOG_CATEGORIES:
        ET.SubElement(categories, "Category", name=name, description=text.replace("fmi2", f"fmi{fmi}"))
    ET.SubElement(root, "DefaultExperiment", {k: _xml_float(v) for k, v in table.default_experiment.items()})


def _variables(root, fmi: int, variables) -> dict:
    """``ModelVariables``: FMI 2, one ScalarVariable per value; FMI 3, the time, then Float64 scalars and
    arrays.  Returns what ``ModelStructure`` refers to a variable by: FMI 2, name -> index; FMI 3, the name of
    each element -> the value reference of its variable."""
    node = ET.SubElement(root, "ModelVariables")
    ref = {}
    for k, var in enumerate(variables, start=1):
        attrs = dict(name=var.name, valueReference=str(var.value_reference), description=var.description,
                     causality=var.causality, variability=var.variability)
        typed = attrs if fmi == 3 else {}
        if var.starts is not None:
            typed["start"] = " ".join(_xml_float(x) for x in var.starts)
        if fmi == 2 or var.unit:
            typed["unit"] = var.unit
        for bound in ("min", "max"):
            if getattr(var, bound) is not None:
                typed[bound] = _xml_float(getattr(var, bound))
        if fmi == 2:
            ref[var.name] = k
            ET.SubElement(ET.SubElement(node, "ScalarVariable", attrs), "Real", typed)
        else:
            for e in var.elements:
                ref[e.name] = var.value_reference
            element = ET.SubElement(node, "Float64", attrs)
            for n in var.shape:
                ET.SubElement(element, "Dimension", start=str(n))
    return ref


def _structure(root, fmi: int, table: PlantTable, variables, ref) -> None:
    """``ModelStructure``: the outputs with their direct dependencies and the initial unknowns with theirs
    (FMI 2: ``Outputs`` / ``InitialUnknowns`` by index; FMI 3: ``Output`` / ``InitialUnknown`` by value reference)."""
    structure = ET.SubElement(root, "ModelStructure")
    outputs = [v for v in variables if v.causality == "output"]

    def deps(elements, kind):
        refs = []
        for e in elements:
            for name in getattr(e, kind) or ():
                if name not in ref:
                    raise ValueError(f"{table.name}: dependency on an unknown variable {name!r}")
                if ref[name] not in refs:
                    refs.append(ref[name])
        return " ".join(map(str, refs))

    if fmi == 2:
        if outputs:
            out = ET.SubElement(structure, "Outputs")
            for var in outputs:
                attrs = {"index": str(ref[var.name])}
                if var.elements[0].deps is not None:
                    attrs["dependencies"] = deps(var.elements, "deps")
                ET.SubElement(out, "Unknown", attrs)
            init = ET.SubElement(structure, "InitialUnknowns")
            for var in outputs:
                ET.SubElement(init, "Unknown", {"index": str(ref[var.name]),
                                                "dependencies": deps(var.elements, "init_deps")})
    else:
        for var in outputs:
            attrs = {"valueReference": str(var.value_reference)}
            if all(e.deps is not None for e in var.elements):
                attrs["dependencies"] = deps(var.elements, "deps")
            ET.SubElement(structure, "Output", attrs)
        for var in outputs:
            ET.SubElement(structure, "InitialUnknown", {"valueReference": str(var.value_reference),
                                                        "dependencies": deps(var.elements, "init_deps")})


def model_description(table: PlantTable, fmi: int, identifier: str, token: str, sources=()) -> bytes:
    """The co-simulation ``modelDescription.xml`` of the native FMU, FMI ``fmi`` (2 or 3): FMI 2, the Python
    FMU's variables; FMI 3, the time, then the Python FMU's variables with the per-joint ones as arrays
    (``q``, ``dq``, ``tau``, ``q0``, ...)."""
    variables = fmi_variables(table, fmi)
    root = _header(fmi, table, identifier, token)
    _cosim(root, fmi, identifier, sources)
    _units(root, table, (v.unit for v in variables if v.unit))
    _common(root, fmi, table)
    ref = _variables(root, fmi, variables)
    _structure(root, fmi, table, variables, ref)
    return _pretty(root)


def build_description(identifier: str, sources, compiler_options: str = "") -> bytes:
    """``sources/buildDescription.xml`` (FMI 3): how a tool rebuilds the binary (the C files, C99, their include
    folder, libm)."""
    root = ET.Element("fmiBuildDescription", fmiVersion="3.0")
    config = ET.SubElement(root, "BuildConfiguration", modelIdentifier=identifier)
    attrs = {"language": "C99"}
    if compiler_options:
        attrs["compilerOptions"] = compiler_options
    files = ET.SubElement(config, "SourceFileSet", attrs)
    for name in sources:
        if name.endswith(".c"):
            ET.SubElement(files, "SourceFile", name=name)
    ET.SubElement(files, "IncludeDirectory", name=".")
    ET.SubElement(config, "Library", name="m", external="true", description="the C maths library (libm)")
    return _pretty(root)


# ----------------------------------------------------------------------------------- documentation/index.html
def documentation_html(table: PlantTable, model_identifier: str, fmi_version: int = 2) -> str:
    """``documentation/index.html``: what the native FMU implements, its host needs and its variables."""
    spec = table.spec
    rows = []
    for v in fmi_variables(table, fmi_version):
        bounds = " .. ".join("" if b is None else repr(float(b)) for b in (v.min, v.max)) if (
            v.min is not None or v.max is not None) else ""
        start = "" if v.starts is None else " ".join(repr(x) for x in v.starts)
        name = v.name + ("[" + ", ".join(map(str, v.shape)) + "]" if v.shape else "")
        rows.append("<tr>" + "".join(f"<td>{html.escape(str(x))}</td>" for x in (
            name, v.value_reference, v.causality, v.variability, v.unit or "", start, bounds, v.description))
            + "</tr>")
    host = ("This FMU is native: a C99 shared library (binaries/), built from the C sources in sources/ with "
            "libc and libm only. It needs no Python. ")
    if table.python_twin:
        same = ("the same rules and results" if table.arm is not None else
                "the same rules, and its results to rounding: the Python plant computes the closed-form M, C, G, "
                "this one the rigid-body engine")
        host += (f"It is the C twin of the pythonfmu FMU {spec.model_identifier} of plant_models (the same "
                 + ("variables and value references" if fmi_version == 2 else "variables, the per-joint ones as arrays,")
                 + f" {same}).")
    else:
        host += "Its variables are the arm contract of plant_models (the Elfin3 plant's, for this arm's joints)."
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>{html.escape(model_identifier)}</title>
<style>body{{font-family:sans-serif;max-width:70em;margin:2em auto}}td,th{{border:1px solid #ccc;padding:2px 6px}}
table{{border-collapse:collapse}}pre{{background:#f6f6f6;padding:1em}}</style></head>
<body><h1>{html.escape(spec.title)} (native, FMI {fmi_version}.0)</h1><p>{html.escape(spec.summary)}</p>
<h2>Host</h2><p>{html.escape(host)}</p>
<h2>Equations</h2><pre>{html.escape(spec.equations)}</pre>
<h2>Contract</h2><p>A bad parameter fails exitInitializationMode with an error naming it and its rule. doStep refuses
(error) a step after terminate or before initialisation, a non-finite, non-positive or too large step, and a step
that does not start at the FMU's time; a non-finite input, or a step that would make the state non-finite, is
discarded and the outputs keep their values. The FMU state (get/set and serialise) holds everything: the arm,
inputs, outputs, parameters and time.</p>
<h2>Variables</h2><table><tr><th>name</th><th>value reference</th><th>causality</th><th>variability</th>
<th>unit</th><th>start</th><th>min .. max</th><th>description</th></tr>
{chr(10).join(rows)}
</table></body></html>
"""
