"""Tests of the plant FMU adapters and specs (plant_models.fmi) and of the package's independence.

* the specs are complete: every variable of each plant slave has a unit of
  its spec's table and a real description, every bound is a rule the
  parameter classes enforce, and the bundled modules import each other only
  through files that the spec bundles;
* the built plant FMUs carry the bounds and a 10 s / 1 ms default experiment,
  pass ``fmpy`` validation, and instantiate repeatedly in one process;
* plant_models imports nothing from pcvg_fmu (static check of every file).
"""
from __future__ import annotations

import ast
import importlib
import re
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from plant_models.fmi.specs import PLANTS, PlantFmuSpec

REPO = Path(__file__).resolve().parents[2]
PACKAGE = REPO / "plant_models"
#: Parameters whose rule holds only together with another parameter: the values that make it apply.
CONTEXT = {"elfin3": {"payload_mass_after": {"payload_step_time": 1.0}}}
BELOW = 1.0     # how far below a min (or above a max) the refusal is checked


def slave_class(spec: PlantFmuSpec):
    module, _, cls = spec.slave.partition(":")
    return getattr(importlib.import_module(f"plant_models.{module}"), cls)


def make_slave(spec: PlantFmuSpec):
    return slave_class(spec)(instance_name="test")


def squash(text: str) -> str:
    """Lower-case words, with '_', brackets and commas read as spaces ("q0[1]" -> "q0 1")."""
    return " ".join(w for w in re.split(r"[\s_\[\],]+", text.lower()) if w)


def base_name(name: str) -> str:
    return name.partition("[")[0]


@pytest.fixture(scope="module", params=sorted(PLANTS))
def spec(request):
    return PLANTS[request.param]


# ---------------------------------------------------------------------------
# the specs
# ---------------------------------------------------------------------------
def test_specs_are_keyed_by_name_and_name_existing_files(spec):
    assert PLANTS[spec.name] is spec
    module, colon, cls = spec.slave.partition(":")
    assert colon and cls and module.replace(".", "/") + ".py" in spec.modules
    for rel in spec.modules + spec.data_files:
        assert (PACKAGE / rel).is_file(), rel
        assert not Path(rel).is_absolute() and ".." not in Path(rel).parts
    assert not any(Path(m).name == "__init__.py" for m in spec.modules)
    assert slave_class(spec).__name__ == cls
    assert spec.title and spec.summary and spec.equations.strip()


def test_every_variable_has_a_unit_of_the_spec_and_a_real_description(spec):
    slave = make_slave(spec)
    assert slave.vars and set(slave.fmu_meta) == {v.name for v in slave.vars.values()}
    used = set()
    for v in slave.vars.values():
        meta = slave.fmu_meta[v.name]
        assert set(meta) == {"unit", "deps", "init_deps", "min", "max"}, v.name
        assert meta["unit"] in spec.units, v.name
        used.add(meta["unit"])
        desc = v.description or ""
        assert desc.strip(), v.name
        assert squash(desc) != squash(v.name), (v.name, desc)
        assert squash(base_name(v.name)) not in (squash(desc), squash(desc).rsplit(" ", 1)[0]), (v.name, desc)
        assert len(desc.split()) >= 3, (v.name, desc)
    assert used == set(spec.units), "the spec's unit table should list exactly the units used"
    for exps in spec.units.values():
        assert set(exps) <= {"kg", "m", "s", "A", "K", "mol", "cd", "rad"}


def test_descriptions_name_the_joint_and_the_term():
    slave = make_slave(PLANTS["two_link"])
    desc = {v.name: v.description for v in slave.vars.values()}
    assert desc["disturbance_amplitude[1,1]"].startswith("amplitude of the 1st sinusoidal disturbance on joint 1;")
    assert desc["disturbance_frequency[2,2]"].startswith("angular frequency of the 2nd sinusoidal disturbance on "
                                                         "joint 2;")
    assert desc["torque_limit[1]"].startswith("torque limit of joint 1")
    assert desc["q0[2]"] == "initial joint position, joint 2; must be >= -1000 and <= 1000"
    assert desc["friction_viscous[2]"] == "viscous coefficient d of the friction of joint 2; must be >= 0 and <= 10000"
    elfin = {v.name: v.description for v in make_slave(PLANTS["elfin3"]).vars.values()}
    assert elfin["effort_limit[3]"].startswith("torque limit of joint 3")
    assert elfin["rotor_inertia[6]"].startswith("motor rotor inertia of joint 6")


def test_an_unknown_unit_or_an_empty_description_is_refused_at_construction(spec):
    cls = slave_class(spec)
    no_units = type("NoUnits", (cls,), {"UNITS": {}})
    with pytest.raises(ValueError, match="is not in UNITS"):
        no_units(instance_name="test")
    slave = make_slave(spec)
    for unit, desc, match in (("rad", "", "no description"), ("rad", "   ", "no description"),
                              ("furlong", "a length", "not in UNITS")):
        with pytest.raises(ValueError, match=match):
            slave._add("extra", "parameter", "fixed", unit, desc, getter=lambda: 0.0, start=0.0)


def _initialise(slave):
    """What exitInitializationMode checks: the validation table, then the model's own rules."""
    from plant_models.fmi.limits import check_parameters

    check_parameters(slave.p)
    slave._make_arm()


def test_bounds_are_the_rules_the_parameter_classes_enforce(spec):
    """Every min/max is a rule: a value past it is refused at initialisation; an unbounded parameter takes -1, +2."""
    slave = make_slave(spec)
    params = [v for v in slave.vars.values() if str(v.causality).endswith("parameter")]
    assert params
    start = dict(slave.p)
    bounded = 0
    for v in params:
        meta = slave.fmu_meta[v.name]
        context = CONTEXT.get(spec.name, {}).get(v.name, {})
        for bound, beyond in (("min", -BELOW), ("max", BELOW)):
            if meta[bound] is None:
                continue
            bounded += 1
            assert (start[v.name] >= meta[bound]) if bound == "min" else (start[v.name] <= meta[bound]), v.name
            slave.p.update(start, **context)
            slave.p[v.name] = meta[bound] + beyond
            with pytest.raises(ValueError):
                _initialise(slave)
        if meta["min"] == 0.0 and "must be > 0" in v.description:
            slave.p.update(start, **context)
            slave.p[v.name] = 0.0
            with pytest.raises(ValueError):
                _initialise(slave)
        if meta["min"] is None and meta["max"] is None:
            for value in (-1.0, 2.0):
                slave.p.update(start)
                slave.p[v.name] = value
                _initialise(slave)       # accepted: no rule was invented
        slave.p.update(start)
    assert bounded >= 10


@pytest.mark.parametrize("name, key, low, high", [
    ("two_link", "m1", 0.0, 1e3), ("two_link", "I2", 0.0, 1e3), ("two_link", "max_substep", 1e-6, 0.1),
    ("two_link", "torque_limit[2]", 0.0, None), ("two_link", "payload_step_time", 0.0, None),
    ("two_link", "friction_coulomb[1]", 0.0, 1e4), ("two_link", "q0[1]", -1e3, 1e3),
    ("two_link", "disturbance_frequency[1,2]", -1e6, 1e6), ("two_link", "gravity", 0.0, 100.0),
    ("elfin3", "quantise_encoder", 0.0, 1.0), ("elfin3", "max_substep", 1e-6, 0.1),
    ("elfin3", "effort_limit[6]", 0.0, None), ("elfin3", "rotor_inertia[1]", 0.0, 1.0),
    ("elfin3", "payload_mass", 0.0, 100.0), ("elfin3", "payload_step_time", None, None),
    ("elfin3", "friction_stribeck_slow[4]", 0.0, 1e5), ("elfin3", "dq0[3]", -1e4, 1e4),
])
def test_named_bounds(name, key, low, high):
    meta = make_slave(PLANTS[name]).fmu_meta[key]
    assert (meta["min"], meta["max"]) == (low, high)


def _bundle_target(module_file: str, node: ast.ImportFrom) -> list[str]:
    """Files (relative to plant_models) a relative import in ``module_file`` needs."""
    folder = Path(module_file).parent.parts
    base = folder[:len(folder) - (node.level - 1)] if node.level > 1 else folder
    assert node.level - 1 <= len(folder), f"{module_file}: import beyond the package"
    if node.module:
        return ["/".join(base + tuple(node.module.split("."))) + ".py"]
    return ["/".join(base + (alias.name,)) + ".py" for alias in node.names]


def test_bundled_modules_import_only_bundled_module_files(spec):
    """Relative imports of module files that the spec bundles; no absolute plant_models imports."""
    for rel in spec.modules:
        tree = ast.parse((PACKAGE / rel).read_text(encoding="utf-8"))
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom) and node.level:
                for target in _bundle_target(rel, node):
                    assert target in spec.modules, f"{rel} imports {target}, which {spec.name} does not bundle"
            elif isinstance(node, ast.ImportFrom):
                assert node.module.split(".")[0] != "plant_models", rel
            elif isinstance(node, ast.Import):
                assert all(a.name.split(".")[0] != "plant_models" for a in node.names), rel


def test_default_experiment_is_ten_seconds_at_one_millisecond(spec):
    de = slave_class(spec).default_experiment
    assert (de.start_time, de.stop_time, de.step_size) == (0.0, 10.0, 1e-3)


# ---------------------------------------------------------------------------
# the built FMUs
# ---------------------------------------------------------------------------
@pytest.fixture(scope="module")
def plant_fmus(tmp_path_factory):
    from pcvg_fmu.fmi.build import PlantSpec

    out = tmp_path_factory.mktemp("plant_fmus")
    return {name: PlantSpec(name).build(out) for name in PLANTS}


def test_built_fmus_carry_the_bounds_and_the_default_experiment_and_validate(spec, plant_fmus):
    from fmpy import read_model_description
    from fmpy.validation import validate_fmu

    path = plant_fmus[spec.name]
    assert path.name == f"{spec.model_identifier}.fmu"
    assert validate_fmu(str(path)) == []
    md = read_model_description(str(path))
    assert md.coSimulation.modelIdentifier == spec.model_identifier
    de = md.defaultExperiment
    assert (float(de.startTime), float(de.stopTime), float(de.stepSize)) == (0.0, 10.0, 1e-3)
    meta = make_slave(spec).fmu_meta
    assert [v.name for v in md.modelVariables] == list(meta)
    n_bounds = 0
    for v in md.modelVariables:
        m = meta[v.name]
        assert v.unit == m["unit"] and v.description
        for bound in ("min", "max"):
            written = getattr(v, bound)
            assert (None if written is None else float(written)) == m[bound], (v.name, bound)
            n_bounds += written is not None
    assert n_bounds >= 10
    assert {u.name for u in md.unitDefinitions} == set(spec.units)


def test_built_fmu_instantiates_repeatedly_in_one_process(spec, plant_fmus):
    """pythonfmu 0.7 over-releases the entry module's dict once per instantiation (see fmi/base.py)."""
    script = textwrap.dedent("""
        import sys
        from fmpy import extract, read_model_description
        from fmpy.fmi2 import FMU2Slave

        path = sys.argv[1]
        md = read_model_description(path)
        unzipped = extract(path)
        ref = {v.name: v.valueReference for v in md.modelVariables}["q[1]"]
        values = []
        for k in range(4):
            fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzipped, instanceName=f"i{k}",
                            modelIdentifier=md.coSimulation.modelIdentifier)
            fmu.instantiate()
            fmu.setupExperiment(startTime=0.0)
            fmu.enterInitializationMode()
            fmu.exitInitializationMode()
            for i in range(5):
                fmu.doStep(i * 1e-3, 1e-3)
            values.append(fmu.getReal([ref])[0])
            fmu.terminate()
            fmu.freeInstance()
        assert len(set(values)) == 1, values
        print("ok", values[0])
    """)
    r = subprocess.run([sys.executable, "-c", script, str(plant_fmus[spec.name])], capture_output=True,
                       text=True, timeout=120)
    assert r.returncode == 0 and r.stdout.startswith("ok"), r.stdout + r.stderr


# ---------------------------------------------------------------------------
# independence
# ---------------------------------------------------------------------------
def _imported_names(tree: ast.AST, module_parts: tuple[str, ...]) -> list[str]:
    """Absolute names of every import in ``tree`` (function-local ones included)."""
    names = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names += [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = module_parts[:len(module_parts) - node.level]
                names.append(".".join(base + ((node.module,) if node.module else ())))
            else:
                names.append(node.module)
        elif (isinstance(node, ast.Call) and node.args and isinstance(node.args[0], ast.Constant)
              and isinstance(node.args[0].value, str)
              and getattr(node.func, "attr", getattr(node.func, "id", "")) in ("import_module", "__import__")):
            names.append(node.args[0].value)
    return names


def test_plant_models_imports_nothing_from_pcvg_fmu():
    files = sorted(PACKAGE.rglob("*.py"))
    assert len(files) >= 10
    for path in files:
        parts = ("plant_models",) + path.relative_to(PACKAGE).with_suffix("").parts
        tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
        for name in _imported_names(tree, parts):
            assert name.split(".")[0] != "pcvg_fmu", f"{path.relative_to(REPO)} imports {name}"


def test_the_import_check_sees_local_and_relative_imports():
    tree = ast.parse("def f():\n    import pcvg_fmu.params\n    from ..x import y\n"
                     "    importlib.import_module('pcvg_fmu.cli')\n")
    names = _imported_names(tree, ("plant_models", "fmi", "base"))
    assert names == ["pcvg_fmu.params", "plant_models.x", "pcvg_fmu.cli"]
