"""One C compiler driver per package, with one set of flags: pcvg_fmu.fmi.ccompiler (controllers, the stepper,
the benchmark's hosts) and plant_models.native.build (plants, the engine probe), each its own copy as neither
package imports the other.

Both drivers have the same functions and write the same command for the same compile; every other module of
the packages and the tests reaches the compiler through them (a compile of its own would be a second flag set).
tests/native/test_fmi_conformance.py::test_both_builders_share_one_flag_set keeps CFLAGS equal; this adds the
rest.  No compiler is run here.
"""
import ast
import inspect
import subprocess
from pathlib import Path

import pytest

from pcvg_fmu.fmi import ccompiler, rebuild
from plant_models.native import build as plant_build

ROOT = Path(__file__).resolve().parents[2]
DRIVERS = {"pcvg_fmu/fmi/ccompiler.py", "plant_models/native/build.py"}


def test_one_set_of_flags_and_warnings():
    assert ccompiler.CFLAGS == plant_build.CFLAGS
    assert ccompiler.WARNINGS == plant_build.WARNINGS == ("-pedantic", "-Wall", "-Wextra")
    assert set(ccompiler.WARNINGS) <= set(ccompiler.CFLAGS)
    # the rebuild "as another tool would" adds no warning of its own: ours, as errors
    assert rebuild.STRICT_FLAGS == (*ccompiler.WARNINGS, "-Werror")


def test_both_drivers_have_the_same_functions():
    for name in ("compile_c", "run_compiler", "find_compiler", "fmi_headers"):
        assert callable(getattr(ccompiler, name)) and callable(getattr(plant_build, name)), name
    for name in ("compile_c", "run_compiler"):
        a, b = (inspect.signature(getattr(m, name)) for m in (ccompiler, plant_build))
        assert [(p.name, p.kind, p.default) for p in a.parameters.values()] == \
               [(p.name, p.kind, p.default) for p in b.parameters.values()], name


@pytest.mark.parametrize("options", [{}, {"shared": False, "libs": ("-lm", "-ldl")}, {"strict": True},
                                     {"defines": {"API": "1"}, "include_dirs": ["inc", "fmi"]}])
def test_the_same_compile_is_the_same_command(monkeypatch, tmp_path, options):
    commands = {}
    for module in (ccompiler, plant_build):
        def run(cmd, module=module):
            commands[module.__name__] = [str(c) for c in cmd]
            return subprocess.CompletedProcess(cmd, 0, "", "")

        monkeypatch.setattr(module, "run_compiler", run)
        module.compile_c(["a.c", "b.c"], tmp_path / "out", cc="cc", **options)
    controller, plant = commands.values()
    assert controller == plant
    assert controller[:1 + len(ccompiler.CFLAGS)] == ["cc", *ccompiler.CFLAGS]
    assert ("-Werror" in controller) == bool(options.get("strict"))
    assert ("-shared" in controller) == options.get("shared", True)


def _is_subprocess_call(node) -> bool:
    return (isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute) and isinstance(node.func.value, ast.Name)
            and node.func.value.id == "subprocess" and node.func.attr in ("run", "Popen", "call", "check_call",
                                                                          "check_output"))


def _compiler_calls(path: Path):
    """(function, line) of each subprocess call in ``path`` made by a function that names a C compiler or its
    flags (``cc``, find_compiler, CFLAGS, "gcc", "-std=c99", "-Wall", ...): a compile of its own (a
    ``--version`` query is not one)."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    hits = []
    for fn in ast.walk(tree):
        if not isinstance(fn, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Module)):
            continue
        body = [n for n in ast.walk(fn)] if not isinstance(fn, ast.Module) else \
            [n for stmt in fn.body if not isinstance(stmt, (ast.FunctionDef, ast.ClassDef)) for n in ast.walk(stmt)]
        # a version query (`gcc --version` for the compatibility page) compiles nothing
        calls = [n for n in body if _is_subprocess_call(n) and not (
            n.args and isinstance(n.args[0], ast.List) and any(isinstance(e, ast.Constant) and e.value == "--version"
                                                               for e in n.args[0].elts))]
        if not calls:
            continue
        names = {n.id for n in body if isinstance(n, ast.Name)} | {n.attr for n in body if isinstance(n, ast.Attribute)}
        strings = {n.value for n in body if isinstance(n, ast.Constant) and isinstance(n.value, str)}
        if names & {"cc", "find_compiler", "_compiler", "CFLAGS", "WARNINGS", "STRICT_FLAGS"} or \
                strings & {"cc", "gcc", "clang"} or any(s.startswith(("-std=", "-W", "-O", "-shared", "-ffp"))
                                                         for s in strings):
            hits += [(getattr(fn, "name", "<module>"), call.lineno) for call in calls]
    return hits


def test_every_compile_goes_through_the_driver():
    found = {}
    for folder in ("pcvg_fmu", "plant_models", "tests", "build_scripts"):
        for path in sorted((ROOT / folder).rglob("*.py")):
            rel = path.relative_to(ROOT).as_posix()
            if rel in DRIVERS:
                continue
            hits = _compiler_calls(path)
            if hits:
                found[rel] = hits
    assert not found, f"compiler calls outside pcvg_fmu.fmi.ccompiler / plant_models.native.build: {found}"


def test_the_drivers_start_the_compiler_in_one_place():
    for rel in DRIVERS:
        source = (ROOT / rel).read_text(encoding="utf-8")
        tree = ast.parse(source)
        owners = [fn.name for fn in ast.walk(tree) if isinstance(fn, ast.FunctionDef)
                  for node in ast.walk(fn) if isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute)
                  and isinstance(node.func.value, ast.Name) and node.func.value.id == "subprocess"]
        # run_compiler; the controller driver's probe also runs `cc --version` to see that the compiler runs
        assert set(owners) <= {"run_compiler", "_runs"}, (rel, owners)
        assert owners.count("run_compiler") == 1, (rel, owners)
