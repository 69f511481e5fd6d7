"""Native (C99) FMI twins of the plant FMUs: the same plants, variables and rules, with no Python at run time.

* ``*.c``, ``*.h``: the FMI framework (``plant_core.c`` under ``plant_fmi2.c`` and ``plant_fmi3.c``), the integrator
  (``plant_rk4.c``), the drive (``plant_drive.c``), the one rigid-body engine (``arm_engine.c``) and the two
  contracts over it: ``arm.c`` (the Elfin3 and any URDF arm) and ``two_link.c`` (the paper's two-link plant);
* :mod:`.generate`: the generated header, model description and documentation, read from the Python plants;
* :mod:`.build`: :func:`~.build.build_native_plant` and :func:`~.build.native_sources`.
* :mod:`.probe` (with ``arm_probe.c``): the rigid-body engine ``arm_engine.c`` of one arm as a ctypes library, for
  tests and benchmarks; :mod:`.bench`: its speed (:func:`~.bench.engine_speed`, timed in C).

Nothing is imported here (the build needs a C compiler, and the generator the pythonfmu slave classes).
"""
