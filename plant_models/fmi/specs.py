"""TEMPORARY plant specs over the flat layout (replaced by the plant package's own)."""
from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class PlantFmuSpec:
    name: str
    model_identifier: str
    slave: str
    modules: tuple
    data_files: tuple
    units: dict
    title: str
    summary: str
    equations: str


def _units(module, name):
    import importlib
    return getattr(importlib.import_module(f"plant_models.{module}"), name)


PLANTS = {
    "two_link": PlantFmuSpec("two_link", "TwoLinkArm", "fmu_slave:TwoLinkSlave",
                             ("friction.py", "integrators.py", "two_link.py", "fmu_base.py", "fmu_slave.py"), (),
                             _units("fmu_slave", "PLANT_UNITS"), "Two-link arm plant", "Two-link arm.", "(1)"),
    "elfin3": PlantFmuSpec("elfin3", "Elfin3Arm", "fmu_slave_elfin3:Elfin3Slave",
                           ("friction.py", "integrators.py", "six_dof.py", "fmu_base.py", "fmu_slave_elfin3.py"),
                           ("data/elfin3.json",), _units("fmu_slave_elfin3", "ELFIN3_UNITS"), "Elfin3 plant",
                           "Elfin3.", "(1)"),
}
