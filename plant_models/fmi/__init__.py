"""FMI 2.0 co-simulation adapters (pythonfmu) of the plants, and the specs their build reads.

* :mod:`.base`: :class:`~.base.PlantSlave`, what the plant slaves share;
* :mod:`.two_link`, :mod:`.elfin3`: the slaves of the two arms;
* :mod:`.units`: the unit tables;
* :mod:`.specs`: one :class:`~.specs.PlantFmuSpec` per plant FMU (``PLANTS``).

Nothing is imported here: the FMU bundles carry an empty stub in place of
this file, and ``specs`` must load without pythonfmu.
"""
