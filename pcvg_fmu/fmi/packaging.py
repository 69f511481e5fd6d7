"""Packaging helpers shared by the FMU builds: bundling, model-description completion, documentation.

pythonfmu writes a modelDescription.xml that ``fmpy validate`` rejects: no
units, and a ModelStructure without dependencies or InitialUnknowns.  The
slave classes of this project carry that information in ``fmu_meta``
(variable name -> dict of ``unit``, ``deps`` (output dependencies),
``init_deps`` (initial dependencies), ``min``, ``max``), and
:func:`complete_model_description` writes it into the FMU after pythonfmu
has built it.

Each FMU also carries ``resources/requirements.txt`` (what its Python host
needs, for ``pythonfmu deploy``) and ``resources/pcvg_build.json`` (the
digest of the sources it was built from, so a stale FMU is rebuilt).
"""
from __future__ import annotations

import hashlib
import html
import importlib
import importlib.util
import math
import os
import shutil
import sys
import tempfile
import zipfile
from pathlib import Path
from xml.dom.minidom import parseString
from xml.etree import ElementTree as ET

__all__ = ["source_digest", "bundle_package", "build_fmu", "complete_model_description", "documentation_html",
           "read_build_info", "BUILD_INFO", "HOST_REQUIREMENTS",
           "documentation_page", "unit_definitions"]

#: Build record inside each FMU (under resources/).
BUILD_INFO = "pcvg_build.json"
#: What a Python host must provide to run these FMUs (resources/requirements.txt).
HOST_REQUIREMENTS = "numpy>=1.24\n"
#: The host note in every FMU's documentation.
HOST_NOTE = ("This FMU is a pythonfmu FMU: its binary embeds the host's Python. The host needs a Python 3 (3.10 or "
             "newer) whose shared library libpython is loadable by the FMU's binary, with numpy installed "
             "(resources/requirements.txt; `pythonfmu deploy` installs it). Set PYTHONHOME if the tool does not "
             "find that Python by itself.")

BASE_UNITS = ("kg", "m", "s", "A", "K", "mol", "cd", "rad")

#: Capability flags every FMU of this project declares (all true statements about the slaves).
CAPABILITIES = dict(canHandleVariableCommunicationStepSize=True, canGetAndSetFMUstate=True,
                    canSerializeFMUstate=True, canInterpolateInputs=False,
                    canBeInstantiatedOnlyOncePerProcess=False, needsExecutionTool=True)


def source_digest(files, root=None, extra: str = "") -> str:
    """Eight hex digits of the SHA-256 of the given files (their paths relative to ``root``, and contents) and ``extra``."""
    h = hashlib.sha256()
    for f in files:
        f = Path(f)
        h.update(str(f.relative_to(root) if root is not None else f.name).encode() + b"\0")
        h.update(f.read_bytes())
    h.update(extra.encode())
    return h.hexdigest()[:8]


def read_build_info(fmu) -> dict | None:
    """The build record of an FMU of ours, or None if the file is not one (or is unreadable)."""
    import json

    try:
        with zipfile.ZipFile(fmu) as zf:
            return json.loads(zf.read(f"resources/{BUILD_INFO}"))
    except (OSError, KeyError, ValueError, zipfile.BadZipFile):
        return None


def bundle_package(src_dir: Path, modules, dest: Path, package_name: str, extra_files=()) -> Path:
    """Copy ``modules`` (paths relative to the package at ``src_dir``) into ``dest/package_name``.

    Sub-folders are kept; each folder of the bundle whose ``__init__.py`` is
    not listed gets an empty one (a package's own ``__init__`` may import
    what the bundle leaves out).  The copies keep their relative imports, so
    the bundle works under its new, unique name: two FMUs in one process then
    never share a module.
    """
    src_dir = Path(src_dir)
    pkg = dest / package_name
    pkg.mkdir(parents=True)
    for rel in list(modules) + list(extra_files):
        target = pkg / rel
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(src_dir / rel, target)
    for folder in [pkg, *(d for d in pkg.rglob("*") if d.is_dir())]:
        init = folder / "__init__.py"
        if not init.exists() and folder.name != "data":
            init.write_text(f'"""Bundled copy of {src_dir.name} for one FMU."""\n', encoding="utf-8")
    return pkg


def unit_definitions(units: dict) -> ET.Element:
    node = ET.Element("UnitDefinitions")
    for name in sorted(units):
        unit = ET.SubElement(node, "Unit", name=name)
        exps = {k: str(v) for k, v in units[name].items() if k in BASE_UNITS and v}
        ET.SubElement(unit, "BaseUnit", exps)
    return node


def _honest_header(root) -> None:
    """The header of a pythonfmu model description: our tool and version after pythonfmu's (the tool still
    starts with ``PythonFMU``, which importers such as :mod:`.rewind` read), the date by
    :func:`pcvg_fmu.fmi.metadata.generation_date` (``SOURCE_DATE_EPOCH``), the copyright; the slave's own author
    and license stay."""
    from .metadata import COPYRIGHT, LICENSE, generation_date, package_version

    pythonfmu = root.get("generationTool") or "PythonFMU"
    root.set("generationTool", f"{pythonfmu}, built by pcvg-fmu {package_version()}")
    root.set("generationDateAndTime", generation_date())
    root.set("license", root.get("license") or LICENSE)
    author = root.get("author") or "pcvg-fmu"
    root.set("copyright", COPYRIGHT if author == "pcvg-fmu" else f"Copyright (c) 2026 the {author} authors "
             f"({root.get('license')} license)")


def complete_model_description(xml_bytes: bytes, meta: dict, units: dict, doc_note: str | None = None) -> bytes:
    """Add units, UnitDefinitions and a full ModelStructure to a pythonfmu model description.

    Parameters
    ----------
    meta : dict
        name -> dict(unit, deps (output dependencies, or None), init_deps, min, max).
    units : dict
        unit name -> base-unit exponents (for UnitDefinitions).
    """
    root = ET.fromstring(xml_bytes)
    _honest_header(root)
    variables = root.find("ModelVariables")
    index = {}
    used_units = set()
    for k, sv in enumerate(variables.findall("ScalarVariable"), start=1):
        name = sv.get("name")
        index[name] = k
        info = meta.get(name) or {}
        real = sv.find("Real")
        if real is None:
            continue
        unit = info.get("unit")
        if unit:
            real.set("unit", unit)
            used_units.add(unit)
        for bound in ("min", "max"):
            if info.get(bound) is not None:
                real.set(bound, repr(float(info[bound])))
        if info.get("start") is not None and real.get("start") is not None:
            start = float(info["start"])        # the exact value (repr reads back as itself); xs:double's INF
            real.set("start", repr(start) if math.isfinite(start) else ("INF" if start > 0 else "-INF"))
    missing = used_units - set(units)
    if missing:
        raise ValueError(f"units without a definition: {sorted(missing)}")
    old = root.find("UnitDefinitions")
    if old is not None:
        root.remove(old)
    cosim = list(root).index(root.find("CoSimulation"))
    root.insert(cosim + 1, unit_definitions({u: units[u] for u in used_units}))

    structure = root.find("ModelStructure")
    root.remove(structure)
    structure = ET.SubElement(root, "ModelStructure")
    outputs = [sv for sv in variables.findall("ScalarVariable") if sv.get("causality") == "output"]

    def _deps(names):
        try:
            return " ".join(str(index[n]) for n in names)
        except KeyError as exc:
            raise ValueError(f"dependency on an unknown variable {exc}") from None

    if outputs:
        out_node = ET.SubElement(structure, "Outputs")
        for sv in outputs:
            deps = meta[sv.get("name")]["deps"]
            attrs = {"index": str(index[sv.get("name")])}
            if deps is not None:
                attrs["dependencies"] = _deps(deps)
            ET.SubElement(out_node, "Unknown", attrs)
        init_node = ET.SubElement(structure, "InitialUnknowns")
        for sv in outputs:
            init_deps = meta[sv.get("name")]["init_deps"]
            ET.SubElement(init_node, "Unknown", {"index": str(index[sv.get("name")]),
                                                  "dependencies": _deps(init_deps or [])})
    return parseString(ET.tostring(root, encoding="utf-8")).toprettyxml(indent="  ", encoding="UTF-8")


def documentation_html(title: str, summary: str, equations: str, meta: dict, xml_bytes: bytes) -> str:
    """documentation/index.html of a pythonfmu FMU: what it implements and a table of its variables."""
    root = ET.fromstring(xml_bytes)
    rows = []
    for sv in root.find("ModelVariables").findall("ScalarVariable"):
        typed = sv[0] if len(sv) else None
        start = typed.get("start", "") if typed is not None else ""
        unit = (meta.get(sv.get("name")) or {}).get("unit") or ""
        bounds = " .. ".join(typed.get(b, "") for b in ("min", "max")) if typed is not None and (
            typed.get("min") or typed.get("max")) else ""
        rows.append((sv.get("name"), typed.tag if typed is not None else "", sv.get("causality"),
                     sv.get("variability"), unit, start, bounds, sv.get("description", "")))
    return documentation_page(title, summary, HOST_NOTE, equations, rows)


def documentation_page(title: str, summary: str, host_note: str, equations: str, rows) -> str:
    """An FMU's documentation/index.html; ``rows``: (name, type, causality, variability, unit, start,
    bounds, description) per variable."""
    cells = ["<tr>" + "".join(f"<td>{html.escape(str(x))}</td>" for x in row) + "</tr>" for row in rows]
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>{html.escape(title)}</title>
<style>body{{font-family:sans-serif;max-width:70em;margin:2em auto}}td,th{{border:1px solid #ccc;padding:2px 6px}}
table{{border-collapse:collapse}}pre{{background:#f6f6f6;padding:1em}}</style></head>
<body><h1>{html.escape(title)}</h1><p>{html.escape(summary)}</p>
<h2>Host</h2><p>{html.escape(host_note)}</p>
<h2>Equations</h2><pre>{html.escape(equations)}</pre>
<h2>Variables</h2><table><tr><th>name</th><th>type</th><th>causality</th><th>variability</th><th>unit</th>
<th>start</th><th>min .. max</th><th>description</th></tr>
{chr(10).join(cells)}
</table></body></html>
"""


def build_fmu(model_identifier: str, slave_source: str, src_dir: Path, modules, package_name: str, dest: Path,
              units: dict, title: str, summary: str, equations: str, extra_files=(), generated_files=None,
              build_info: dict | None = None, resource_files: dict | None = None) -> Path:
    """Build ``dest/<model_identifier>.fmu`` from a slave script and a bundled copy of ``modules``.

    The slave class (named ``model_identifier``) is instantiated once from the
    bundle to read its ``fmu_meta``, which describes the variables.  Its entry module is
    ``<model_identifier>__<package_name>``: unique per build, as the bundled package is.
    ``resource_files`` (file name -> text) go to the FMU's ``resources/`` folder.
    """
    from pythonfmu.builder import FmuBuilder

    dest = Path(dest)
    dest.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="pcvg_build_") as tmp:
        tmp = Path(tmp)
        bundle = bundle_package(Path(src_dir), modules, tmp, package_name, extra_files)
        for rel, text in (generated_files or {}).items():
            (bundle / rel).write_text(text, encoding="utf-8")
        # the entry module's name is unique per build (pythonfmu imports it by that name, resources/slavemodule.txt):
        # two builds of one model identifier (other start values, other sources) in one process then run their
        # own code, not whichever module of that name the process imported first
        script = tmp / f"{model_identifier}__{package_name}.py"
        script.write_text(slave_source, encoding="utf-8")
        import json

        requirements = tmp / "requirements.txt"
        requirements.write_text(HOST_REQUIREMENTS, encoding="utf-8")
        info = tmp / BUILD_INFO
        info.write_text(json.dumps({"model_identifier": model_identifier, "package": package_name,
                                    **(build_info or {})}, indent=1, sort_keys=True), encoding="utf-8")
        resources = []
        for rel, text in (resource_files or {}).items():
            (tmp / rel).write_text(text, encoding="utf-8")
            resources.append(tmp / rel)
        docs = tmp / "documentation"
        docs.mkdir()
        (docs / "index.html").write_text("<html><body>placeholder</body></html>", encoding="utf-8")
        before = set(sys.modules)
        sys.path.insert(0, str(tmp))
        try:
            fmu = FmuBuilder.build_FMU(script, dest=tmp / "out", project_files=[bundle, requirements, info, *resources],
                                       documentation_folder=docs, **CAPABILITIES)
            # the entry module by its file, never by its name: a host in this process (pythonfmu's binary) may
            # have imported another FMU's module of that name, with other start values
            loader = importlib.util.spec_from_file_location(f"_pcvg_build_entry_{model_identifier}", script)
            entry = importlib.util.module_from_spec(loader)
            loader.loader.exec_module(entry)
            slave_class = getattr(entry, model_identifier)
            slave = slave_class(instance_name="build", resources=str(tmp))
            meta = {name: dict(info) for name, info in slave.fmu_meta.items()}
            for var in slave.vars.values():     # pythonfmu writes starts with 16 digits: not always the value
                start = getattr(var, "start", None)
                if isinstance(start, float):
                    meta.setdefault(var.name, {})["start"] = start
        finally:
            sys.path.remove(str(tmp))
            for name in set(sys.modules) - before:      # the build must not leave the bundle imported
                del sys.modules[name]
        _rewrite(fmu, meta, units, title, summary, equations)
        final = dest / f"{model_identifier}.fmu"
        from ..io import atomic_path

        with atomic_path(final) as partial:
            shutil.copyfile(fmu, partial)
    return final


def _rewrite(fmu: Path, meta, units, title, summary, equations) -> None:
    with zipfile.ZipFile(fmu) as zf:
        items = [(info, zf.read(info.filename)) for info in zf.infolist()]
    md = next(data for info, data in items if info.filename == "modelDescription.xml")
    new_md = complete_model_description(md, meta, units)
    doc = documentation_html(title, summary, equations, meta, new_md).encode("utf-8")
    tmp = fmu.with_suffix(".rewrite")
    with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as zf:
        for info, data in items:
            if info.filename == "modelDescription.xml":
                data = new_md
            elif info.filename == "documentation/index.html":
                data = doc
            zf.writestr(info.filename, data)
    os.replace(tmp, fmu)
