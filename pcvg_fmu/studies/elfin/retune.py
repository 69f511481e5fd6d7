"""The Elfin3 gains, derived with ``pcvg tune`` (:func:`pcvg_fmu.tuning.tune`), and written where the study
reads them (:data:`GAINS_FILE`).

``python -m pcvg_fmu.studies.elfin.retune [--drive ideal|real] [--set plant.NAME=VALUE ...] [--label TEXT]
[--budget 400] [--workers N] [--fmu-dir dist/fmus] [--out FILE]``

``--drive real``: the same, with the plant FMU's "real" drive preset (:mod:`pcvg_fmu.fmi.drive`: encoder noise
and latency, torque ripple, joint elasticity, Stribeck friction with memory) on in every run, into the real
drive's gains file (:data:`~.gains.GAINS_FILES`).  The fixed parts stay the ideal drive's: b0 and the friction
model are what an engineer would take from the data sheet, not from the imperfections; the drive's
measurement latency is known, so every law gets it as its ``loop_delay``.

``--set plant.NAME=VALUE`` (as ``pcvg simulate``'s): plant values on top of the preset in every run, e.g. link-side
encoders (``plant.encoder_side=0`` and ``plant.encoder_noise[i]=3.5e-6``, a 19-bit absolute encoder on the link);
``--out`` is then needed, and the file records ``drive``, ``plant`` (these values) and ``label`` (``--label``), by
which ``pcvg reproduce elfin-cartesian --drive real --set ...`` finds it (:func:`~.gains.find_gains_file`).

For each controller, one ``pcvg tune`` run on the native Elfin3 plant FMU (absolute angles, its effort limits
as torque limits), on Case 1's joint trajectory (``elfin-case-1``) for :data:`DURATION` seconds, admissible
only if it also holds with the rated :data:`PAYLOAD_KG` payload and with b0 off by x0.7 and x1.4:

* the plant starts as in Case 1 (:func:`case1_plant`: 1 degree off the reference on joints 2 and 3), so the
  start-up transient of the study is part of every run;
* the fixed parts are given, not searched: b0 = 1/M_ii at the home pose (:data:`~.gains.ELFIN_B0`), the
  paper's Table 3 funnel (:data:`~.cases.ELFIN_FUNNEL`, for every controller's score), and for PPC-VGFESO
  the friction model 0.8 x the plant's true friction (:func:`~.gains.nominal_friction_model`);
* the search starts from the paper's Section 4 gains (the registry defaults for six joints), so the result
  does not depend on the gains in the file it replaces;
* the search space, objective and admissibility are pcvg tune's (:mod:`pcvg_fmu.tuning.space`,
  :mod:`pcvg_fmu.tuning.objective`), seeded (:data:`SEED`).

The file holds, per controller, the tuned ``controller`` section (every FMI parameter of the six-joint
FMU) and a short report (the command's settings, the objective, whether it was admissible, the wall time).
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

__all__ = ["GAINS_FILE", "DURATION", "PAYLOAD_KG", "BUDGET", "SEED", "fixed_values", "retune", "main"]

from .gains import GAINS_FILE, GAINS_FILES  # noqa: E402  (re-exported: where this module writes)
#: Run length (s) of every tuning run, on Case 1's trajectory.
DURATION = 4.0
#: The Elfin3's rated payload (kg): the second scenario of every candidate.
PAYLOAD_KG = 3.0
BUDGET = 400
SEED = 0
KINDS = ("ppc_vgfeso", "adrc", "pid")


def fixed_values(kind: str) -> dict:
    """The controller values of a tuning run before the search: the paper's gains (its start) and the fixed
    parts (b0, funnel, friction model, observer start)."""
    from ...core.controllers.registry import default_params
    from ...core.params import flat_params
    from .cases import ELFIN_FUNNEL, N_JOINTS
    from .gains import ELFIN_B0, nominal_friction_model

    p = default_params(kind, N_JOINTS)
    values = flat_params(p)
    for key in [k for k in values if k == "sample_period" or k.startswith("torque_limit[")]:
        del values[key]                     # the torque limits are the plant's (pcvg tune reads its effort_limit)
    # PID has no b0: pcvg tune scales its gains by J = 1/b0 (the b0 given here)
    values.update({f"b0[{i + 1}]": float(b) for i, b in enumerate(ELFIN_B0)})
    if kind == "ppc_vgfeso":
        values.update({f"{name}[{i + 1}]": float(v) for name, v in ELFIN_FUNNEL.items() for i in range(N_JOINTS)})
        model = nominal_friction_model()
        values.update({f"friction_g{k + 1}[{i + 1}]": float(g) for i, row in enumerate(model.rows())
                       for k, g in enumerate(row)})
    return values


def case1_plant() -> dict:
    """The plant of Case 1 (:func:`~.cases.elfin_case`): its start pose 1 degree off the reference on joints 2 and 3,
    no payload, the encoder quantised: the tuning sees the start-up the study runs."""
    from .cases import elfin_case

    return elfin_case(1).plant_params()


def retune(kinds=KINDS, budget: int = BUDGET, workers=None, fmu_dir=None, seed: int = SEED, log=None,
           progress=None, drive: str = "ideal", plant: dict | None = None) -> dict:
    """Tune every kind of ``kinds`` (see the module docstring), with the plant values ``plant`` on top of the preset
    ``drive``; ``{kind: {"controller": {...}, "report": {...}}}``."""
    from ...fmi.build import ensure_fmus, native_available
    from ...fmi.loops import DEFAULT_FMU_DIR, plant_path
    from ...tuning import Executor, tune
    from .cases import ELFIN_FUNNEL
    from .gains import nominal_friction_model

    fmu_dir = Path(fmu_dir or DEFAULT_FMU_DIR)
    native = native_available()
    ensure_fmus(fmu_dir, kinds=(), joints=(6,), plants=("elfin3",), native=native, log=log)
    plant_fmu = plant_path(fmu_dir, "elfin3", native)
    from ...fmi.drive import drive_preset

    preset = drive_preset(plant_fmu, drive)
    extra = {str(k): float(v) for k, v in dict(plant or {}).items()}
    if extra:
        from ...fmi.start_values import check_fmu_values

        check_fmu_values(plant_fmu, "plant", extra)          # a name the FMU lacks: InputError before any run
    plant_values = {**case1_plant(), **preset, **extra}
    # a drive's measurement latency is known (one EtherCAT cycle): every law is told it (loop_delay)
    latency = float(preset.get("measurement_latency", 0.0))
    funnel = [ELFIN_FUNNEL[k] for k in ("mu0", "mu_inf", "l", "rho1", "rho2")]
    out = {}
    with Executor(workers=workers) as executor:
        for kind in kinds:
            values = fixed_values(kind)
            if latency:
                values["loop_delay"] = latency
            t0 = time.perf_counter()
            res = tune(kind, plant_fmu, "elfin-case-1", payloads=(PAYLOAD_KG,), budget=budget, executor=executor,
                       seed=seed, funnel=funnel, friction=nominal_friction_model() if kind == "ppc_vgfeso" else None,
                       duration=DURATION, fmu_dir=fmu_dir, controller_values=values, plant_values=plant_values,
                       bisect=False, progress=progress, log=log)
            seconds = time.perf_counter() - t0
            rep = res.report
            nominal = rep["winner"]["runs"][0] if rep["winner"]["runs"] else {}
            out[kind] = {
                "controller": dict(sorted(res.controller.items())),
                "report": {"admissible": res.admissible, "verdict": rep.get("verdict"),
                           "objective_rad": nominal.get("objective_rad"),
                           "scenarios": [{"label": r["label"], "admissible": r["admissible"],
                                          "objective_rad": r["objective_rad"]} for r in rep["winner"]["runs"]],
                           "evaluations": rep["search"]["evaluations"], "seed": seed, "budget": budget,
                           "reference": "elfin-case-1", "duration_s": DURATION, "payload_kg": PAYLOAD_KG,
                           "wall_time_s": round(seconds, 1), "executor": rep["executor"], "drive": drive,
                           **({"plant": extra} if extra else {})}}
    return out


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m pcvg_fmu.studies.elfin.retune", description=__doc__.split("\n\n")[0])
    p.add_argument("--kinds", default=",".join(KINDS), help="controllers to tune (default all three)")
    p.add_argument("--budget", type=int, default=BUDGET, help=f"evaluations per controller (default {BUDGET})")
    p.add_argument("--workers", type=int, help="processes (default all cores)")
    p.add_argument("--seed", type=int, default=SEED)
    p.add_argument("--fmu-dir", default="dist/fmus")
    p.add_argument("--drive", default="ideal", choices=sorted(GAINS_FILES),
                   help="the plant's drive preset during the tuning (default ideal)")
    p.add_argument("--set", action="append", metavar="plant.NAME=VALUE",
                   help="a plant value on top of the drive preset in every run, e.g. plant.encoder_side=0 (needs --out)")
    p.add_argument("--label", help="what the --set values make of the plant (the study's table rows), e.g. "
                                   "'link-side encoders'")
    p.add_argument("--out", help="the gains file to write (default: the study's for that drive)")
    a = p.parse_args(argv)
    from ...fmi.start_values import set_values
    from ...io import InputError, write_json
    from ...progress import ProgressBar

    try:
        extra = set_values(a.set, {"plant": {}})["plant"]
    except InputError as exc:
        p.error(str(exc))
    if extra and not a.out:
        p.error("--set: name the gains file with --out (the study finds it by the plant values it records)")
    if a.label and not extra:
        p.error("--label names what --set makes of the plant: give --set too")
    a.out = a.out or str(GAINS_FILES[a.drive])

    kinds = tuple(k.strip() for k in a.kinds.split(",") if k.strip())
    old = {}
    if Path(a.out).exists():
        old = json.loads(Path(a.out).read_text(encoding="utf-8"))
    if old.get("drive", a.drive) != a.drive or dict(old.get("plant") or {}) != extra:
        old = {}                                    # another plant's gains: not kept beside these
    new = retune(kinds, a.budget, a.workers, a.fmu_dir, a.seed,
                 log=lambda m: print(m, file=sys.stderr, flush=True), progress=ProgressBar, drive=a.drive, plant=extra)
    data = {**{k: v for k, v in old.items() if k in KINDS}, **new}
    command = "python -m pcvg_fmu.studies.elfin.retune" + (f" --drive {a.drive}" if a.drive != "ideal" else "")
    command += "".join(f" --set plant.{k}={v:g}" for k, v in extra.items())
    head = {"about": f"The Elfin3 study's gains, written by {command} (pcvg tune on Case 1, see "
                     "pcvg_fmu/studies/elfin/retune.py)"}
    if extra:
        head.update({"drive": a.drive, "plant": extra, "label": a.label or old.get("label")})
    data = {**head, **{k: data[k] for k in KINDS if k in data}}
    write_json(data, a.out)
    for k in kinds:
        r = new[k]["report"]
        print(f"{k}: admissible {r['admissible']}, RMS {r['objective_rad']:.3g} rad, {r['evaluations']} evaluations, "
              f"{r['wall_time_s']:.0f} s")
    print(f"wrote {a.out}")
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
