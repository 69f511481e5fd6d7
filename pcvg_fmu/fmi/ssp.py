"""The closed loop as an SSP 1.0 system: a controller FMU, a plant FMU and optionally a reference FMU in one archive.

:func:`export_ssp` writes ``loop.ssp``, a zip archive holding

* ``SystemStructure.ssd``: one ``ssd:System`` named ``loop`` with the components ``controller``, ``plant`` and
  (optionally) ``reference``; their connectors, taken from each FMU's model description (name, kind, type:
  every output, every input that is connected, every parameter); the connections
  ``plant.q[i] -> controller.q[i]``, ``controller.tau[i] -> plant.tau[i]`` and, with a reference FMU,
  ``reference.{q_ref,dq_ref,ddq_ref}[i] -> controller.{...}[i]`` for i = 1..n (n: the controller's outputs
  ``tau[i]``); a ``ssd:DefaultExperiment`` (start 0, the stop time, and the communication step in the Open
  Simulation Platform annotation ``osp:FixedStepAlgorithm baseStepSize``, which libcosim reads);
* ``resources/<name>.fmu``: the FMUs, unchanged;
* ``resources/<component>.ssv``: the start values of each component (the ``{"controller": {...}, "plant":
  {...}, "reference": {...}}`` of ``pcvg simulate --start-values``), one ``ssv:ParameterSet`` named
  ``start_values`` per component, bound to that component by a ``ssd:ParameterBinding`` (so the names in it
  are the FMU's own variable names).

Without a reference FMU the controller's inputs ``q_ref[i]``, ``dq_ref[i]``, ``ddq_ref[i]`` are not driven:
they keep their start values (the FMU's, 0, unless the start values set them), a constant set point.  The
paper's two-link reference, (1 - exp(-0.05 t)) sin(pi t), exists only as a Python reference of our master;
``PcvgElfinReference.fmu`` computes the Elfin3 references (6 outputs per signal, joint cosine or Cartesian
square), which a 2-joint controller can be wired to (joints 1-2) but which are not the paper's two-link
trajectory, and it is a pythonfmu FMU with no native twin.

Choices made for the importers this archive is checked with (libcosim, Ecos, fmpy's SSP reader):

* the prefixes ``ssd:``, ``ssc:``, ``ssv:`` and ``osp:`` are the ones the SSP standard uses, and every
  namespace is declared on the root element: libcosim (boost property trees) and Ecos (pugixml) match element
  names with their prefixes and do not resolve namespaces;
* an input that nothing drives (``q_ref[i]`` without a reference FMU, the plant's ``tau_ext[i]``) gets no
  connector: fmpy 0.3's SSP reader wires a declared but unconnected input to the source of the connection it
  examined before, and writes 0 into every declared input at every step;
* parameter bindings are per component (``resources/<component>.ssv``), which is what libcosim reads
  (it ignores bindings on the system and the ``prefix`` attribute).

:func:`validate_ssp` checks an archive against the SSP 1.0 XSDs that fmpy ships (``fmpy/ssp/schema``) and
for the consistency the XSDs cannot express; :func:`read_ssp` extracts one for a master.
"""
from __future__ import annotations

import math
import os
import tempfile
import zipfile
from dataclasses import dataclass, field
from pathlib import Path

__all__ = ["export_ssp", "validate_ssp", "read_ssp", "SspLoop", "SSD_NAME", "PARAMETER_SET", "COMPONENTS",
           "REFERENCE_SIGNALS", "schema_dir"]

#: The system structure file at the root of the archive.
SSD_NAME = "SystemStructure.ssd"
#: Name of the parameter set of every component's ``.ssv`` (Ecos groups parameter sets by name).
PARAMETER_SET = "start_values"
#: Component names, in the order they are written (the order of ``pcvg simulate --start-values`` sections).
COMPONENTS = ("controller", "plant", "reference")
#: The controller inputs a reference drives.
REFERENCE_SIGNALS = ("q_ref", "dq_ref", "ddq_ref")

NS = {
    "ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
    "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
    "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
    "osp": "http://opensimulationplatform.com/SSP/OSPAnnotations",
}
#: The annotation type libcosim reads the fixed-step algorithm from.
OSP_ANNOTATION = "com.opensimulationplatform"
#: FMI variable types an SSP connector can carry here (ssc:Real, ssc:Integer, ssc:Boolean, ssc:String).
CONNECTOR_TYPES = ("Real", "Integer", "Boolean", "String")
SSP_VERSION = "1.0"


def schema_dir() -> Path:
    """The SSP 1.0 XSDs that fmpy ships."""
    import fmpy

    return Path(fmpy.__file__).resolve().parent / "ssp" / "schema"


def _q(prefix: str, tag: str) -> str:
    return f"{{{NS[prefix]}}}{tag}"


def _number(value: float) -> str:
    """A double as XML text that reads back to the same double (repr is the shortest such text)."""
    return repr(float(value))


# ------------------------------------------------------------------ model descriptions
def _model(path, role: str):
    """fmpy's model description of ``path`` (an FMI 2.0 co-simulation FMU), or ValueError naming the role."""
    from fmpy import read_model_description

    from ..io import InputError, check_input_file

    p = check_input_file(path, f"{role} FMU")
    try:
        md = read_model_description(str(p), validate=False)
    except Exception as exc:
        raise InputError(f"{p}: not a readable FMU ({role}): {exc}") from None
    if md.coSimulation is None:
        raise InputError(f"{p}: the {role} FMU has no co-simulation interface")
    if not md.fmiVersion.startswith("2"):
        raise InputError(f"{p}: the {role} FMU is FMI {md.fmiVersion}; the loop's SSP takes FMI 2.0 FMUs "
                         "(the native FMI 2 twins are *_fmi2.fmu)")
    return md


def _variables(md) -> dict:
    return {v.name: v for v in md.modelVariables}


def _connections(n: int, with_reference: bool) -> list[tuple[str, str, str, str]]:
    """(start component, start variable, end component, end variable) of the loop of n joints."""
    out = []
    for i in range(1, n + 1):
        out.append(("plant", f"q[{i}]", "controller", f"q[{i}]"))
        out.append(("controller", f"tau[{i}]", "plant", f"tau[{i}]"))
    if with_reference:
        for base in REFERENCE_SIGNALS:
            for i in range(1, n + 1):
                out.append(("reference", f"{base}[{i}]", "controller", f"{base}[{i}]"))
    return out


def _check_connections(connections, models, paths) -> None:
    for sc, sv, dc, dv in connections:
        for comp, var, causality in ((sc, sv, "output"), (dc, dv, "input")):
            v = _variables(models[comp]).get(var)
            if v is None or v.causality != causality:
                raise ValueError(f"{paths[comp]}: the {comp} FMU needs an {causality} {var!r} for the connection "
                                 f"{sc}.{sv} -> {dc}.{dv}")
        if _variables(models[sc])[sv].type != _variables(models[dc])[dv].type:
            raise ValueError(f"{sc}.{sv} -> {dc}.{dv}: the two variables have different types")


def _check_start_values(start_values, models, paths) -> dict:
    """``{component: {name: float}}`` checked against the FMUs (:func:`pcvg_fmu.fmi.start_values.check_start_values`;
    an SSP's ``.ssv`` holds Reals)."""
    from .start_values import check_start_values

    return check_start_values(start_values, models, paths, reals_only=True)


# ------------------------------------------------------------------ writing
def _connector(parent, variable, kind: str) -> None:
    from lxml import etree

    c = etree.SubElement(parent, _q("ssd", "Connector"), name=variable.name, kind=kind)
    etree.SubElement(c, _q("ssc", variable.type))


def _component(elements, name: str, source: str, md, connected_inputs: set, bound: bool) -> None:
    from lxml import etree

    comp = etree.SubElement(elements, _q("ssd", "Component"), name=name, type="application/x-fmu-sharedlibrary",
                            source=source)
    connectors = etree.SubElement(comp, _q("ssd", "Connectors"))
    for v in md.modelVariables:
        if v.type not in CONNECTOR_TYPES:
            continue
        if v.causality == "output" or (v.causality == "input" and v.name in connected_inputs):
            _connector(connectors, v, v.causality)
        elif v.causality == "parameter" and v.variability != "constant":
            _connector(connectors, v, "parameter")
    if bound:
        bindings = etree.SubElement(comp, _q("ssd", "ParameterBindings"))
        etree.SubElement(bindings, _q("ssd", "ParameterBinding"), type="application/x-ssp-parameter-set",
                         source=f"resources/{name}.ssv")


def _ssd_bytes(name: str, sources: dict, models: dict, connections, bound: set, step_size: float,
               stop_time: float) -> bytes:
    from lxml import etree

    root = etree.Element(_q("ssd", "SystemStructureDescription"), nsmap=dict(NS), version=SSP_VERSION, name=name,
                         generationTool="pcvg-fmu export_ssp")
    system = etree.SubElement(root, _q("ssd", "System"), name="loop",
                              description="controller FMU <-> plant FMU closed loop (pcvg-fmu)")
    elements = etree.SubElement(system, _q("ssd", "Elements"))
    for comp in COMPONENTS:
        if comp in models:
            inputs = {dv for _, _, dc, dv in connections if dc == comp}
            _component(elements, comp, sources[comp], models[comp], inputs, comp in bound)
    conns = etree.SubElement(system, _q("ssd", "Connections"))
    for sc, sv, dc, dv in connections:
        etree.SubElement(conns, _q("ssd", "Connection"), startElement=sc, startConnector=sv, endElement=dc,
                         endConnector=dv)
    experiment = etree.SubElement(root, _q("ssd", "DefaultExperiment"), startTime="0.0",
                                  stopTime=_number(stop_time))
    annotations = etree.SubElement(experiment, _q("ssd", "Annotations"))
    annotation = etree.SubElement(annotations, _q("ssc", "Annotation"), type=OSP_ANNOTATION)
    algorithm = etree.SubElement(annotation, _q("osp", "Algorithm"))
    etree.SubElement(algorithm, _q("osp", "FixedStepAlgorithm"), baseStepSize=_number(step_size))
    return etree.tostring(root, xml_declaration=True, encoding="UTF-8", pretty_print=True)


def _ssv_bytes(component: str, values: dict) -> bytes:
    from lxml import etree

    root = etree.Element(_q("ssv", "ParameterSet"), nsmap={"ssv": NS["ssv"], "ssc": NS["ssc"]},
                         version=SSP_VERSION, name=PARAMETER_SET, generationTool="pcvg-fmu export_ssp",
                         description=f"start values of the {component}")
    params = etree.SubElement(root, _q("ssv", "Parameters"))
    for name, value in values.items():
        p = etree.SubElement(params, _q("ssv", "Parameter"), name=name)
        etree.SubElement(p, _q("ssv", "Real"), value=_number(value))
    return etree.tostring(root, xml_declaration=True, encoding="UTF-8", pretty_print=True)


def export_ssp(controller_fmu, plant_fmu, out, reference_fmu=None, start_values=None, step_size: float = 1e-3,
               stop_time: float = 10.0) -> Path:
    """Write the loop ``controller_fmu`` <-> ``plant_fmu`` (fed by ``reference_fmu`` if given) as an SSP 1.0 archive.

    Parameters
    ----------
    controller_fmu, plant_fmu, reference_fmu : path-like
        FMI 2.0 co-simulation FMUs of the contract (controller: inputs ``q[i]``, ``q_ref[i]``, ``dq_ref[i]``,
        ``ddq_ref[i]``, outputs ``tau[i]``; plant: input ``tau[i]``, output ``q[i]``; reference: outputs
        ``q_ref[i]``, ``dq_ref[i]``, ``ddq_ref[i]``, i = 1..n at least).
    out : path-like
        The archive to write (atomically; its folder must exist).
    start_values : dict, optional
        ``{"controller": {name: value}, "plant": {...}, "reference": {...}}``: written as each component's ``.ssv``.
    step_size, stop_time : float
        The DefaultExperiment: communication step (s) and stop time (s).

    Returns
    -------
    Path of the archive.  Without a reference FMU the controller's reference inputs are constant (see the
    module docstring).  ValueError (``pcvg_fmu.io.InputError`` for a bad file) names what is wrong.

    Examples
    --------
    >>> export_ssp("dist/fmus/PcvgPid2_fmi2.fmu", "dist/fmus/TwoLinkArm_fmi2.fmu", "loop.ssp",
    ...            start_values={"plant": {"q0[1]": 0.5}})                             # doctest: +SKIP
    PosixPath('loop.ssp')
    """
    from ..io import atomic_path
    from .joints import loop_joints

    for what, value in (("step_size", step_size), ("stop_time", stop_time)):
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or value <= 0:
            raise ValueError(f"{what} = {value!r}: must be a finite number > 0")
    if step_size > stop_time:
        raise ValueError(f"step_size {step_size:g} s is longer than stop_time {stop_time:g} s")
    paths = {"controller": Path(controller_fmu), "plant": Path(plant_fmu)}
    if reference_fmu is not None:
        paths["reference"] = Path(reference_fmu)
    models = {comp: _model(p, comp) for comp, p in paths.items()}
    n = loop_joints(paths["controller"], paths["plant"], paths.get("reference"), models=models)
    connections = _connections(n, reference_fmu is not None)
    _check_connections(connections, models, paths)
    values = _check_start_values(start_values, models, paths)
    sources, used = {}, set()
    for comp, p in paths.items():
        member = f"resources/{p.name}"
        if member in used:
            member = f"resources/{comp}_{p.name}"
        used.add(member)
        sources[comp] = member
    out = Path(out)
    ssd = _ssd_bytes(out.stem or "loop", sources, models, connections, set(values), step_size, stop_time)
    with atomic_path(out) as tmp:
        with zipfile.ZipFile(tmp, "w") as zf:
            zf.writestr(SSD_NAME, ssd, compress_type=zipfile.ZIP_DEFLATED)
            for comp, p in paths.items():
                zf.write(p, sources[comp], compress_type=zipfile.ZIP_STORED)      # an FMU is compressed already
            for comp, section in values.items():
                zf.writestr(f"resources/{comp}.ssv", _ssv_bytes(comp, section), compress_type=zipfile.ZIP_DEFLATED)
    return out


# ------------------------------------------------------------------ reading
@dataclass
class SspLoop:
    """An extracted loop archive (:func:`read_ssp`): what a master needs to run it."""

    folder: Path
    fmus: dict                      # component -> extracted FMU path
    start_values: dict              # component -> {name: value} (its bound .ssv, all parameter sets merged)
    connections: list               # (start component, start variable, end component, end variable)
    start_time: float = 0.0
    stop_time: float | None = None
    step_size: float | None = None
    parameter_sets: list = field(default_factory=list)      # the names of the bound parameter sets

    @property
    def n_joints(self) -> int:
        return sum(1 for sc, sv, dc, dv in self.connections if (sc, dc) == ("controller", "plant"))


def _parse(data: bytes, what: str):
    from lxml import etree

    try:
        return etree.fromstring(data)
    except etree.XMLSyntaxError as exc:
        raise ValueError(f"{what}: not well-formed XML: {exc}") from None


def _ssv_values(root) -> dict:
    values = {}
    for p in root.findall("ssv:Parameters/ssv:Parameter", NS):
        real = p.find("ssv:Real", NS)
        if real is not None:
            values[p.get("name")] = float(real.get("value"))
    return values


def read_ssp(path, into) -> SspLoop:
    """Extract the archive ``path`` into the folder ``into`` and read its loop (ValueError if it is not one)."""
    from lxml import etree

    from ..io import check_input_file

    path = check_input_file(path, "SSP archive")
    into = Path(into)
    into.mkdir(parents=True, exist_ok=True)
    try:
        with zipfile.ZipFile(path) as zf:
            for member in zf.namelist():
                target = (into / member).resolve()
                if not str(target).startswith(str(into.resolve()) + os.sep):
                    raise ValueError(f"{path}: member {member!r} lies outside the archive's folder")
            zf.extractall(into)
    except zipfile.BadZipFile as exc:
        raise ValueError(f"{path}: not an SSP (zip) archive: {exc}") from None
    ssd_file = into / SSD_NAME
    if not ssd_file.is_file():
        raise ValueError(f"{path}: no {SSD_NAME} at the root of the archive")
    root = _parse(ssd_file.read_bytes(), f"{path}:{SSD_NAME}")
    system = root.find("ssd:System", NS)
    if system is None:
        raise ValueError(f"{path}:{SSD_NAME}: no ssd:System")
    fmus, values, sets = {}, {}, []
    for comp in system.findall("ssd:Elements/ssd:Component", NS):
        name, source = comp.get("name"), comp.get("source")
        fmus[name] = into / source
        merged = {}
        for binding in comp.findall("ssd:ParameterBindings/ssd:ParameterBinding", NS):
            if binding.get("source"):
                ssv = _parse((into / binding.get("source")).read_bytes(), f"{path}:{binding.get('source')}")
            else:
                ssv = binding.find("ssd:ParameterValues/ssv:ParameterSet", NS)
                if ssv is None:
                    continue
            merged.update(_ssv_values(ssv))
            if ssv.get("name") not in sets:
                sets.append(ssv.get("name"))
        if merged:
            values[name] = merged
    missing = [c for c in ("controller", "plant") if c not in fmus]
    if missing:
        raise ValueError(f"{path}: not a loop of this project: no component {', '.join(map(repr, missing))}")
    connections = []
    for c in system.findall("ssd:Connections/ssd:Connection", NS):
        connections.append((c.get("startElement"), c.get("startConnector"), c.get("endElement"), c.get("endConnector")))
        for child in c:
            kind = etree.QName(child).localname
            if kind.endswith("Transformation"):
                raise ValueError(f"{path}: connection {connections[-1]} carries a {kind}: the loop's connections "
                                 "are plain (export_ssp writes no transformation)")
    loop = SspLoop(into, fmus, values, connections, parameter_sets=sets)
    experiment = root.find("ssd:DefaultExperiment", NS)
    if experiment is not None:
        loop.start_time = float(experiment.get("startTime", 0.0))
        loop.stop_time = float(experiment.get("stopTime")) if experiment.get("stopTime") else None
        fixed = experiment.find(f"ssd:Annotations/ssc:Annotation[@type='{OSP_ANNOTATION}']"
                                "/osp:Algorithm/osp:FixedStepAlgorithm", NS)
        if fixed is not None:
            loop.step_size = float(fixed.get("baseStepSize"))
    return loop


# ------------------------------------------------------------------ validation
def _schema_problems(data: bytes, xsd: str, what: str) -> list[str]:
    from lxml import etree

    try:
        root = etree.fromstring(data)
    except etree.XMLSyntaxError as exc:
        return [f"{what}: not well-formed XML: {exc}"]
    schema = etree.XMLSchema(file=str(schema_dir() / xsd))
    if schema.validate(root):
        return []
    return [f"{what} (line {e.line}): {e.message}" for e in schema.error_log]


def _float(text) -> float:
    try:
        return float(text)
    except (TypeError, ValueError):
        return math.nan


def validate_ssp(path) -> list[str]:
    """Every problem found in the SSP archive ``path``; an empty list if there is none.

    Checked: the archive is a zip with ``SystemStructure.ssd`` at its root; the .ssd validates against
    ``SystemStructureDescription.xsd`` and every bound .ssv against ``SystemStructureParameterValues.xsd``
    (fmpy's copies of the SSP 1.0 schemas); every component's ``source`` and every binding's ``source`` is in
    the archive; every connector names a variable of its FMU with that causality and type; every connection
    joins declared connectors of one type, output to input, and no input is driven twice; every parameter
    names a variable of its component; the DefaultExperiment's times and the OSP step size are finite and > 0.
    """
    from fmpy import read_model_description
    from lxml import etree

    problems: list[str] = []
    path = Path(path)
    try:
        zf = zipfile.ZipFile(path)
    except (OSError, zipfile.BadZipFile) as exc:
        return [f"{path}: not a readable zip archive: {exc}"]
    with zf:
        names = set(zf.namelist())
        if SSD_NAME not in names:
            return [f"{path}: no {SSD_NAME} at the root of the archive"]
        ssd_data = zf.read(SSD_NAME)
        problems += _schema_problems(ssd_data, "SystemStructureDescription.xsd", SSD_NAME)
        try:
            root = etree.fromstring(ssd_data)
        except etree.XMLSyntaxError:
            return problems
        system = root.find("ssd:System", NS)
        if system is None:
            return problems + [f"{SSD_NAME}: no ssd:System"]
        connectors: dict = {}
        with tempfile.TemporaryDirectory(prefix="pcvg_ssp_check_") as tmp:
            for comp in system.findall("ssd:Elements/ssd:Component", NS):
                name, source = comp.get("name"), comp.get("source")
                where = f"{SSD_NAME}: component {name!r}"
                if name in connectors:
                    problems.append(f"{where}: a second component of that name")
                connectors[name] = {}
                if source not in names:
                    problems.append(f"{where}: source {source!r} is not in the archive")
                    continue
                fmu = Path(tmp) / f"{name}.fmu"
                fmu.write_bytes(zf.read(source))
                try:
                    variables = {v.name: v for v in read_model_description(str(fmu), validate=False).modelVariables}
                except Exception as exc:
                    problems.append(f"{where}: {source} is not a readable FMU: {exc}")
                    continue
                for c in comp.findall("ssd:Connectors/ssd:Connector", NS):
                    cname, kind = c.get("name"), c.get("kind")
                    ctype = next((etree.QName(t).localname for t in c if etree.QName(t).namespace == NS["ssc"]),
                                 None)
                    connectors[name][cname] = (kind, ctype)
                    v = variables.get(cname)
                    if v is None:
                        problems.append(f"{where}: connector {cname!r} is not a variable of {source}")
                    elif v.causality != kind:
                        problems.append(f"{where}: connector {cname!r} is {kind}, the variable is {v.causality}")
                    elif ctype is not None and v.type != ctype:
                        problems.append(f"{where}: connector {cname!r} is {ctype}, the variable is {v.type}")
                for binding in comp.findall("ssd:ParameterBindings/ssd:ParameterBinding", NS):
                    src = binding.get("source")
                    if src is None:
                        ssv = binding.find("ssd:ParameterValues/ssv:ParameterSet", NS)
                        label = f"{where}: inline parameter set"
                    elif src not in names:
                        problems.append(f"{where}: parameter binding source {src!r} is not in the archive")
                        continue
                    else:
                        ssv_data = zf.read(src)
                        problems += _schema_problems(ssv_data, "SystemStructureParameterValues.xsd", src)
                        try:
                            ssv = etree.fromstring(ssv_data)
                        except etree.XMLSyntaxError:
                            continue
                        label = src
                    if ssv is None:
                        continue
                    for p in ssv.findall("ssv:Parameters/ssv:Parameter", NS):
                        v = variables.get(p.get("name"))
                        if v is None:
                            problems.append(f"{label}: parameter {p.get('name')!r} is not a variable of {source}")
                        elif v.causality not in ("parameter", "input"):
                            problems.append(f"{label}: parameter {p.get('name')!r} is an {v.causality} of "
                                            f"{source}: it cannot take a value")
        driven = set()
        for c in system.findall("ssd:Connections/ssd:Connection", NS):
            a = (c.get("startElement"), c.get("startConnector"))
            b = (c.get("endElement"), c.get("endConnector"))
            label = f"{SSD_NAME}: connection {a[0]}.{a[1]} -> {b[0]}.{b[1]}"
            ends = []
            for (element, connector), want in ((a, "output"), (b, "input")):
                found = connectors.get(element, {}).get(connector)
                if found is None:
                    problems.append(f"{label}: {element}.{connector} is not a declared connector")
                elif found[0] != want:
                    problems.append(f"{label}: {element}.{connector} is {found[0]}, expected {want}")
                ends.append(found)
            if all(ends) and ends[0][1] != ends[1][1]:
                problems.append(f"{label}: connects a {ends[0][1]} to a {ends[1][1]}")
            if b in driven:
                problems.append(f"{label}: {b[0]}.{b[1]} is already driven by another connection")
            driven.add(b)
        experiment = root.find("ssd:DefaultExperiment", NS)
        if experiment is not None:
            for attr in ("startTime", "stopTime"):
                if experiment.get(attr) is not None and not math.isfinite(_float(experiment.get(attr))):
                    problems.append(f"{SSD_NAME}: DefaultExperiment {attr} = {experiment.get(attr)}: not finite")
            for fixed in experiment.iterfind(".//osp:FixedStepAlgorithm", NS):
                h = _float(fixed.get("baseStepSize"))
                if not (math.isfinite(h) and h > 0):
                    problems.append(f"{SSD_NAME}: osp:FixedStepAlgorithm baseStepSize = {fixed.get('baseStepSize')}: "
                                    "must be a finite number > 0")
    return problems
