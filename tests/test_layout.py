"""The layout is the architecture: boundaries, no cycles, one registry; the core's contracts."""
import ast
from pathlib import Path

import pytest

from pcvg_fmu.core.controllers import (KIND_ORDER, KINDS, PARAMETERS, default_params, get_kind, make_controller,
                                       params_from_flat)
from pcvg_fmu.core.params import ParameterError, flat_params

ROOT = Path(__file__).resolve().parent.parent
PAPER_INPUT = ([0.45, 0.55], [0.5, 0.5], [0.1, -0.1], [0.0, 0.0])


def _imports(path: Path, package: str):
    """Absolute names of every module ``path`` imports, function-local imports included."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    parts = package.split(".")
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for a in node.names:
                yield a.name
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = parts[: len(parts) - node.level + 1]
                yield ".".join(base + ([node.module] if node.module else []))
            else:
                yield node.module


def _modules(top: str):
    for path in sorted((ROOT / top).rglob("*.py")):
        rel = path.relative_to(ROOT).with_suffix("")
        name = ".".join(rel.parts[:-1] if rel.name == "__init__" else rel.parts)
        package = name if rel.name == "__init__" else name.rpartition(".")[0]
        yield name, path, package


def test_core_imports_no_fmi_and_no_plotting():
    for name, path, package in _modules("pcvg_fmu/core"):
        for mod in _imports(path, package):
            top = mod.split(".")[0]
            assert top not in ("fmpy", "pythonfmu", "matplotlib", "plant_models"), (name, mod)
            if top == "pcvg_fmu":
                assert mod.startswith("pcvg_fmu.core"), (name, mod)


def test_plant_models_import_nothing_of_the_controller_side():
    found = list(_modules("plant_models"))
    assert found
    for name, path, package in found:
        for mod in _imports(path, package):
            assert mod.split(".")[0] != "pcvg_fmu", (name, mod)


def test_no_import_cycle():
    graph = {}
    mods = {n: (p, pkg) for top in ("pcvg_fmu", "plant_models", "build_scripts") for n, p, pkg in _modules(top)}
    for name, (path, package) in mods.items():
        deps = set()
        for mod in _imports(path, package):
            while mod and mod not in mods:
                mod = mod.rpartition(".")[0]
            if mod and mod != name and not name.startswith(mod + "."):   # a module's own package is no cycle
                deps.add(mod)
        graph[name] = deps
    state = {}

    def visit(n, stack):
        state[n] = 1
        for d in graph[n]:
            if state.get(d) == 1:
                pytest.fail("import cycle: " + " -> ".join(stack[stack.index(d):] + [d]))
            if d not in state:
                visit(d, stack + [d])
        state[n] = 2

    for n in graph:
        if n not in state:
            visit(n, [n])


def test_tests_mirror_the_layout():
    """tests/<name>/ tests pcvg_fmu/<name> (a package or a module); tests/plant_models/ the plant side.

    Only this file, test_docs.py (the README and docs/) and conftest.py stand at the root; every folder is a package (``tests.<name>``), so two
    folders may hold modules of one name and a helper is imported as ``tests.<folder>._helper``.
    """
    tests = ROOT / "tests"
    assert sorted(p.name for p in tests.glob("*.py")) == ["__init__.py", "conftest.py", "test_docs.py", "test_layout.py"]
    folders = sorted(p for p in tests.iterdir() if p.is_dir() and not p.name.startswith((".", "__")))
    assert folders
    for folder in folders:
        name = folder.name
        mirrored = (name == "plant_models" or (ROOT / "pcvg_fmu" / name).is_dir()
                    or (ROOT / "pcvg_fmu" / f"{name}.py").is_file())
        assert mirrored, f"tests/{name}/ mirrors nothing in pcvg_fmu/ or plant_models/"
        assert (folder / "__init__.py").is_file(), f"tests/{name}/ is not a package"
        assert list(folder.glob("test_*.py")), f"tests/{name}/ holds no test module"
        assert not [p for p in folder.iterdir() if p.is_dir() and not p.name.startswith((".", "__"))], name


def test_build_scripts_are_thin_entries():
    for path in (ROOT / "build_scripts").glob("*.py"):
        tree = ast.parse(path.read_text())
        defs = [n for n in tree.body if isinstance(n, (ast.FunctionDef, ast.ClassDef))]
        assert defs == [], (path.name, [d.name for d in defs])


# ------------------------------------------------------------------ the registry
def test_every_kind_is_one_complete_record():
    assert KIND_ORDER == ("ppc_vgfeso", "adrc", "pid")
    from pcvg_fmu.fmi.naming import UNITS
    from pcvg_fmu.plots import COLORS, LABELS

    for key, kind in KINDS.items():
        params = default_params(key, 3)
        assert isinstance(params, kind.params)
        assert isinstance(make_controller(key, params), kind.controller)
        assert kind.model_identifier(3) == f"Pcvg{kind.fmu_id}3"
        assert COLORS[key] == kind.color and LABELS[key] == kind.title
        assert kind.outputs[0].name == "tau" and kind.equations
        signals = set(kind.controller.SIGNALS)
        for sig in kind.outputs:
            assert sig.name in signals and sig.description and (sig.boolean or sig.unit in UNITS), (key, sig)
        for flat in flat_params(params):
            unit, desc = kind.parameter_info(flat)
            assert unit in UNITS and desc, (key, flat)


def test_a_parameter_without_metadata_is_an_error():
    import dataclasses

    kind = dataclasses.replace(get_kind("pid"), parameter_overrides={})
    with pytest.raises(KeyError, match="ki.*no unit and description"):
        kind.parameter_info("ki[1]")
    assert "ki" not in PARAMETERS


def test_unknown_controller_is_named():
    with pytest.raises(ValueError, match="unknown controller 'lqr'"):
        get_kind("lqr")


@pytest.mark.parametrize("name", ["friction_gX2[1]", "friction_g7[1]", "k3[1]", "k2", "k2[x]", "k2[1", "k2[0]"])
def test_params_from_flat_rejects_names_it_does_not_know(name):
    with pytest.raises(ParameterError):
        params_from_flat("ppc_vgfeso", 2, {name: 1.0})


def test_params_from_flat_round_trip():
    p = default_params("ppc_vgfeso", 2)
    assert params_from_flat("ppc_vgfeso", 2, flat_params(p)) == p


# ----------------------------------------------------------------- core contracts
@pytest.mark.parametrize("key", KIND_ORDER)
def test_step_returns_a_fresh_list(key):
    ctrl = make_controller(key, default_params(key, 2))
    a = ctrl.step(0.0, *PAPER_INPUT)
    b = ctrl.step(1e-3, *PAPER_INPUT)
    assert a is not b and a is not ctrl.signals["tau"]
    a[0] = 1e9                                   # the caller's list is the caller's
    assert ctrl.signals["tau"][0] != 1e9


def test_pid_state_is_not_in_its_signals():
    ref = make_controller("pid", default_params("pid", 2))
    ctrl = make_controller("pid", default_params("pid", 2))
    for k in range(5):
        t = k * 1e-3
        want = ref.step(t, *PAPER_INPUT)
        got = ctrl.step(t, *PAPER_INPUT)
        assert got == want
        for name in ("e", "integral", "de"):
            ctrl.signals[name][:] = [123.0, -45.0]    # scribbling on what is shown changes nothing
    state = ctrl.get_state()
    fresh = make_controller("pid", default_params("pid", 2))
    fresh.set_state(state)
    assert fresh.step(5e-3, *PAPER_INPUT) == ref.step(5e-3, *PAPER_INPUT)


def test_observer_exposes_its_friction_rows():
    ctrl = make_controller("ppc_vgfeso", default_params("ppc_vgfeso", 2))
    assert ctrl.observer.friction_rows == ctrl.params.friction.rows()
    assert not hasattr(ctrl.observer, "_g")


# ------------------------------------------------------------ CLI expressions
def test_expressions_can_write_nan_and_inf():
    from pcvg_fmu.references.trajectories import compile_expression

    assert compile_expression("inf")(0.0) == float("inf")
    assert compile_expression("nan")(0.0) != compile_expression("nan")(0.0)
    assert compile_expression("min(1, inf) * t")(2.0) == 2.0


def test_a_math_error_names_the_expression_and_the_time():
    from pcvg_fmu.references.trajectories import compile_expression

    f = compile_expression("sqrt(1 - t)")
    with pytest.raises(ValueError, match=r"'sqrt\(1 - t\)' at t = 2 s: math domain error"):
        f(2.0)
    with pytest.raises(ValueError, match=r"'1/t' at t = 0 s"):
        compile_expression("1/t")


# ------------------------------------------------------------------ the library never imports the studies
# Issue 21, item 3: the studies (pcvg_fmu.studies) are consumers of the library; only the command line and the
# benchmarks import them.  Read from the sources (function-local imports included), as import_graph.py --strict.
_PACKAGE = ROOT / "pcvg_fmu"
#: The modules allowed to import the studies: the command line and the benchmarks.
_STUDY_CONSUMERS = ("pcvg_fmu.cli", "pcvg_fmu.benchmarks")


def _module_name(path: Path) -> str:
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
    for path in sorted(_PACKAGE.rglob("*.py")):
        name = _module_name(path)
        if name.startswith(_STUDY_CONSUMERS) or name.startswith("pcvg_fmu.studies"):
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
