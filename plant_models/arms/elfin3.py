"""The Elfin3 as an :class:`~plant_models.arms.description.ArmDescription`: the figures of its data file
(``data/elfin3.json``) as :class:`plant_models.elfin3.params.Elfin3Params` reads them, through the kernels'
``rpy_matrix`` and ``inertia_about_origin``, so that the engine's tables hold the Python model's numbers."""
from __future__ import annotations

from ..elfin3.kernels import inertia_about_origin, rpy_matrix
from ..elfin3.params import Elfin3Params
from .description import REVOLUTE, ArmDescription

__all__ = ["elfin3_description"]


def elfin3_description(params: Elfin3Params | None = None, name: str = "Elfin3Arm") -> ArmDescription:
    """The Elfin3 (default: ``Elfin3Params.from_json()``) as the engine's data."""
    p = Elfin3Params.from_json() if params is None else params
    n = len(p.joint_names)
    return ArmDescription(
        name=name, source="plant_models/data/elfin3.json", joint_names=p.joint_names, joint_types=(REVOLUTE,) * n,
        origin_xyz=p.origin_xyz, fixed_rows=tuple(tuple(x for row in rpy_matrix(rpy) for x in row)
                                                  for rpy in p.origin_rpy),
        links=tuple(inertia_about_origin(m, c, i) for m, c, i in zip(p.link_mass, p.link_com, p.link_inertia)),
        tool_point=(0.0, 0.0, p.tool_offset_z), effort_limit=p.effort_limit,
        friction=tuple(f.as_tuple() for f in p.friction), link_names=tuple(f"link{i + 1}" for i in range(n)),
        base_link="base_link", tip_link="link6", gear_ratio=p.gear_ratio, rotor_inertia=p.rotor_inertia,
        encoder_counts_per_motor_rev=p.encoder_counts_per_motor_rev, gravity=p.gravity, max_substep=p.max_substep,
        payload_mass=p.payload_mass)
