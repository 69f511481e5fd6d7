"""Why the ADRC loses to the PID under the Elfin3's real drive: scans of its observer bandwidth and b0 (issue 23).

``python -m pcvg_fmu.studies.elfin.adrc_scan [--fmu-dir dist/fmus] [--workers 1] [--sections ...]
[--set plant.NAME=VALUE ...] [--out FILE.json]``

Every point is scored exactly as ``pcvg tune`` scores a candidate in the real drive's tuning
(:mod:`pcvg_fmu.studies.elfin.retune`): Case 1's trajectory and start, 4 s, the plant FMU's ``real`` preset, the
drive's latency as the law's ``loop_delay``, the four scenarios (nominal, b0 x 0.7, b0 x 1.4, the rated 3 kg
payload), the objective (RMS e of the worst moving joint after 0.3 s, measured q) and the admissibility (no
saturation, no chatter).  The ADRC set of a point is the bandwidth parameterisation kp = omega_c^2,
kv = 2 zeta omega_c, a constant-gain LESO of bandwidth omega_o (omega0 = omegaT = omega_o, tL = 0), b0 = 1/M_ii
(:data:`~.gains.ELFIN_B0`) times a factor.

Sections (``--sections``, default all):

``bandwidth``
    omega_o x omega_c (zeta = 1) under the preset: which sets hold in all four scenarios, and their objective.
``b0``
    b0 = factor / M_ii for factors up to M_ii / J_motor (the motor-side inertia the elastic joint leaves the
    drive with at high frequency), at a few (omega_o, omega_c).
``ablation``
    The preset with one imperfection removed at a time (latency, gear elasticity, encoder noise, torque ripple,
    Stribeck friction): the fastest observer on the grid that holds in all four scenarios (omega_c = 60 rad/s),
    and the best objective of the grid.  The one whose removal lifts the limit is the cause.
``mode``
    The frequency at which an unstable set's torque oscillates (the peak of its spectrum over the first second).
``filter``
    The measurement the LESO sees filtered (a block between the plant's q and the controller's q): a first-order
    low-pass, and a notch at the mode's frequency; each at the best stable set and at a faster one.
``tuned``
    The stored real-drive ADRC set (:data:`~.gains.GAINS_FILES`), scored the same way.
``latency``
    Where the drive's latency goes (every law, the stored real-drive gains, Cases 3 and 4): ``loop_delay = 1``
    predicts the state one sample ahead and acts on the reference one sample ahead, as for a torque that reaches
    the drive late; the preset's latency is on the measurement instead, so the arm leads the reference by about a
    sample.  The link's lead (ms: the fit q_link - q_ref = lead dq_ref + c over joints 1-3 after 1 s), and Me / Ae
    as run and with the reference fed one sample late (what a law told that its latency is the measurement's
    would act on).

``--set plant.NAME=VALUE`` (as ``pcvg simulate``'s) puts plant values on top of the preset in every section, e.g.
link-side encoders (``plant.encoder_side=0``, ``plant.encoder_noise[1..6]=3.5e-6``); the ``tuned`` section then
scores the gains tuned for that plant (:func:`~.gains.find_gains_file`), and ``latency`` runs that plant too.

Prints one table per section, and writes every figure to ``--out`` (JSON) if given.
"""
from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

__all__ = ["SECTIONS", "ABLATIONS", "adrc_problem", "adrc_values", "scan", "main"]

SECTIONS = ("bandwidth", "b0", "ablation", "mode", "filter", "tuned", "latency")
#: Observer bandwidths omega_o and controller bandwidths omega_c of the bandwidth scan (rad/s).
OMEGA_O = (30.0, 45.0, 60.0, 90.0, 120.0, 180.0, 250.0, 400.0)
OMEGA_C = (30.0, 60.0, 120.0)
#: b0 factors of the b0 scan, and its (omega_o, omega_c) pairs; 4.83 = M_22 / J_motor,2 at the home pose.
B0_FACTORS = (0.5, 0.7, 1.0, 1.5, 2.0, 3.0, 4.83)
B0_PAIRS = ((60.0, 60.0), (120.0, 60.0), (250.0, 60.0), (250.0, 120.0))
#: The ablation: name -> (prefixes of the preset's parameters removed, loop_delay), on the omega_o grid at omega_c.
ABLATIONS = {
    "real preset": ((), None),
    "no latency (loop_delay 0)": (("measurement_latency",), 0.0),
    "rigid gears": (("gear_",), None),
    "no encoder noise": (("encoder_noise", "quantise_encoder"), None),
    "no torque ripple": (("ripple_",), None),
    "no Stribeck friction": (("friction_law", "stribeck_", "friction_lag"), None),
}
ABLATION_OMEGA_C = 60.0
ABLATION_OMEGA_O = (30.0, 60.0, 90.0, 120.0, 180.0, 250.0, 400.0, 600.0)
#: Filters of the filter section: label -> ("lowpass", time constant s) or ("notch", Hz, pole radius).
FILTERS = {"none": None, "low-pass 0.5 ms": ("lowpass", 5e-4), "low-pass 2 ms": ("lowpass", 2e-3),
           "notch 70 Hz": ("notch", 70.0, 0.7)}
FILTER_SETS = ((55.0, 76.0, 0.6), (120.0, 100.0, 0.6))
#: The unstable set whose torque spectrum the mode section reads: (omega_o, omega_c).
MODE_SET = (120.0, 60.0)


# ------------------------------------------------------------------------------------------ the problem
def adrc_problem(fmu_dir, executor, drop=(), loop_delay=None, plant=None):
    """The real drive's ADRC tuning problem (:func:`pcvg_fmu.tuning.tuner.prepare`, as the retune sets it up), with
    the preset's parameters whose names start with one of ``drop`` removed, ``loop_delay`` instead of the drive's
    latency, and ``plant`` values on top.  Returns the :class:`~pcvg_fmu.tuning.objective.Problem`."""
    from ...fmi.drive import drive_preset
    from ...fmi.loops import plant_path
    from ...tuning.tuner import prepare
    from .cases import ELFIN_FUNNEL
    from .retune import DURATION, PAYLOAD_KG, case1_plant, fixed_values

    plant_fmu = plant_path(fmu_dir, "elfin3", True)
    preset = {k: v for k, v in drive_preset(plant_fmu, "real").items() if not any(k.startswith(d) for d in drop)}
    values = fixed_values("adrc")
    values["loop_delay"] = float(preset.get("measurement_latency", 0.0) if loop_delay is None else loop_delay)
    funnel = [ELFIN_FUNNEL[k] for k in ("mu0", "mu_inf", "l", "rho1", "rho2")]
    setup = prepare("adrc", plant_fmu, "elfin-case-1", executor=executor, payloads=(PAYLOAD_KG,), funnel=funnel,
                    friction=None, duration=DURATION, fmu_dir=fmu_dir, controller_values=values,
                    plant_values={**case1_plant(), **preset, **(plant or {})})
    return setup.problem


def adrc_values(problem, omega_o: float, omega_c: float, zeta: float = 1.0, b0_factor: float = 1.0) -> dict:
    """The flat ADRC set of a point: kp = omega_c^2, kv = 2 zeta omega_c, omega0 = omegaT = omega_o, b0 x factor."""
    flat = dict(problem.base)
    for i in range(1, problem.loop.n_joints + 1):
        flat.update({f"kp[{i}]": omega_c * omega_c, f"kv[{i}]": 2.0 * zeta * omega_c, f"omegaT[{i}]": omega_o,
                     f"omega0[{i}]": omega_o, f"b0[{i}]": problem.b0[i - 1] * b0_factor})
    return flat


def _summary(ev) -> dict:
    """One evaluation as plain data: per scenario admissible, objective (rad), worst chatter ratio, saturated share."""
    runs = []
    for r in ev.runs:
        runs.append({"label": r.label, "admissible": r.ok, "objective_rad": _num(r.objective),
                     "chatter_ratio": max((j["chatter_ratio"] for j in r.joints), default=None),
                     "saturated": max((j["fraction_saturated"] for j in r.joints), default=None)})
    return {"admissible": ev.admissible, "objective_rad": _num(ev.objective), "error": ev.error, "runs": runs}


def _num(v):
    return None if v is None or not math.isfinite(v) else float(v)


def _cell(s: dict) -> str:
    """A table cell: the nominal objective (mrad), '*' when all four scenarios hold, else the first failing one."""
    if s["objective_rad"] is None:
        return "invalid"
    failing = next((r for r in s["runs"] if not r["admissible"]), None)
    mark = "*" if failing is None else ""
    if failing is not None:
        why = "sat" if (failing["saturated"] or 0) > 0 else ("chatter" if (failing["chatter_ratio"] or 0) > 1 else "")
        mark = f" ({failing['label']}: {why})" if why else f" ({failing['label']})"
    return f"{s['objective_rad'] * 1e3:.3g}{mark}"


def _evaluate(executor, problem, flats) -> list:
    from ...tuning.objective import evaluate_flat

    return [_summary(ev) for ev in executor.map(evaluate_flat, [(problem, f, True) for f in flats])]


# ------------------------------------------------------------------------------------------ sections
def _bandwidth(ex, problem, say) -> dict:
    grid = [(wo, wc) for wo in OMEGA_O for wc in OMEGA_C]
    res = _evaluate(ex, problem, [adrc_values(problem, wo, wc) for wo, wc in grid])
    say("observer-bandwidth scan (zeta = 1, b0 = 1/M_ii): nominal RMS error (mrad), * = admissible in all four "
        "scenarios, else the first that fails")
    say("| omega_o (rad/s) | " + " | ".join(f"omega_c = {wc:g}" for wc in OMEGA_C) + " |")
    say("|---" * (1 + len(OMEGA_C)) + "|")
    for k, wo in enumerate(OMEGA_O):
        say(f"| {wo:g} | " + " | ".join(_cell(res[k * len(OMEGA_C) + j]) for j in range(len(OMEGA_C))) + " |")
    return {"omega_o": list(OMEGA_O), "omega_c": list(OMEGA_C),
            "points": [{"omega_o": wo, "omega_c": wc, **r} for (wo, wc), r in zip(grid, res)]}


def _b0(ex, problem, say) -> dict:
    grid = [(f, wo, wc) for f in B0_FACTORS for wo, wc in B0_PAIRS]
    res = _evaluate(ex, problem, [adrc_values(problem, wo, wc, b0_factor=f) for f, wo, wc in grid])
    say("b0 scan (zeta = 1; 4.83 = M_22 / J_motor: b0 of the motor-side inertia alone): nominal RMS error (mrad)")
    say("| b0 x | " + " | ".join(f"omega_o {wo:g}, omega_c {wc:g}" for wo, wc in B0_PAIRS) + " |")
    say("|---" * (1 + len(B0_PAIRS)) + "|")
    for k, f in enumerate(B0_FACTORS):
        say(f"| {f:g} | " + " | ".join(_cell(res[k * len(B0_PAIRS) + j]) for j in range(len(B0_PAIRS))) + " |")
    return {"factors": list(B0_FACTORS), "pairs": [list(p) for p in B0_PAIRS],
            "points": [{"b0_factor": f, "omega_o": wo, "omega_c": wc, **r} for (f, wo, wc), r in zip(grid, res)]}


def _ablation(ex, fmu_dir, say, plant=None) -> dict:
    out = {}
    say(f"ablation (omega_c = {ABLATION_OMEGA_C:g}, zeta = 1): the fastest omega_o of {list(ABLATION_OMEGA_O)} that "
        "holds in all four scenarios, and the best admissible nominal RMS error on that grid")
    say("| plant | fastest admissible omega_o (rad/s) | best RMS error (mrad) at omega_o |")
    say("|---|---|---|")
    for name, (drop, delay) in ABLATIONS.items():
        problem = adrc_problem(fmu_dir, ex, drop, delay, plant)
        res = _evaluate(ex, problem, [adrc_values(problem, wo, ABLATION_OMEGA_C) for wo in ABLATION_OMEGA_O])
        ok = [(wo, r) for wo, r in zip(ABLATION_OMEGA_O, res) if r["admissible"]]
        fastest = max((wo for wo, _ in ok), default=None)
        best = min(ok, key=lambda p: p[1]["objective_rad"], default=None)
        out[name] = {"removed": list(drop), "loop_delay": delay, "fastest_admissible_omega_o": fastest,
                     "best": None if best is None else {"omega_o": best[0], "objective_rad": best[1]["objective_rad"]},
                     "points": [{"omega_o": wo, **r} for wo, r in zip(ABLATION_OMEGA_O, res)]}
        say(f"| {name} | {fastest if fastest is not None else 'none'} | "
            + (f"{best[1]['objective_rad'] * 1e3:.3g} at {best[0]:g}" if best else "-") + " |")
    return out


def _mode(problem, say) -> dict:
    import numpy as np

    from ...references.text import make_reference
    from ...tuning.executor import run_loop

    wo, wc = MODE_SET
    ref = make_reference("elfin-case-1", problem.loop.n_joints, problem.loop.plant_fmu)
    run = run_loop(problem.loop, ref, adrc_values(problem, wo, wc), dict(problem.plant_values), 1.0)
    peaks = []
    for j in range(3):
        x = run.tau[:, j] - run.tau[:, j].mean()
        spectrum = np.abs(np.fft.rfft(x * np.hanning(len(x))))
        freq = np.fft.rfftfreq(len(x), problem.loop.step_size)
        peaks.append(float(freq[5 + int(np.argmax(spectrum[5:]))]))
    say(f"mode: omega_o = {wo:g}, omega_c = {wc:g} rad/s (unstable): the torque of joints 1-3 oscillates at "
        + ", ".join(f"{f:.0f}" for f in peaks) + " Hz: the arm's two-mass mode (each joint's alone, with the rest "
        "rigid: 79-91 Hz on joints 1-3 at the start pose, plant_models.drive_presets)")
    return {"omega_o": wo, "omega_c": wc, "peak_hz": peaks}


class _MeasurementFilter:
    """A per-joint filter of the measured q (the Python block between the plant and the controller)."""

    def __init__(self, n, spec, ts):
        self.n, self.y0 = n, None
        if spec[0] == "lowpass":
            a = ts / (spec[1] + ts)
            self.b, self.a = (a, 0.0, 0.0), (1.0, a - 1.0, 0.0)
        else:
            th = 2.0 * math.pi * spec[1] * ts
            r = spec[2]
            b, a = (1.0, -2.0 * math.cos(th), 1.0), (1.0, -2.0 * r * math.cos(th), r * r)
            g = sum(a) / sum(b)                                  # unit gain at zero frequency
            self.b, self.a = tuple(g * v for v in b), a
        self.w = [[0.0, 0.0] for _ in range(n)]

    def __call__(self, t, q):
        if self.y0 is None:
            self.y0 = list(q)                                    # filter the deviation: no start-up transient
        out = []
        for i in range(self.n):
            w1, w2 = self.w[i]
            w0 = (q[i] - self.y0[i]) - self.a[1] * w1 - self.a[2] * w2
            out.append(self.y0[i] + self.b[0] * w0 + self.b[1] * w1 + self.b[2] * w2)
            self.w[i] = [w0, w1]
        return out


def _filtered_run(problem, flat, plant_values, spec, reference):
    """One run of ``problem``'s loop with the controller's q filtered by ``spec`` (None: unfiltered)."""
    import numpy as np

    from ...fmi.master import Cosimulation
    from ...tuning.executor import LoopRun

    n, h = problem.loop.n_joints, problem.loop.step_size
    sim = Cosimulation(h)
    try:
        if spec is not None:
            sim.add_block("filter", _MeasurementFilter(n, spec, h), [f"q_in[{i}]" for i in range(1, n + 1)],
                          [f"q_f[{i}]" for i in range(1, n + 1)])
        sim.add_fmu("controller", problem.loop.controller_fmu, parameters=flat)
        sim.add_fmu("plant", problem.loop.plant_fmu, parameters=plant_values)
        for i in range(1, n + 1):
            if spec is not None:
                sim.connect(f"plant.q[{i}]", f"filter.q_in[{i}]")
                sim.connect(f"filter.q_f[{i}]", f"controller.q[{i}]")
            else:
                sim.connect(f"plant.q[{i}]", f"controller.q[{i}]")
            sim.connect(f"controller.tau[{i}]", f"plant.tau[{i}]")
        sim.set_reference(reference, "controller")
        sim.record([f"plant.q[{i}]" for i in range(1, n + 1)] + [f"controller.tau[{i}]" for i in range(1, n + 1)])
        sim.initialize()
        data = sim.run(problem.duration)
    finally:
        sim.close()
    cols = lambda base, fmu: np.column_stack([data[f"{fmu}.{base}[{i}]"] for i in range(1, n + 1)])  # noqa: E731
    return LoopRun(np.asarray(data["time"], dtype=float), cols("q", "plant"), cols("q_ref", "reference"),
                   cols("tau", "controller"), problem.duration)


def _filter(problem, say) -> dict:
    from ...references.text import make_reference
    from ...tuning.objective import Evaluation, run_metrics, scale_b0

    ref = make_reference("elfin-case-1", problem.loop.n_joints, problem.loop.plant_fmu)
    c = problem.criteria
    out = []
    say("filtered measurement (the LESO's q through a filter): nominal RMS error (mrad), * = all four scenarios hold")
    say("| filter | " + " | ".join(f"omega_o {wo:g}, omega_c {wc:g}" for wo, wc, _ in FILTER_SETS) + " |")
    say("|---" * (1 + len(FILTER_SETS)) + "|")
    for label, spec in FILTERS.items():
        cells = []
        for wo, wc, zeta in FILTER_SETS:
            flat = adrc_values(problem, wo, wc, zeta)
            runs = []
            for sc in problem.scenarios():
                pv = {**dict(problem.plant_values), **dict(sc.plant_values)}
                run = _filtered_run(problem, scale_b0("adrc", flat, sc.b0_factor), pv, spec, ref)
                runs.append(run_metrics(run, problem.funnel, problem.torque_limit, problem.moving,
                                        problem.settling_time, c.chatter_bound, c.require_funnel, sc.label))
            s = _summary(Evaluation(0.0, all(r.ok for r in runs), runs))
            cells.append(_cell(s))
            out.append({"filter": label, "spec": spec, "omega_o": wo, "omega_c": wc, "zeta": zeta, **s})
        say(f"| {label} | " + " | ".join(cells) + " |")
    return {"points": out}


def _tuned(ex, problem, say, plant=None) -> dict:
    from ...tuning.objective import follow_observer_ramp
    from .gains import find_gains_file, tuned_values

    path = find_gains_file("real", plant)
    if path is None:
        say("tuned: no gains file tuned for the real drive with these plant values")
        return {}
    stored = {**dict(problem.base), **tuned_values("adrc", "real", path)}
    res = _evaluate(ex, problem, [follow_observer_ramp(dict(stored))])[0]
    wc = math.sqrt(stored["kp[2]"])
    say(f"stored real-drive ADRC ({path.name}): omega_o = {stored['omegaT[2]']:.4g}, omega_c = {wc:.4g}, zeta = "
        f"{stored['kv[2]'] / (2 * wc):.3g}: {_cell(res)}")
    return {"stored": {"gains_file": path.name, "omega_o": stored["omegaT[2]"], "omega_c": wc, **res}}


class _LateReference:
    """A reference ``delay`` seconds late (held at its start before that)."""

    def __init__(self, ref, delay):
        self.ref, self.delay, self.n_joints = ref, float(delay), ref.n_joints

    def evaluate(self, t):
        return self.ref.evaluate(max(float(t) - self.delay, 0.0))


def _latency(fmu_dir, say, plant=None) -> dict:
    import numpy as np

    from .cases import elfin_case
    from .gains import elfin_controller_params
    from .scoring import score_case
    from .study import cosimulate_elfin_case

    from .gains import find_gains_file

    path = find_gains_file("real", plant)
    if path is None:
        say("latency: no gains file tuned for the real drive with these plant values")
        return {}
    params = elfin_controller_params(drive="real", path=path)
    out = {}
    say("latency: the link's lead over the reference (ms, joints 1-3), and Me / Ae (mm) as run | reference one "
        "sample late")
    say("| case | controller | lead (ms) | Me / Ae as run | Me / Ae, reference 1 sample late |")
    say("|---|---|---|---|---|")
    for n in (3, 4):
        case = elfin_case(n)
        late_case = _late_case(case)
        for kind in ("ppc_vgfeso", "adrc", "pid"):
            row = {}
            for label, c in (("as_run", case), ("late", late_case)):
                res = cosimulate_elfin_case(c, kind, params[kind], fmu_dir, native=True, drive="real",
                                            plant_values=plant)
                sc = score_case({kind: res}, case)["controllers"][kind]
                row[label] = {"Me_mm": sc["Me_mm"], "Ae_mm": sc["Ae_mm"]}
                if label == "as_run":
                    d = res.data
                    after = d["time"] >= 1.0
                    leads = []
                    for j in (1, 2, 3):
                        dq = d[f"dq_ref[{j}]"][after]
                        a = np.column_stack([dq, np.ones_like(dq)])
                        err = (d[f"q_link[{j}]"] - d[f"q_ref[{j}]"])[after]
                        leads.append(float(np.linalg.lstsq(a, err, rcond=None)[0][0]) * 1e3)
                    row["lead_ms"] = leads
            out[f"case{n}_{kind}"] = row
            say(f"| {n} | {kind} | " + ", ".join(f"{v:+.2f}" for v in row["lead_ms"]) + " | "
                f"{row['as_run']['Me_mm']:.3g} / {row['as_run']['Ae_mm']:.3g} | "
                f"{row['late']['Me_mm']:.3g} / {row['late']['Ae_mm']:.3g} |")
    return out


def _late_case(case):
    """``case`` whose controllers are fed the reference one sample late."""
    import dataclasses

    from .cases import ElfinCase

    class LateCase(ElfinCase):
        def controller_reference(self):
            return _LateReference(super().controller_reference(), self.sample_period)

    return LateCase(**{f.name: getattr(case, f.name) for f in dataclasses.fields(case)})


# ------------------------------------------------------------------------------------------ driver
def scan(fmu_dir, sections=SECTIONS, workers: int = 1, log=print, plant: dict | None = None) -> dict:
    """Run ``sections`` of the scan (module docstring) with the plant values ``plant`` on top of the real preset;
    returns their figures (and wall times, s)."""
    from ...fmi.build import ensure_fmus
    from ...tuning import Executor

    fmu_dir = Path(fmu_dir)
    ensure_fmus(fmu_dir, kinds=("adrc",), joints=(6,), plants=("elfin3",), native=True)
    plant = {str(k): float(v) for k, v in dict(plant or {}).items()}
    out = {"plant": plant, "wall_time_s": {}}
    with Executor(workers=workers) as ex:
        problem = adrc_problem(fmu_dir, ex, plant=plant)
        for name in sections:
            t0 = time.perf_counter()
            if name == "bandwidth":
                out[name] = _bandwidth(ex, problem, log)
            elif name == "b0":
                out[name] = _b0(ex, problem, log)
            elif name == "ablation":
                out[name] = _ablation(ex, fmu_dir, log, plant)
            elif name == "mode":
                out[name] = _mode(problem, log)
            elif name == "filter":
                out[name] = _filter(problem, log)
            elif name == "tuned":
                out[name] = _tuned(ex, problem, log, plant)
            elif name == "latency":
                out[name] = _latency(fmu_dir, log, plant)
            else:
                raise ValueError(f"unknown section {name!r}: choose from {', '.join(SECTIONS)}")
            out["wall_time_s"][name] = round(time.perf_counter() - t0, 1)
            log(f"({name}: {out['wall_time_s'][name]:.0f} s)\n")
    return out


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m pcvg_fmu.studies.elfin.adrc_scan",
                                description=__doc__.split("\n\n")[0])
    p.add_argument("--fmu-dir", default="dist/fmus")
    p.add_argument("--workers", type=int, default=1, help="processes (default 1)")
    p.add_argument("--sections", default=",".join(SECTIONS), help=f"comma-separated, of {', '.join(SECTIONS)}")
    p.add_argument("--set", action="append", metavar="plant.NAME=VALUE",
                   help="a plant value on top of the real preset in every section, e.g. plant.encoder_side=0")
    p.add_argument("--out", help="JSON file for every figure")
    a = p.parse_args(argv)
    from ...fmi.start_values import set_values
    from ...io import InputError

    try:
        plant = set_values(a.set, {"plant": {}})["plant"]
    except InputError as exc:
        p.error(str(exc))
    sections = tuple(s.strip() for s in a.sections.split(",") if s.strip())
    bad = [s for s in sections if s not in SECTIONS]
    if bad:
        p.error(f"--sections: unknown {', '.join(bad)}; choose from {', '.join(SECTIONS)}")
    t0 = time.perf_counter()
    out = scan(a.fmu_dir, sections, a.workers, log=lambda m: print(m, flush=True), plant=plant)
    out["wall_time_s"]["total"] = round(time.perf_counter() - t0, 1)
    print(f"total {out['wall_time_s']['total']:.0f} s")
    if a.out:
        from ...io import write_json

        write_json(out, a.out)
        print(f"wrote {a.out}")
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
