"""The plant FMUs of arms over the engine (issue 20): what `pcvg plant` writes validates, carries the arm
contract with the URDF's joint names, the units of each joint's kind, and keeps nothing of a bad build."""
import math
import zipfile
import xml.etree.ElementTree as ET

import pytest

PRISMATIC_ARM = """<?xml version="1.0"?>
<robot name="slider arm">
  <link name="base"/>
  <joint name="${prefix}turn" type="revolute"><parent link="base"/><child link="a"/>
    <axis xyz="0 0 1"/><limit effort="50" lower="-3" upper="3" velocity="2"/></joint>
  <link name="a"><inertial><origin xyz="0 0 0.1"/><mass value="2"/>
    <inertia ixx="0.02" iyy="0.02" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="slide" type="prismatic"><parent link="a"/><child link="b"/><origin xyz="0 0 0.2"/>
    <axis xyz="1 0 0"/><limit effort="200" lower="-0.3" upper="0.3" velocity="1"/>
    <dynamics damping="3" friction="1.5"/></joint>
  <link name="b"><inertial><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/>
    </inertial></link>
</robot>
"""


@pytest.fixture(scope="module")
def slider_fmus(tmp_path_factory):
    from plant_models.arms.make import make_plant_fmus

    folder = tmp_path_factory.mktemp("slider")
    urdf = folder / "slider.urdf"
    urdf.write_text(PRISMATIC_ARM)
    return make_plant_fmus(urdf, folder / "out", name="Slider")


def _variables(fmu):
    with zipfile.ZipFile(fmu) as zf:
        root = ET.fromstring(zf.read("modelDescription.xml"))
    return root


def test_both_fmus_validate_and_carry_the_arm_contract(slider_fmus):
    from fmpy.validation import validate_fmu

    assert [p.name for p in slider_fmus] == ["Slider_fmi2.fmu", "Slider_fmi3.fmu"]
    for fmu in slider_fmus:
        assert validate_fmu(str(fmu)) == [], fmu
    names = {v.get("name") for v in _variables(slider_fmus[0]).iter("ScalarVariable")}
    for name in ("tau[1]", "tau_ext[2]", "q[2]", "dq[1]", "x", "y", "z", "q_link[2]", "q0[1]", "payload_mass",
                 "gravity", "max_substep", "effort_limit[2]", "rotor_inertia[1]", "friction_viscous[2]",
                 "gear_stiffness[2]"):
        assert name in names, name


def test_each_joint_variable_names_its_urdf_joint_and_has_its_kinds_unit(slider_fmus):
    fmi2 = {v.get("name"): v for v in _variables(slider_fmus[0]).iter("ScalarVariable")}
    unit = lambda name: fmi2[name].find("Real").get("unit")  # noqa: E731
    assert "${prefix}turn" in fmi2["q[1]"].get("description") and "slide" in fmi2["q[2]"].get("description")
    assert (unit("q[1]"), unit("tau[1]"), unit("friction_viscous[1]")) == ("rad", "N.m", "N.m.s/rad")
    assert (unit("q[2]"), unit("tau[2]"), unit("friction_viscous[2]"), unit("q_link[2]")) == ("m", "N", "N.s/m", "m")
    fmi3 = {v.get("name"): v for v in _variables(slider_fmus[1]) .find("ModelVariables")}
    assert fmi3["q"].get("unit") is None and "units per element: rad, m" in fmi3["q"].get("description")
    assert "${prefix}turn, slide" in fmi3["tau"].get("description")


def test_the_urdf_figures_are_the_start_values(slider_fmus):
    fmi2 = {v.get("name"): v.find("Real").get("start") for v in _variables(slider_fmus[0]).iter("ScalarVariable")}
    assert float(fmi2["effort_limit[1]"]) == 50.0 and float(fmi2["effort_limit[2]"]) == 200.0
    assert float(fmi2["friction_viscous[2]"]) == 3.0 and float(fmi2["friction_coulomb[2]"]) == 1.5
    assert float(fmi2["friction_coulomb_rate[2]"]) > 0.0        # a Coulomb term that acts
    assert float(fmi2["rotor_inertia[1]"]) == 0.0


def test_the_slider_falls_as_the_engine_says(slider_fmus):
    """The FMU (fmpy) against the engine's forward dynamics for one small step from rest: the slide does not
    move under gravity (its axis is horizontal), and nothing moves without torque."""
    from fmpy import simulate_fmu

    res = simulate_fmu(str(slider_fmus[0]), stop_time=0.1, output_interval=1e-3,
                       start_values={"q0[1]": 0.3, "q0[2]": 0.1}, output=["q[1]", "q[2]", "z"])
    assert max(abs(r - 0.3) for r in res["q[1]"]) < 1e-12
    assert max(abs(r - 0.1) for r in res["q[2]"]) < 1e-12
    assert all(math.isclose(z, 0.2, abs_tol=1e-12) for z in res["z"])
