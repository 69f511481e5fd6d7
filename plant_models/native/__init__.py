"""Native (C99) FMI twins of the plant FMUs: the same plants, variables and rules, with no Python at run time.

* ``*.c``, ``*.h``: the FMI framework (``plant_core.c`` under ``plant_fmi2.c`` and ``plant_fmi3.c``), the integrator
  (``plant_rk4.c``) and one model per plant (``two_link.c``, ``elfin3.c``), mirrors of the Python plants;
* :mod:`.generate`: the generated header, model description and documentation, read from the Python plants;
* :mod:`.build`: :func:`~.build.build_native_plant` and :func:`~.build.native_sources`.
* :mod:`.probe` (with ``arm_probe.c``): the rigid-body engine ``arm.c`` of one arm as a ctypes library, for
  tests and benchmarks; :mod:`.bench`: its speed (:func:`~.bench.engine_speed`, timed in C).

Nothing is imported here (the build needs a C compiler, and the generator the pythonfmu slave classes).
"""
