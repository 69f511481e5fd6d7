"""The units of the plant FMUs: unit name -> exponents of the SI base units (and rad).

Each table lists exactly the units its slave uses; a slave refuses a
variable whose unit is not in its table.
"""
from __future__ import annotations

__all__ = ["TWO_LINK_UNITS", "ELFIN3_UNITS", "ARM_UNITS", "PRISMATIC_UNIT"]

TWO_LINK_UNITS = {"rad": dict(rad=1), "rad/s": dict(rad=1, s=-1), "rad/s2": dict(rad=1, s=-2),
                  "N.m": dict(kg=1, m=2, s=-2), "kg": dict(kg=1), "m": dict(m=1), "kg.m2": dict(kg=1, m=2),
                  "m/s2": dict(m=1, s=-2), "s": dict(s=1), "s/rad": dict(s=1, rad=-1),
                  "N.m.s/rad": dict(kg=1, m=2, s=-1, rad=-1), "N.m/rad": dict(kg=1, m=2, s=-2, rad=-1), "1": {}}

ELFIN3_UNITS = {"rad": dict(rad=1), "rad/s": dict(rad=1, s=-1), "N.m": dict(kg=1, m=2, s=-2), "kg": dict(kg=1),
                "m": dict(m=1), "m/s2": dict(m=1, s=-2), "s": dict(s=1), "s/rad": dict(s=1, rad=-1),
                "N.m.s/rad": dict(kg=1, m=2, s=-1, rad=-1), "kg.m2": dict(kg=1, m=2), "1": {},
                "N.m/rad": dict(kg=1, m=2, s=-2, rad=-1)}

#: Any arm over the engine: the Elfin3's units and those of a prismatic joint's variables.
ARM_UNITS = {**ELFIN3_UNITS, "m/s": dict(m=1, s=-1), "N": dict(kg=1, m=1, s=-2), "N.s/m": dict(kg=1, s=-1),
             "s/m": dict(s=1, m=-1), "N/m": dict(kg=1, s=-2)}
#: A revolute joint's unit -> the prismatic joint's.
PRISMATIC_UNIT = {"rad": "m", "rad/s": "m/s", "N.m": "N", "kg.m2": "kg", "s/rad": "s/m", "N.m.s/rad": "N.s/m",
                  "N.m/rad": "N/m"}
