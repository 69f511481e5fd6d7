"""``pcvg demo`` and ``pcvg reproduce``: which study runs on which engine, with its FMUs checked or built first.

The command line parses and forwards here; each study module does the work.
"""
from __future__ import annotations

__all__ = ["STUDIES", "ENGINES", "reproduce", "demo"]

#: The studies ``pcvg reproduce`` runs.
STUDIES = ("paper-2link", "elfin-joint", "elfin-cartesian", "saturation", "elfin-friction")
#: The loops a study runs on: pure Python, the pythonfmu FMUs, their native (C) twins.
ENGINES = ("python", "fmu", "native")


def _engine(study: str, engine: str | None, native: bool) -> str:
    from ..io import InputError

    if engine is not None and engine not in ENGINES:
        raise InputError(f"--engine {engine}: choose from {', '.join(ENGINES)}")
    if native:
        if engine not in (None, "fmu", "native"):
            raise InputError(f"--native with --engine {engine}: the native twins are FMUs (--engine fmu)")
        return "native"
    if engine is not None:
        return engine
    return "fmu" if study.startswith("elfin") else "python"


def demo(out, fmu_dir, native: bool = False, progress=None, log=None):
    """Section 4 through the FMUs (``native``: their C twins): ``(metrics, written)``."""
    from ..fmi.loops import check_study_fmus
    from ..io import check_result_target
    from .paper_2link import reproduce_paper_2link

    check_result_target(out)
    check_study_fmus(fmu_dir, (2,), ("two_link",), native, log=log)
    return reproduce_paper_2link(out, progress=progress, engine="native" if native else "fmu", fmu_dir=fmu_dir,
                                 scenario="paper-2link")


def reproduce(study: str, out=None, engine: str | None = None, native: bool = False, drive: str = "ideal",
              fmu_dir="dist/fmus", progress=None, log=None, plant_values: dict | None = None, gains=None):
    """Run ``study`` (:data:`STUDIES`) into ``out`` (default ``results/<study>``) on ``engine`` (default: python for
    the two-link studies, fmu for the Elfin3 ones; ``native`` picks the C twins); returns
    ``(metrics or None, printable text or None, written files)``.  ``plant_values`` (Elfin3 studies): the cases run
    once more with these plant values on top of the preset ``drive``, with the gains tuned for that plant (``gains``,
    a gains file, or the package's: :func:`pcvg_fmu.studies.elfin.study.reproduce_elfin`).
    :class:`~pcvg_fmu.io.InputError` for a combination the study does not have."""
    from ..fmi.loops import check_study_fmus
    from ..io import InputError, check_result_target

    if study not in STUDIES:
        raise InputError(f"study {study!r}: choose from {', '.join(STUDIES)}")
    out = out or f"results/{study}"
    check_result_target(out)
    engine = _engine(study, engine, native)
    if drive != "ideal" and not study.startswith("elfin"):
        raise InputError(f"--drive {drive}: only the Elfin3 studies have a drive preset (elfin-joint, "
                         "elfin-cartesian)")
    if (plant_values or gains) and not study.startswith("elfin"):
        raise InputError(f"{'--set plant.NAME=VALUE' if plant_values else '--gains'}: only the Elfin3 studies run "
                         "a plant FMU with other values (elfin-joint, elfin-cartesian)")
    if study == "saturation":
        if engine != "python":
            raise InputError(f"saturation with --engine {engine}: this study runs the pure-Python loop (the "
                             "PPC-VGFESO-AS FMUs are tested equal to it)")
        from .saturation import reproduce_saturation

        _, table, written = reproduce_saturation(out, progress=progress)
        return None, table, written
    if study == "elfin-friction":
        from .elfin.friction_check import friction_check

        if plant_values or gains:
            raise InputError(f"elfin-friction with {'--set plant.NAME=VALUE' if plant_values else '--gains'}: "
                             "Section 5.2 runs the plant FMU at its start values (and --drive real's preset)")

        if engine == "python":
            raise InputError("elfin-friction with --engine python: Section 5.2 runs on the plant FMU")
        check_study_fmus(fmu_dir, (6,), ("elfin3",), engine == "native", log=log)
        _, table, written = friction_check(out, fmu_dir, ("ideal",) if drive == "ideal" else ("ideal", "real"),
                                           native=engine == "native", log=log)
        return None, table, written
    if study.startswith("elfin"):
        from .elfin.study import reproduce_elfin

        if engine in ("fmu", "native"):
            check_study_fmus(fmu_dir, (6,), ("elfin3",), engine == "native", log=log)
        metrics, written, table = reproduce_elfin(study, out, engine, fmu_dir, progress, drive=drive,
                                                  plant_values=plant_values, gains=gains)
        return metrics, table, written
    from .paper_2link import reproduce_paper_2link

    if engine in ("fmu", "native"):
        check_study_fmus(fmu_dir, (2,), ("two_link",), engine == "native", log=log)
    metrics, written = reproduce_paper_2link(out, progress=progress, engine=engine, fmu_dir=fmu_dir)
    return metrics, None, written
