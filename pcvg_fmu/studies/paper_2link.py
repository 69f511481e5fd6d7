"""`pcvg reproduce paper-2link`: the paper's Section 4 study, run, scored, plotted, written."""
from __future__ import annotations

from pathlib import Path

from ..core.controllers import make_controller
from ..analysis.metrics import Funnel, joint_metrics, metrics_table
from .scenarios import CONTROLLER_ORDER, PaperTwoLinkCase
from ..io import atomic_open, write_json
from ..simulation import run_closed_loop, with_lumped_uncertainty, with_replayed_observer, write_csv

__all__ = ["run_paper_2link", "score", "write_outputs", "write_study_report", "reproduce_paper_2link"]


def run_paper_2link(case: PaperTwoLinkCase | None = None, controllers=CONTROLLER_ORDER, progress=None,
                    engine: str = "python", fmu_dir=None) -> dict:
    """Run the paper's two-link case for each controller; returns name -> ClosedLoopResult.

    ``engine="python"``: the pure-Python closed loop; ``engine="fmu"``: the
    controller and plant FMUs co-simulated by fmpy (built into ``fmu_dir`` if
    missing); ``engine="native"``: the same through their native (C) twins.  Either way the true lumped uncertainty ``f`` (3) is added from
    the recorded state (with the PPC-VGFESO's b0 and nominal friction, for
    every controller alike) and, on the PPC-VGFESO run, a constant-gain LESO
    is replayed on the same measured q and applied torque.
    """
    case = case or PaperTwoLinkCase()
    params = case.controller_params()
    ppc = params["ppc_vgfeso"]
    results = {}
    for name in controllers:
        label = f"{case.name} {name} ({engine})"
        if engine == "python":
            res = run_closed_loop(make_controller(name, params[name]), case.make_plant(), case.reference(),
                                  case.duration, progress=progress, label=label)
        elif engine in ("fmu", "native"):
            from ..fmi.loops import cosimulate_case

            res = cosimulate_case(case, name, fmu_dir=fmu_dir, progress=progress, label=label,
                                  native=engine == "native")
        else:
            raise ValueError(f"engine = {engine!r}: must be 'python', 'fmu' or 'native'")
        res = with_lumped_uncertainty(res, ppc.b0, ppc.friction)
        if name == "ppc_vgfeso":
            res = with_replayed_observer(res, "leso", case.comparison_leso())
        results[name] = res
    return results


def score(results: dict, case: PaperTwoLinkCase, scenario: str | None = None) -> dict:
    """metrics.json content for ``results`` (name -> ClosedLoopResult)."""
    params = case.controller_params()
    funnel = Funnel.from_params(case.funnel_params())
    out = {"scenario": scenario or case.name, "controllers": {}}
    for name, res in results.items():
        t = res.data["time"]
        e = res.column("q") - res.column("q_ref")
        x3 = res.column("x3_hat") if "x3_hat[1]" in res.names() else None
        out["controllers"][name] = {"joints": joint_metrics(t, e, res.column("tau"),
                                                             params[name].torque_limit, funnel, x3)}
    ppc = results.get("ppc_vgfeso")
    if ppc is not None and "leso_x3_hat[1]" in ppc.names():
        import numpy as np

        t = ppc.data["time"]
        w = t <= 0.5 + 1e-9
        out["observer_comparison"] = {
            "note": "x3_hat peaks over 0-0.5 s on the PPC-VGFESO run's data: VGFESO vs a constant-gain LESO (omega = omegaT, no friction model)",
            "vgfeso_peak_abs_x3_hat_0_0.5": [float(v) for v in np.max(np.abs(ppc.column("x3_hat")[w]), axis=0)],
            "leso_peak_abs_x3_hat_0_0.5": [float(v) for v in np.max(np.abs(ppc.column("leso_x3_hat")[w]), axis=0)],
            "vgfeso_rms_estimation_error_1_10": [float(v) for v in np.sqrt(np.mean(
                (ppc.column("f") - ppc.column("x3_hat"))[t >= 1.0] ** 2, axis=0))],
            "leso_rms_estimation_error_1_10": [float(v) for v in np.sqrt(np.mean(
                (ppc.column("f") - ppc.column("leso_x3_hat"))[t >= 1.0] ** 2, axis=0))],
        }
    return out


def write_outputs(results: dict, metrics: dict, case: PaperTwoLinkCase, out_dir) -> list[Path]:
    """metrics.json, one CSV per controller (with bounds), Figures 2-4 as PNG. Returns the paths."""
    from numpy.lib import recfunctions as rfn

    from ..plots import plot_errors_in_funnel, plot_observer_errors, plot_torques

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    funnel = Funnel.from_params(case.funnel_params())
    written = []
    for name, res in results.items():
        t = res.data["time"]
        lower, upper = funnel.bounds(t)
        n = res.n_joints
        e = res.column("q") - res.column("q_ref")
        extra_names, extra_cols = [], []
        for base, arr in (("e", e), ("bound_lower", lower), ("bound_upper", upper)):
            for j in range(n):
                if f"{base}[{j + 1}]" not in res.names():
                    extra_names.append(f"{base}[{j + 1}]")
                    extra_cols.append(arr[:, j])
        data = rfn.append_fields(res.data, extra_names, extra_cols, usemask=False) if extra_names else res.data
        path = out / f"timeseries_{name}.csv"
        write_csv(data, path)
        written.append(path)
    path = out / "metrics.json"
    write_json(metrics, path)
    written.append(path)
    figs = [(out / "fig2_errors_in_funnel.png", lambda p: plot_errors_in_funnel(results, funnel, p))]
    if "ppc_vgfeso" in results and "leso_x3_hat[1]" in results["ppc_vgfeso"].names():
        figs.append((out / "fig3_observer_errors.png", lambda p: plot_observer_errors(results["ppc_vgfeso"], p)))
    figs.append((out / "fig4_torques.png",
                 lambda p: plot_torques(results, case.controller_params()["ppc_vgfeso"].torque_limit, p)))
    for path, draw in figs:
        draw(path)
        written.append(path)
    table = metrics_table(metrics)
    with atomic_open(out / "table.txt") as fh:
        fh.write(table + "\n")
    written.append(out / "table.txt")
    return written


def reproduce_paper_2link(out_dir="results/paper-2link", progress=None, case: PaperTwoLinkCase | None = None,
                          engine: str = "python", fmu_dir=None, scenario: str | None = None):
    """Run, score and write the Section 4 study (``report.html`` included); returns (metrics, written paths).

    The folder ``out_dir`` is written as a whole (:func:`pcvg_fmu.io.result_folder`):
    into a hidden sibling first, with a ``manifest.json`` of every file, then
    renamed into place, replacing an older result set entirely.  Whether it can
    be written is checked before the simulation (:class:`pcvg_fmu.io.InputError`).
    """
    from ..io import result_folder

    case = case or PaperTwoLinkCase()
    with result_folder(out_dir) as folder:
        results = run_paper_2link(case, progress=progress, engine=engine, fmu_dir=fmu_dir)
        metrics = score(results, case, scenario)
        metrics["engine"] = engine
        paths = write_outputs(results, metrics, case, folder.path)
        paths.append(write_study_report(folder, metrics, case, paths))
        written = folder.final(paths)
    return metrics, written


def write_study_report(folder, metrics: dict, case: PaperTwoLinkCase, paths) -> Path:
    """``report.html`` of the study into the result folder being written (so its manifest lists it)."""
    from ..analysis.margins import study_margins
    from ..analysis.theorem1 import theorem1_diagnostic
    from ..plots import CAPTIONS
    from ..report import write_report

    params = case.controller_params()
    title = f"{metrics.get('scenario') or case.name}: the paper's Section 4 two-link study ({metrics.get('engine')})"
    figures = [(p, CAPTIONS.get(Path(p).name, Path(p).stem.replace("_", " ")))
               for p in paths if Path(p).suffix == ".png"]
    return write_report(folder.path, title, metrics, figures,
                        params=params, theorem1=theorem1_diagnostic(params["ppc_vgfeso"]),
                        margins=study_margins(params),
                        command=folder.command)
