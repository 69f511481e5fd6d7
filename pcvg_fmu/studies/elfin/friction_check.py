"""Section 5.2 on the Elfin3 plant FMU under gravity: the identified friction against the plant's own.

For each drive preset (``ideal``: the plant's tanh law; ``real``: its Stribeck law with memory, gear
elasticity, torque ripple, encoder noise, quantisation and latency) and each joint, the procedure a user
runs (:func:`pcvg_fmu.identification.friction_experiment.run_friction_experiment`, then
:func:`pcvg_fmu.identification.identify_friction`) is scored against the friction the plant FMU declares:
its ``friction_*`` start values (eq. 10's shape, ``F = s (tanh(a v) - tanh(b v)) + c tanh(k v) + d v``)
or, where the preset sets ``friction_law = 1``, the static curve of the Stribeck law
``[Fc + (Fs - Fc) exp(-(v/vs)^2)] v / sqrt(v^2 + eps^2) + sigma2 v`` (``stribeck_*``).  The plant is a
black box to the identification; only this study reads the truth from it.

Scores per joint (relative to the true curve's peak over the tested speeds):

* ``rms_tested``: RMS of identified minus true at the tested speeds, both signs (the acceptance figure);
* ``rms_between``: the same on 400 log-spaced speeds from the slowest to the fastest tested one, both
  signs (the curve between the tested speeds, which the data pin only through the model's shape);
* ``below``: the error at a third of the slowest tested speed, and the slope at rest Ff'(0) (the
  friction model's Lipschitz constant of Theorem 1) identified against true: what the runs cannot see;
* ``memory``: (real drive) the friction the plant applies along the paper's joint tests (Cases 1 and 2,
  q = 0.0873 (1 - cos(pi t)) and (1 - cos(2 pi t))), with its lag ``friction_lag``, against the static
  curve and against the identified one.

``python -m pcvg_fmu.studies.elfin.friction_check [--drive ideal|real] [--out DIR] [--fmu-dir DIR] [--python-plant]``
writes ``friction_<drive>.png`` (identified against true, joints side by side), ``friction_check.json``,
``friction_check.md`` (the table) and each joint's log, parameters and Figure 6.
"""
from __future__ import annotations

import json
import math
import time
from pathlib import Path

import numpy as np

__all__ = ["SPEEDS", "JOINTS", "true_friction", "memory_error", "score", "friction_check", "main"]

#: The speeds of the check (rad/s): those of issue 23.
SPEEDS = (0.003, 0.01, 0.03, 0.06, 0.1, 0.3)
#: The joints checked: the gravity-loaded shoulder and elbow and the base.
JOINTS = (1, 2, 3)
#: The paper's joint tests (Cases 1 and 2): amplitude (rad) and angular frequency (rad/s) of q = A (1 - cos w t).
JOINT_TESTS = {"case1": (0.0873, math.pi), "case2": (0.0873, 2.0 * math.pi)}
_TANH = ("stiction", "stribeck_fast", "stribeck_slow", "coulomb", "coulomb_rate", "viscous")
_STRIBECK = ("stribeck_static", "stribeck_coulomb", "stribeck_velocity", "stribeck_viscous", "stribeck_smoothing")


def _plant_values(plant_fmu, preset: dict) -> dict:
    from fmpy import read_model_description

    md = read_model_description(str(plant_fmu))
    values = {v.name: float(v.start) for v in md.modelVariables
              if v.causality == "parameter" and v.type == "Real" and v.start is not None}
    values.update(preset)
    return values


def true_friction(plant_fmu, joint: int, preset: dict):
    """The plant's own static friction of ``joint`` under ``preset``: ``(F(v) vectorised, law, parameters,
    slope at rest, lag)``."""
    from plant_models.drive import stribeck_torque
    from plant_models.friction import friction_torque

    values = _plant_values(plant_fmu, preset)
    if int(values.get("friction_law", 0.0)) == 1:
        p = tuple(values[f"{name}[{joint}]"] for name in _STRIBECK)
        fs, fc, vs, sigma2, eps = p
        law = "Stribeck (friction_law = 1), static curve"
        f = np.vectorize(lambda v: stribeck_torque(v, v, *p), otypes=[float])
        return f, law, dict(zip(_STRIBECK, p)), fs / eps + sigma2, values.get(f"friction_lag[{joint}]", 0.0)
    p = tuple(values[f"friction_{name}[{joint}]"] for name in _TANH)
    s, a, b, c, k, d = p
    f = np.vectorize(lambda v: friction_torque(v, *p), otypes=[float])
    return f, "tanh (eq. 10's shape)", dict(zip(_TANH, p)), s * (a - b) + c * k + d, 0.0


def memory_error(stribeck: dict, lag: float, identified, peak: float, dt: float = 1e-4) -> dict:
    """Along each joint test: RMS and max of (plant friction with memory - static curve) and of
    (plant friction with memory - identified), relative to ``peak``."""
    from plant_models.drive import stribeck_torque

    p = tuple(stribeck[name] for name in _STRIBECK)
    out = {}
    for case, (amp, w) in JOINT_TESTS.items():
        t = np.arange(0.0, 4.0, dt)
        v = amp * w * np.sin(w * t)
        vf = np.empty_like(v)
        vf[0] = v[0]
        decay = math.exp(-dt / lag) if lag > 0 else 0.0
        for i in range(1, v.size):                       # v_f' = (v - v_f) / tau_h, exact for v held over dt
            vf[i] = v[i] + (vf[i - 1] - v[i]) * decay
        with_memory = np.array([stribeck_torque(a, b, *p) for a, b in zip(v, vf)])
        static = np.array([stribeck_torque(a, a, *p) for a in v])
        fit = identified(v)
        out[case] = {"peak_speed": amp * w,
                     "memory_vs_static_rms": float(np.sqrt(np.mean((with_memory - static) ** 2)) / peak),
                     "memory_vs_static_max": float(np.max(np.abs(with_memory - static)) / peak),
                     "memory_vs_identified_rms": float(np.sqrt(np.mean((with_memory - fit) ** 2)) / peak),
                     "memory_vs_identified_max": float(np.max(np.abs(with_memory - fit)) / peak)}
    return out


def score(result, truth, speeds=SPEEDS) -> dict:
    """The scores of one identified joint (see the module's docstring)."""
    from ...core.friction import friction_value

    f_true, law, params, slope_true, lag = truth
    s = np.asarray(speeds, dtype=float)
    tested = np.concatenate((-s[::-1], s))
    grid = np.geomspace(s.min(), s.max(), 400)
    grid = np.concatenate((-grid[::-1], grid))
    peak = float(np.max(np.abs(f_true(tested))))
    g = result.gamma
    err_tested = result.predict(tested) - f_true(tested)
    err_grid = result.predict(grid) - f_true(grid)
    v_low = s.min() / 3.0
    slope_fit = float(g[0] * (g[1] - g[2]) + g[3] * g[4] + g[5])
    out = {"law": law, "true": params, "identified": [float(x) for x in g], "peak": peak,
           "rms_tested": float(np.sqrt(np.mean(err_tested ** 2)) / peak),
           "max_tested": float(np.max(np.abs(err_tested)) / peak),
           "rms_between": float(np.sqrt(np.mean(err_grid ** 2)) / peak),
           "max_between": float(np.max(np.abs(err_grid)) / peak),
           "below": {"speed": v_low, "identified": float(result.predict(np.array([v_low]))[0]),
                     "true": float(f_true(np.array([v_low]))[0]),
                     "error": float((result.predict(np.array([v_low]))[0] - f_true(np.array([v_low]))[0]) / peak),
                     "slope_at_rest_identified": slope_fit, "slope_at_rest_true": float(slope_true)},
           "map_points": int(result.velocity.size), "fit_r2": float(result.r2)}
    if lag > 0:
        out["friction_lag"] = float(lag)
        out["memory"] = memory_error(params, lag, result.predict, peak)
    return out


def plot_check(rows: list, drive: str, path) -> None:
    """Identified against true friction, one panel per joint (|v| on a log axis), and the error below."""
    from ...plots import _pyplot, _save

    plt = _pyplot()
    fig, axes = plt.subplots(2, len(rows), figsize=(4.2 * len(rows), 6.2), sharex=True,
                             gridspec_kw={"height_ratios": [2.2, 1]}, squeeze=False)
    for col, row in enumerate(rows):
        res, truth, sc = row["result"], row["truth"], row["score"]
        s = np.asarray(row["speeds"])
        v = np.geomspace(s.min() / 10.0, s.max() * 1.5, 600)
        f_true = truth[0](v)
        top, bottom = axes[0, col], axes[1, col]
        top.semilogx(v, f_true, "k-", lw=1.6, label=f"plant: {truth[1]}")
        top.semilogx(v, res.predict(v), "C1--", lw=1.6, label="identified eq. (10)")
        pos = res.velocity > 0
        top.semilogx(res.velocity[pos], res.friction[pos], "o", color="C0", ms=5, label="map (+v)")
        top.semilogx(-res.velocity[~pos], -res.friction[~pos], "x", color="C3", ms=6, label="map (-v, mirrored)")
        for ax in (top, bottom):
            ax.axvspan(v.min(), s.min(), color="0.9", lw=0)
            ax.grid(True, which="both", alpha=0.3)
        top.set_title(f"joint {row['joint']}: RMS {100 * sc['rms_tested']:.2f} % of peak at the tested speeds",
                      fontsize=9)
        top.set_ylabel("friction torque (N m)")
        if col == 0:
            top.legend(loc="lower right", fontsize=7)
        bottom.semilogx(v, 100.0 * (res.predict(v) - f_true) / sc["peak"], "C1-")
        bottom.semilogx(s, 100.0 * (res.predict(s) - truth[0](s)) / sc["peak"], "o", color="C1", ms=4)
        bottom.axhline(0.0, color="k", lw=0.8)
        bottom.set_ylim(-12, 12)
        bottom.set_xlabel("|joint velocity| (rad/s); grey: below the slowest run")
        bottom.set_ylabel("identified - true (% of peak)")
    fig.suptitle(f"Section 5.2 on the Elfin3 plant FMU, gravity on, drive '{drive}'", fontsize=10)
    fig.tight_layout()
    _save(fig, path)
    plt.close(fig)


def _table(summary: list) -> str:
    lines = ["| drive | joint | true law | RMS at tested speeds | max at tested | RMS between | "
             "at v_min/3 | Ff'(0) identified / true | memory unseen, Case 1 / Case 2: RMS (max) |",
             "|---|---|---|---|---|---|---|---|---|"]
    for r in summary:
        sc = r["score"]
        mem = sc.get("memory")
        mem_text = ("—" if mem is None else " / ".join(
            f"{100 * mem[c]['memory_vs_static_rms']:.1f} % ({100 * mem[c]['memory_vs_static_max']:.0f} %)"
            for c in JOINT_TESTS))
        lines.append(f"| {r['drive']} | {r['joint']} | {sc['law']} | {100 * sc['rms_tested']:.2f} % | "
                     f"{100 * sc['max_tested']:.2f} % | {100 * sc['rms_between']:.2f} % | "
                     f"{100 * sc['below']['error']:+.1f} % | {sc['below']['slope_at_rest_identified']:.0f} / "
                     f"{sc['below']['slope_at_rest_true']:.0f} | {mem_text} |")
    return "\n".join(lines)


def friction_check(out, fmu_dir="dist/fmus", drives=("ideal", "real"), joints=JOINTS, speeds=SPEEDS,
                   native: bool = True, seed: int = 0, log=print):
    """Run the check; returns ``(summary rows, table text, written paths)``."""
    from ...fmi.drive import drive_preset
    from ...fmi.loops import plant_path
    from ...identification import identify_friction
    from ...identification.friction_experiment import FrictionExperiment, run_friction_experiment

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    plant = plant_path(fmu_dir, "elfin3", native)
    written, summary = [], []
    for drive in drives:
        preset = drive_preset(plant, drive)
        rows = []
        for joint in joints:
            t0 = time.perf_counter()
            stem = out / f"{drive}_joint{joint}"
            run_friction_experiment(plant, joint, FrictionExperiment(velocities=tuple(speeds)),
                                    stem.with_suffix(".csv"), plant_values=preset)
            t1 = time.perf_counter()
            result = identify_friction(stem.with_suffix(".csv"), stem.with_suffix(".json"),
                                       png=stem.with_suffix(".png"), seed=seed)
            t2 = time.perf_counter()
            truth = true_friction(plant, joint, preset)
            sc = score(result, truth, speeds)
            sc["seconds"] = {"experiment": t1 - t0, "identification": t2 - t1}
            rows.append({"joint": joint, "result": result, "truth": truth, "score": sc, "speeds": speeds})
            summary.append({"drive": drive, "joint": joint, "score": sc})
            written += [stem.with_suffix(s) for s in (".csv", ".json", ".png")]
            if log:
                log(f"{drive} joint {joint}: RMS {100 * sc['rms_tested']:.2f} % of peak at the tested speeds "
                    f"(experiment {t1 - t0:.1f} s, identification {t2 - t1:.1f} s)")
        png = out / f"friction_{drive}.png"
        plot_check(rows, drive, png)
        written.append(png)
    table = _table(summary)
    (out / "friction_check.md").write_text(table + "\n", encoding="utf-8")
    (out / "friction_check.json").write_text(json.dumps(
        {"plant": str(plant), "speeds": list(speeds), "rows": summary}, indent=1) + "\n", encoding="utf-8")
    written += [out / "friction_check.md", out / "friction_check.json"]
    return summary, table, written


def main(argv=None) -> int:
    import argparse

    p = argparse.ArgumentParser(prog="python -m pcvg_fmu.studies.elfin.friction_check", description=__doc__.split("\n")[0])
    p.add_argument("--drive", choices=["ideal", "real"], default="real",
                   help="ideal: the plant's default drive only; real (default): also its real-drive preset")
    p.add_argument("--joints", type=int, nargs="+", default=list(JOINTS))
    p.add_argument("--velocities", type=float, nargs="+", default=list(SPEEDS))
    p.add_argument("--out", default="results/elfin-friction")
    p.add_argument("--fmu-dir", default="dist/fmus")
    p.add_argument("--python-plant", action="store_true", help="the pythonfmu plant instead of its native twin")
    args = p.parse_args(argv)
    drives = ("ideal",) if args.drive == "ideal" else ("ideal", "real")
    _, table, written = friction_check(args.out, args.fmu_dir, drives, tuple(args.joints), tuple(args.velocities),
                                       native=not args.python_plant)
    print(table)
    print(f"wrote {len(written)} files in {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
