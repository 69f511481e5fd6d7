"""Issue 21, item 3: the library never imports the studies; only the command line and the benchmarks do.

The studies (``pcvg_fmu.studies``) are consumers of the library: the paper's scenarios, the Elfin3 cases and
their scoring.  A library module that leaned on one would make the library's behaviour depend on a study.
Read from the sources (function-local imports included), the way ``import_graph.py --strict`` reads them.
"""
import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PACKAGE = ROOT / "pcvg_fmu"
#: The modules allowed to import the studies: the command line and the benchmarks.
CONSUMERS = ("pcvg_fmu.cli", "pcvg_fmu.bench")


def _name(path: Path) -> str:
    rel = path.relative_to(ROOT).with_suffix("")
    return ".".join(rel.parts[:-1] if rel.name == "__init__" else rel.parts)


def _imported(path: Path, name: str):
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            yield from (a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                up = package.split(".")
                base = ".".join(up[: len(up) - node.level + 1] + ([base] if base else []))
            yield base
            yield from (f"{base}.{a.name}" for a in node.names)


def test_no_library_module_imports_a_study():
    offenders = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        name = _name(path)
        if name.startswith(CONSUMERS) or name.startswith("pcvg_fmu.studies"):
            continue
        used = sorted({m for m in _imported(path, name) if m == "pcvg_fmu.studies" or m.startswith("pcvg_fmu.studies.")})
        if used:
            offenders[name] = used
    assert offenders == {}


def test_the_experiments_on_a_plant_are_identification_and_the_gains_are_data():
    from pcvg_fmu import gains
    from pcvg_fmu.identification import friction_experiment, inertia_experiment
    from pcvg_fmu.references.elfin import case_reference
    from pcvg_fmu.studies.elfin.cases import elfin_case

    assert callable(friction_experiment.run_friction_experiment) and callable(inertia_experiment.identify_inertia)
    assert gains.GAINS_FILE.is_file() and set(gains.elfin_controller_params()) == {"ppc_vgfeso", "adrc", "pid"}
    # the study's cases are built on the library's references: the same numbers
    for n in (1, 3):
        assert elfin_case(n).reference().evaluate(1.234) == case_reference(n).evaluate(1.234)
