"""The two modelDescription writers have one shape: pcvg_fmu.fmi.native_build (controllers) and
plant_models.native.generate (plants), each its own copy as neither package imports the other.

For the same FMI version both write the same root attributes in the same order, the same top-level elements in
the same order, the same kind of ModelStructure, the same buildDescription skeleton, and serialise the same way;
both are written by the same functions (one model_description for FMI 2 and 3, the same helpers).  No compiler:
the writers are called on a controller's and a plant's variables directly.  (fmpy validation of the built FMUs:
tests/native/test_native_fmus.py and tests/plant_models/test_native_plant.py.)
"""
import inspect
from xml.etree import ElementTree as ET

import pytest

from pcvg_fmu.fmi import native_build
from plant_models.native import build as plant_build
from plant_models.native import generate

HELPERS = ("_header", "_cosim", "_units", "_common", "_variables", "_structure", "_pretty")


@pytest.fixture(scope="module")
def plant_table():
    pytest.importorskip("pythonfmu")
    return generate.plant_table("two_link")


def _controller(fmi):
    values = native_build.controller_values("pid", 2)
    variables = (native_build.fmi2_variables if fmi == 2 else native_build.fmi3_variables)(values)
    sources = (*native_build.NATIVE_SOURCES, "pcvg_config.h", native_build.GLUE[fmi])
    return (native_build.model_description("pid", 2, fmi, values, variables, "PcvgPid2", "{token}", sources),
            native_build.build_description("PcvgPid2", sources))


def _plant(table, fmi):
    sources, _ = plant_build._c_files("two_link", fmi)
    return (generate.model_description(table, fmi, "TwoLinkArm", "token", sources),
            generate.build_description("TwoLinkArm", sources, "-ffp-contract=off"))


def _tags(node):
    return [child.tag for child in node]


def test_both_modules_are_written_by_the_same_functions():
    for module in (native_build, generate):
        missing = [name for name in (*HELPERS, "model_description", "build_description") if not hasattr(module, name)]
        assert not missing, (module.__name__, missing)
        assert not hasattr(module, "model_description_fmi3"), module.__name__
        # one writer for both FMI versions: the version is a parameter of the writer and of each part's helper
        assert "fmi" in inspect.signature(module.model_description).parameters, module.__name__
        params = {name: list(inspect.signature(getattr(module, name)).parameters) for name in HELPERS}
        assert params["_header"][0] == "fmi", module.__name__                 # it makes the root
        for name in ("_cosim", "_common", "_variables", "_structure"):
            assert params[name][:2] == ["root", "fmi"], (module.__name__, name)
        assert params["_units"][0] == "root" and params["_pretty"] == ["root"], module.__name__
        assert list(inspect.signature(module.build_description).parameters) == ["identifier", "sources",
                                                                                "compiler_options"]
        assert list(inspect.signature(module.model_description).parameters)[-3:] == ["identifier", "token", "sources"]
        other = "plant_models.native.generate" if module is native_build else "pcvg_fmu.fmi.native_build"
        assert other in module.__doc__, module.__name__        # the shape is written down, naming the other copy


@pytest.mark.parametrize("fmi", [2, 3])
def test_same_root_attributes_elements_and_structure_for_the_same_fmi_version(plant_table, fmi):
    (c_md, _), (p_md, _) = _controller(fmi), _plant(plant_table, fmi)
    c, p = ET.fromstring(c_md), ET.fromstring(p_md)
    assert c.tag == p.tag == "fmiModelDescription"
    assert list(c.attrib) == list(p.attrib)              # the same header attributes, in the same order
    assert c.get("fmiVersion") == p.get("fmiVersion") == f"{fmi}.0"
    assert _tags(c) == _tags(p) == ["CoSimulation", "UnitDefinitions", "LogCategories", "DefaultExperiment",
                                    "ModelVariables", "ModelStructure"]
    assert _tags(c.find("LogCategories")) == _tags(p.find("LogCategories"))
    assert [cat.get("name") for cat in c.find("LogCategories")] == [cat.get("name") for cat in p.find("LogCategories")]
    assert list(c.find("DefaultExperiment").attrib) == list(p.find("DefaultExperiment").attrib)
    cs_c, cs_p = c.find("CoSimulation"), p.find("CoSimulation")
    assert list(cs_c.attrib)[0] == list(cs_p.attrib)[0] == "modelIdentifier"
    # FMI 2 lists the C files in the model description, FMI 3 in buildDescription.xml
    assert _tags(cs_c) == _tags(cs_p) == (["SourceFiles"] if fmi == 2 else [])
    if fmi == 2:
        for cs in (cs_c, cs_p):
            assert [f.get("name") for f in cs.find("SourceFiles")] and all(
                f.get("name").endswith(".c") for f in cs.find("SourceFiles"))
    structure = {tuple(dict.fromkeys(_tags(md.find("ModelStructure")))) for md in (c, p)}
    assert structure == {("Outputs", "InitialUnknowns") if fmi == 2 else ("Output", "InitialUnknown")}
    variables = {tuple(dict.fromkeys(_tags(md.find("ModelVariables")))) for md in (c, p)}
    if fmi == 2:
        assert variables == {("ScalarVariable",)}
    else:
        assert all(tags[0] == "Float64" for tags in variables)
        assert c.find("ModelVariables")[0].attrib == p.find("ModelVariables")[0].attrib     # the time, vr 0


def test_same_build_description_skeleton(plant_table):
    (_, c_bd), (_, p_bd) = _controller(3), _plant(plant_table, 3)
    c, p = ET.fromstring(c_bd), ET.fromstring(p_bd)
    for root in (c, p):
        assert root.tag == "fmiBuildDescription" and root.attrib == {"fmiVersion": "3.0"}
        assert _tags(root) == ["BuildConfiguration"]
        assert _tags(root[0]) == ["SourceFileSet", "Library"]
        files = root[0].find("SourceFileSet")
        assert files.get("language") == "C99" and files.get("compilerOptions")
        names = [f.get("name") for f in files.findall("SourceFile")]
        assert names and all(n.endswith(".c") for n in names)
        assert root[0].find("Library").get("name") == "m"


@pytest.mark.parametrize("fmi", [2, 3])
def test_the_same_serialisation(plant_table, fmi):
    """Either module's serialiser gives the other's bytes (same declaration, indent and attribute quoting)."""
    for md, bd in (_controller(fmi), _plant(plant_table, fmi)):
        for text in (md, bd):
            assert text.startswith(b'<?xml version="1.0" encoding="UTF-8"?>\n<fmi')
            assert text.splitlines()[2].startswith(b"  <")            # two-space indent
            root = ET.fromstring(text)
            for node in root.iter():              # the tree without the pretty print's whitespace
                node.text = node.text if node.text and node.text.strip() else None
                node.tail = None
            assert native_build._pretty(root) == generate._pretty(root) == text
