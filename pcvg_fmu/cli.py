"""`pcvg`: the command line. It parses and forwards; the work is in the library."""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

__all__ = ["main", "build_parser"]

def _progress(args):
    from .progress import ProgressBar, null_progress

    return null_progress if getattr(args, "quiet", False) else ProgressBar


def _log(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)


def _report(metrics, written) -> None:
    from .analysis.metrics import metrics_table

    print(metrics_table(metrics))
    obs = metrics.get("observer_comparison")
    if obs:
        vg = ", ".join(f"{v:.1f}" for v in obs["vgfeso_peak_abs_x3_hat_0_0.5"])
        le = ", ".join(f"{v:.1f}" for v in obs["leso_peak_abs_x3_hat_0_0.5"])
        print(f"start-up peak |x3_hat| (0-0.5 s): VGFESO [{vg}]  vs constant-gain LESO [{le}]")
    _wrote(written)


def _wrote(written) -> None:
    print(f"wrote {len(written)} files to {written[0].parent}")
    report = next((p for p in written if p.name == "report.html"), None)
    if report is not None:
        print(f"report: {report}")


def cmd_demo(args) -> int:
    from .studies.run import demo

    metrics, written = demo(args.out, args.fmu_dir, args.native, progress=_progress(args), log=_log)
    _report(metrics, written)
    return 0


def cmd_reproduce(args) -> int:
    from .fmi.start_values import set_values
    from .studies.run import reproduce

    plant_values = set_values(args.set, {"plant": {}})["plant"]
    metrics, table, written = reproduce(args.study, args.out, args.engine, args.native, args.drive, args.fmu_dir,
                                        progress=_progress(args), log=_log, plant_values=plant_values,
                                        gains=args.gains)
    if table is None:
        _report(metrics, written)
    else:
        print(table)
        _wrote(written)
    return 0


def cmd_build(args) -> int:
    from .fmi.build import build_all, read_friction_file

    from .core.controllers.registry import BUILD_ORDER
    from .io import InputError

    if args.friction:
        read_friction_file(args.friction)
    values, kinds = None, BUILD_ORDER
    if args.start_values:
        from .fmi.start_values import load_start_values

        from .io import load_json_file

        values = dict(load_start_values(args.start_values).get("controller") or {})
        if not values:
            raise InputError(f"{args.start_values}: no 'controller' section to bake into the controller FMUs")
        report = load_json_file(args.start_values).get("report")
        kind = report.get("controller") if isinstance(report, dict) else None
        if kind is not None:
            kinds = (kind,)
    try:
        built = build_all(args.out, tuple(args.joints), kinds=kinds,
                          progress=lambda k, n, name: _log(f"[{k}/{n}] {name}.fmu"), friction=args.friction,
                          friction_joint=args.friction_joint, native=False if args.python_only else None,
                          note=_log, start_values=values, all_reals=args.all_reals)
    except ValueError as exc:
        if values is None:
            raise
        raise InputError(f"{args.start_values}: {exc}") from None
    for path in built:
        print(path)
    if args.cross_check:
        from .fmi.cross_check import write_cross_check

        if args.python_only:
            raise InputError("--cross-check: the cross-check tree holds the native FMUs; drop --python-only")
        write_cross_check(args.cross_check, args.out, log=_log)
    return 0


def _start_values(args, n_joints=None) -> dict:
    """``{"controller": {...}, "plant": {...}, "reference": {...}}`` from --start-values, --friction and --set."""
    from .fmi.build import friction_start_values
    from .fmi.start_values import gather_start_values, set_values

    targets = gather_start_values(args.start_values)            # the file, then the friction, then --set
    if getattr(args, "friction", None):
        targets["controller"].update(friction_start_values(args.friction, n_joints, args.friction_joint))
    return set_values(args.set, targets)


def _print_run(data, n, out) -> None:
    from .analysis.metrics import run_summary

    print("\n".join(run_summary(data, n)))
    print(f"wrote {out}")


def _explain_step(controller_fmu, controller_values: dict, step: float, order: str) -> None:
    """Before the run: what the communication step means for the controller (:func:`pcvg_fmu.fmi.margins.step_report`)."""
    from .fmi.margins import step_report

    notes, warnings = step_report(controller_fmu, controller_values, step, order)
    for note in notes:
        print(f"pcvg: note: {note}", file=sys.stderr)
    for warn in warnings:
        print(f"pcvg: {warn}", file=sys.stderr)


def _simulate_engine(args) -> int:
    """`pcvg simulate --engine E` on an SSP (--ssp) or on FMUs with libcosim or Ecos: pcvg_fmu.fmi.engines.run."""
    from .fmi import engines
    from .fmi.joints import loop_joints
    from .fmi.loops import check_run_length, checked_fmu
    from .fmi.naming import native_twin
    from .io import InputError, check_input_file, check_writable_folder

    order = args.order or ("gauss-seidel" if args.engine == "pcvg" else "jacobi")
    if args.ssp:
        if args.controller or args.plant or args.native or args.reference:
            raise InputError("--ssp carries the loop's FMUs and its reference: give --ssp alone, or --controller "
                             "and --plant (and --reference)")
        if args.friction:
            raise InputError("--friction with --ssp: the friction file is mapped onto the joints of --controller; "
                             "give the friction values with --start-values or --set")
        source = str(check_input_file(args.ssp, "SSP archive"))
        n = None
    else:
        if args.native:
            args.controller, args.plant = native_twin(args.controller), native_twin(args.plant)
        if args.reference and not args.reference.endswith(".fmu"):
            raise InputError(f"--reference {args.reference}: --engine {args.engine} runs FMUs only: give a reference "
                             "FMU, or none (the controller's q_ref[i], dq_ref[i], ddq_ref[i] keep their start values); "
                             "'paper', CSV and expression references are Python references of --engine pcvg")
        models = {"controller": checked_fmu(args.controller), "plant": checked_fmu(args.plant)}
        if args.reference:
            models["reference"] = checked_fmu(args.reference)
        n = loop_joints(args.controller, args.plant, args.reference, models=models)
        source = {"controller": args.controller, "plant": args.plant, "reference": args.reference}
    check_run_length(args.stop_time, args.step)
    targets = _start_values(args, n)
    check_writable_folder(Path(args.out).parent)
    if isinstance(source, dict):
        _explain_step(source["controller"], targets["controller"], args.step or 1e-3, order)
    run = engines.run(args.engine, source, args.stop_time, args.step, order,
                      {k: v for k, v in targets.items() if v}, args.out, progress=_progress(args))
    _print_run(run.data, sum(1 for c in run.columns() if c.startswith("q_ref[")), args.out)
    stepping = f", stepping {run.stepping_s:.3g} s" if run.stepping_s is not None else ""
    print(f"engine {run.engine}, {run.order} order, {len(run.data)} steps of {run.step_size:g} s: "
          f"{run.wall_s:.3g} s{stepping}")
    for note in run.notes:
        print(f"note: {note}")
    return 0


def cmd_simulate(args) -> int:
    from .fmi.joints import loop_joints
    from .fmi.loops import check_run_length, checked_fmu, simulate
    from .fmi.naming import native_twin
    from .io import InputError, check_writable_folder
    from .references.text import make_reference

    if not args.ssp and not (args.controller and args.plant):
        raise InputError("give --controller and --plant, or --ssp")
    if args.ssp or args.engine != "pcvg":
        return _simulate_engine(args)
    args.stop_time = 10.0 if args.stop_time is None else args.stop_time
    args.step = 1e-3 if args.step is None else args.step
    if args.native:
        args.controller, args.plant = native_twin(args.controller), native_twin(args.plant)
    check_run_length(args.stop_time, args.step)
    ref_fmu = args.reference if args.reference and args.reference.endswith(".fmu") else None
    models = {"controller": checked_fmu(args.controller), "plant": checked_fmu(args.plant)}
    if ref_fmu:
        models["reference"] = checked_fmu(ref_fmu)
    n = loop_joints(args.controller, args.plant, ref_fmu, models=models)
    targets = _start_values(args, n)
    cvals, pvals, rvals = targets["controller"], targets["plant"], targets["reference"]
    reference = None if ref_fmu else make_reference(args.reference, n, args.controller, role="controller")
    check_writable_folder(Path(args.out).parent)
    _explain_step(args.controller, cvals, args.step, args.order or "gauss-seidel")
    result = simulate(args.controller, args.plant, reference, args.stop_time,
                      args.step, controller_values=cvals, plant_values=pvals, order=args.order or "gauss-seidel",
                      out=args.out, progress=_progress(args), reference_fmu=ref_fmu, reference_values=rvals,
                      reference_label=f"--reference {args.reference}", models=models)
    _print_run(result.data, n, args.out)
    return 0


def cmd_export_ssp(args) -> int:
    from .fmi.joints import loop_joints
    from .fmi.loops import check_run_length, checked_fmu
    from .fmi.naming import native_twin
    from .fmi.ssp import export_ssp, validate_ssp
    from .io import check_writable_folder

    if args.native:
        args.controller, args.plant = native_twin(args.controller), native_twin(args.plant)
    check_run_length(args.stop_time, args.step)
    for path in (args.controller, args.plant, args.reference):
        if path:
            checked_fmu(path)
    loop_joints(args.controller, args.plant, args.reference)
    targets = _start_values(args)
    check_writable_folder(Path(args.out).parent)
    _explain_step(args.controller, targets["controller"], args.step, "jacobi")
    out = export_ssp(args.controller, args.plant, args.out, args.reference, {k: v for k, v in targets.items() if v},
                     args.step, args.stop_time)
    problems = validate_ssp(out)
    for problem in problems:
        print(f"pcvg: invalid SSP: {problem}", file=sys.stderr)
    print(f"wrote {out}: controller {Path(args.controller).name}, plant {Path(args.plant).name}"
          + (f", reference {Path(args.reference).name}" if args.reference else
             " (no reference FMU: q_ref[i], dq_ref[i], ddq_ref[i] keep their start values)")
          + f"; {sum(len(v) for v in targets.values())} start values; "
          + ("valid against the SSP 1.0 XSDs" if not problems else f"{len(problems)} problems"))
    return 1 if problems else 0


def cmd_identify(args) -> int:
    from .identification import identify_friction
    from .io import InputError, check_input_file, check_writable_folder

    check_input_file(args.data, "data CSV")
    png = args.png or str(Path(args.out).with_suffix(".png"))
    for target in {Path(args.out).parent, Path(png).parent}:
        check_writable_folder(target)
    try:
        result = identify_friction(args.data, args.out, joint=args.joint, png=png, seed=args.seed,
                                   method=args.method)
    except UnicodeDecodeError as exc:
        raise InputError(f"{args.data}: not a text CSV (invalid UTF-8 at byte {exc.start})") from None
    except ValueError as exc:
        msg = " ".join(str(exc).split())
        raise InputError(msg if str(args.data) in msg else f"{args.data}: {msg}") from None
    g = ", ".join(f"g{k + 1}={v:.6g}" for k, v in enumerate(result.gamma))
    print(f"{g}\nRMS = {result.rms:.4g} N m, R^2 = {result.r2:.6f} over {result.n_segments} segments "
          f"({result.method}); wrote {args.out} and {png}")
    return 0


def cmd_experiment(args) -> int:
    from .fmi.loops import checked_fmu
    from .fmi.start_values import gather_start_values
    from .identification.friction_experiment import FrictionExperiment, run_friction_experiment
    from .io import InputError, check_writable_folder

    checked_fmu(args.plant)
    values = gather_start_values(args.start_values, args.set, default="plant")["plant"]
    check_writable_folder(Path(args.out).parent)
    try:
        exp = FrictionExperiment(velocities=tuple(args.velocities), hold=args.hold, min_span=args.min_span)
    except ValueError as exc:
        raise InputError(f"--velocities/--hold/--min-span: {exc}") from None
    log = run_friction_experiment(args.plant, args.joint, exp, args.out, plant_values=values, progress=_progress(args))
    print(f"{len(exp.velocities)} speeds x 2 directions, {log['t'][-1]:.1f} s of runs on joint {args.joint}; "
          f"wrote {args.out}\nnext: pcvg identify-friction {args.out} --out params.json")
    return 0


def cmd_identify_inertia(args) -> int:
    from .fmi.joints import check_joints, count_part, fmu_part
    from .fmi.loops import check_positive, checked_fmu
    from .identification.inertia_experiment import identify_inertia, inertia_report
    from .io import InputError, check_writable_folder, parse_numbers, write_json

    checked_fmu(args.plant)
    check_writable_folder(Path(args.out).parent)
    pose = parse_numbers("--pose", args.pose, "joint angles (rad)") if args.pose else None
    pulse = parse_numbers("--pulse", args.pulse, "amplitudes (N m)") if args.pulse else None
    check_joints(fmu_part(args.plant, "plant"),
                 count_part(len(pose), "pose", "--pose", f"{len(pose)} angles") if pose else None,
                 count_part(len(pulse), "pulse", "--pulse", f"{len(pulse)} amplitudes")
                 if pulse and len(pulse) > 1 else None)
    check_positive("--duration", args.duration)
    try:
        est = identify_inertia(args.plant, pose, pulse if pulse is None or len(pulse) > 1 else pulse[0],
                               duration=args.duration)
    except InputError:
        raise                                       # names the plant already
    except ValueError as exc:
        raise InputError(f"{args.plant}: {exc}") from None
    data, lines = inertia_report(est, args.plant)
    write_json(data, args.out)
    print("\n".join(lines))
    print(f"wrote {args.out} (its 'controller' section is a --start-values section for pcvg simulate)")
    return 0


def cmd_theorem1(args) -> int:
    from .analysis.theorem1 import theorem1_diagnostic
    from .core.params import paper_ppc_params

    d = theorem1_diagnostic(paper_ppc_params())
    print(f"||P|| = {d['P_norm']:.4f}  ({d['note']})")
    for j, (c, b, w, ok) in enumerate(zip(d["c"], d["bound"], d["omegaT"], d["satisfied"])):
        print(f"joint {j + 1}: c = {c:.1f}, 4 c ||P|| = {b:.1f}, omegaT = {w:.1f}: {'met' if ok else 'not met'}")
    return 0


def cmd_margin(args) -> int:
    from .analysis.margins import format_margins, parallel_master_warning
    from .core.controllers.registry import get_kind
    from .fmi.joints import check_joints, count_part, fmu_part, values_part
    from .fmi.loops import checked_fmu
    from .fmi.margins import controller_values, kind_of_fmu, margins_of
    from .fmi.start_values import load_start_values, set_values
    from .io import InputError, parse_numbers, write_json

    fmu = None
    if args.controller.endswith(".fmu"):
        fmu = args.controller
        checked_fmu(fmu)
        found = kind_of_fmu(fmu)
        if found is None:
            raise InputError(f"--controller {fmu}: not one of our controller FMUs (Pcvg<Kind><n>[_fmi2].fmu); give a "
                             "kind and --start-values instead")
        kind, n = found
    else:
        kind, n = get_kind(args.controller).key, args.joints
        if n < 1:
            raise InputError(f"--joints {n}: must be >= 1")
    values = {}
    if args.start_values:
        values.update(load_start_values(args.start_values).get("controller", {}))
    set_values(args.set, {"controller": values}, default="controller")
    plant_b0 = parse_numbers("--plant-b0", args.plant_b0) if args.plant_b0 else None
    check_joints(fmu_part(fmu, "controller") if fmu else count_part(n, "controller", kind, f"--joints {n}"),
                 count_part(len(plant_b0), "plant", "--plant-b0", f"{len(plant_b0)} values") if plant_b0 else None,
                 within=(values_part(values, "controller", args.start_values or "--set"),))
    if fmu is None:
        from .fmi.build import default_start_values

        values = {**default_start_values(kind, n), **values}
    flat = controller_values(kind, n, fmu, values)
    params, rows = margins_of(kind, n, flat, plant_b0, args.velocity)
    step = args.step or params.sample_period
    print(format_margins(rows, params.sample_period, f"{get_kind(kind).title}, {n} joints, loop_delay = "
                                                     f"{int(getattr(params, 'loop_delay', 0))}: stability margins"))
    warn = parallel_master_warning(rows, step, int(getattr(params, "loop_delay", 0)), params.sample_period)
    print(warn or f"a parallel (Jacobi) master's one-step delay ({step * 1e3:g} ms) is within the delay margin")
    out = {"controller": kind, "joints": n, "margins": [r.to_dict() for r in rows], "parallel_master": warn}
    if args.check:
        print("\ndelay at which the paper's two-link case first leaves its funnel after the settling time "
              "(pure-Python loop, 4 s, payload step at 3 s), against the predicted delay margin:")
        print(f"{'gain set':<26}{'predicted':>11}{'small-signal':>14}{'simulated':>11}{'ratio':>7}")
        from .studies.margin_check import check_against_simulation, paper_gain_sets

        table = check_against_simulation(paper_gain_sets())
        for r in table:
            print(f"{r['gain_set']:<26}{r['predicted_ms']:>8.3f} ms{r['small_signal_ms']:>11.3f} ms"
                  f"{r['simulated_ms']:>8.3f} ms{r['ratio']:>7.2f}")
        out["check"] = table
    if args.out:
        write_json(out, args.out)
        print(f"wrote {args.out}")
    return 0


def cmd_plant(args) -> int:
    from plant_models.arms.make import make_plant_fmus, parse_joint_list, parse_tool_point

    for path in make_plant_fmus(args.urdf, args.out, base=args.base, tip=args.tip, joints=parse_joint_list(args.joints),
                                tool_point=parse_tool_point(args.tool_point), name=args.name,
                                progress=lambda k, n, name: _log(f"[{k}/{n}] {name}.fmu")):
        print(path)
    return 0


def cmd_bench(args) -> int:
    from .benchmarks import run

    return run(fmu=args.fmu, fmu_dir=args.fmu_dir, cycles=args.cycles, native=args.native, plant=args.plant,
               sweep=args.sweep)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="pcvg", description="PPC-VGFESO robot-arm control as FMI co-simulation FMUs")
    parser.add_argument("--version", action="version", version=f"pcvg-fmu {_version()}")
    sub = parser.add_subparsers(dest="command", required=True)
    fmu_dir = dict(default="dist/fmus", help="folder of the FMUs (built there if missing; default dist/fmus)")
    native = dict(action="store_true", help="use the native (C, FMI 2) twins of the FMUs, *_fmi2.fmu (needs a C "
                                            "compiler to build them)")

    p = sub.add_parser("demo", help="the main job: builds the FMUs if missing and co-simulates the paper's two-link "
                                    "case for the three controllers; metrics table and figures in results/demo")
    p.add_argument("--out", default="results/demo", help="output folder (default results/demo)")
    p.add_argument("--fmu-dir", **fmu_dir)
    p.add_argument("--native", **native)
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_demo)

    p = sub.add_parser("reproduce", help="reproduce a study of the paper")
    p.add_argument("study", choices=["paper-2link", "elfin-joint", "elfin-cartesian", "saturation", "elfin-friction"],
                   help="paper-2link: Section 4; elfin-joint: Cases 1-2; elfin-cartesian: Cases 3-5 (Table 4); "
                        "saturation: PPC-VGFESO against PPC-VGFESO-AS under torque limits (beyond the paper); "
                        "elfin-friction: Section 5.2 on the Elfin3 FMU against the plant's own friction (--drive "
                        "real: also under its real-drive preset)")
    p.add_argument("--engine", choices=["python", "fmu"],
                   help="pure-Python closed loop or the FMUs co-simulated by fmpy (default: python for paper-2link "
                        "and saturation, fmu for the Elfin3 studies); --native: the FMUs' native twins")
    p.add_argument("--native", **native)
    p.add_argument("--drive", choices=["ideal", "real"], default="ideal",
                   help="Elfin3 studies: real = also run with the plant FMU's real-drive preset (encoder noise and "
                        "latency, torque ripple, joint elasticity, Stribeck friction with memory) and the gains tuned "
                        "under it; Table 4 shows both beside the paper's")
    p.add_argument("--set", action="append", metavar="plant.NAME=VALUE",
                   help="Elfin3 studies: also run the cases with this plant value on top of the --drive preset (e.g. "
                        "link-side encoders: plant.encoder_side=0 and plant.encoder_noise[1]=3.5e-6 ... [6]), with the "
                        "gains tuned for that plant (retune --set ...; or --gains); Table 4 gets their rows too")
    p.add_argument("--gains", help="with --set: the gains file tuned for that plant (python -m "
                                   "pcvg_fmu.studies.elfin.retune --set ... --out FILE)")
    p.add_argument("--out", help="output folder (default results/<study>)")
    p.add_argument("--fmu-dir", **fmu_dir)
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_reproduce)

    p = sub.add_parser("build", help="build every FMU (controllers for each joint count, plants)")
    p.add_argument("--joints", type=int, nargs="+", default=[2, 6], help="joint counts of the controller FMUs")
    p.add_argument("--out", default="dist/fmus", help="output folder (default dist/fmus)")
    p.add_argument("--friction", help="friction parameters JSON (pcvg identify-friction) baked into the PPC-VGFESO "
                                      "FMUs as start values")
    p.add_argument("--friction-joint", type=int, help="joint of a one-joint friction file")
    p.add_argument("--python-only", action="store_true", help="only the pythonfmu FMUs, not their native (C) twins")
    p.add_argument("--start-values", help="JSON with a 'controller' section (pcvg tune's tuned.json) baked into the "
                                          "controller FMUs that have those parameters")
    p.add_argument("--all-reals", action="store_true", help="also the native FMI 2 controllers with every variable a "
                                                           "Real (<id>_fmi2_reals.fmu: Booleans as 0.0/1.0, for ROS 2 "
                                                           "fmi_adapter)")
    p.add_argument("--cross-check", metavar="DIR", help="also write the FMI Cross-Check tree of the native FMUs "
                                                        "(fmus/<fmi>/cs/linux64/pcvg-fmu/<version>/<Model>/) under DIR")
    p.set_defaults(func=cmd_build)

    p = sub.add_parser("simulate", help="co-simulate any controller FMU with any plant FMU, in our master, libcosim "
                                        "or Ecos")
    p.add_argument("--controller", help="controller FMU (inputs q, q_ref, dq_ref, ddq_ref; outputs tau)")
    p.add_argument("--plant", help="plant FMU (input tau; outputs q)")
    p.add_argument("--ssp", help="the loop as an SSP archive (pcvg export-ssp) instead of --controller, --plant and "
                                 "--reference; --start-values and --set apply over its start values")
    p.add_argument("--engine", choices=["pcvg", "libcosim", "ecos"], default="pcvg",
                   help="pcvg: our master (default); libcosim (libcosimpy) or Ecos (ecospy), each in its own process, "
                        "Jacobi order only (pip install -e \".[engines]\")")
    p.add_argument("--reference", help="'paper' (default), a CSV with time,q_ref[1],..., expressions of t "
                                       "separated by ';' (one for all joints or one per joint), or a reference FMU "
                                       "(outputs q_ref[i], dq_ref[i], ddq_ref[i]; --set reference.NAME=VALUE); with "
                                       "--engine libcosim or ecos a reference FMU or none (q_ref etc. keep their "
                                       "start values)")
    p.add_argument("--stop-time", type=float, default=None, help="default 10 s (the SSP's stop time with --ssp)")
    p.add_argument("--step", type=float, default=None,
                   help="communication step (s; default 0.001, the SSP's step with --ssp)")
    p.add_argument("--order", choices=["gauss-seidel", "jacobi"], default=None,
                   help="default gauss-seidel with --engine pcvg, jacobi (their only order) with libcosim and ecos")
    p.add_argument("--start-values", help='JSON {"controller": {name: value}, "plant": {name: value}}')
    p.add_argument("--set", action="append", metavar="FMU.NAME=VALUE", help="one start value, e.g. controller.k2[1]=30")
    p.add_argument("--friction", "--params", dest="friction",
                   help="friction parameters JSON (from pcvg identify-friction) for the controller (--params: its old "
                        "name)")
    p.add_argument("--friction-joint", type=int, help="joint of a one-joint friction file")
    p.add_argument("--out", default="results/simulate.csv", help="result CSV (default results/simulate.csv)")
    p.add_argument("--native", action="store_true", help="use the native twins (NAME_fmi2.fmu beside each given FMU)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_simulate)

    p = sub.add_parser("export-ssp", help="the controller + plant (+ reference FMU) loop as an SSP 1.0 archive: "
                                          "SystemStructure.ssd, the FMUs, the start values as .ssv")
    p.add_argument("--controller", required=True, help="controller FMU (inputs q, q_ref, dq_ref, ddq_ref; outputs tau)")
    p.add_argument("--plant", required=True, help="plant FMU (input tau; outputs q)")
    p.add_argument("--reference", help="reference FMU (outputs q_ref[i], dq_ref[i], ddq_ref[i]); without it the "
                                       "controller's reference inputs keep their start values (a constant set point)")
    p.add_argument("--start-values", help='JSON {"controller": {name: value}, "plant": {...}, "reference": {...}}')
    p.add_argument("--set", action="append", metavar="FMU.NAME=VALUE", help="one start value, e.g. plant.q0[1]=0.5")
    p.add_argument("--stop-time", type=float, default=10.0, help="DefaultExperiment stop time (default 10 s)")
    p.add_argument("--step", type=float, default=1e-3, help="communication step (s; default 0.001)")
    p.add_argument("--native", action="store_true", help="pack the native twins (NAME_fmi2.fmu beside the given "
                                                         "controller and plant FMUs)")
    p.add_argument("--out", required=True, help="the archive to write, e.g. loop.ssp")
    p.set_defaults(func=cmd_export_ssp)

    p = sub.add_parser("identify-friction", help="fit the friction model (10) to constant-velocity runs")
    p.add_argument("data", help="CSV with t, q, tau (or q[N], tau[N]); or a map with velocity, friction")
    p.add_argument("--joint", type=int, help="joint N of a several-joint CSV")
    p.add_argument("--out", required=True, help="parameters JSON to write")
    p.add_argument("--png", help="figure of map and fit (default: next to --out)")
    p.add_argument("--seed", type=int, default=0, help="Differential Evolution seed (default 0)")
    p.add_argument("--method", choices=["pairing", "none"], default="pairing",
                   help="gravity removal: pair forward/backward passes (default) or none")
    p.set_defaults(func=cmd_identify)

    p = sub.add_parser("identify-inertia", help="the mass matrix (and b0 = 1/M_ii) of a plant FMU at a pose, "
                                                "from short torque pulses")
    p.add_argument("--plant", required=True, help="plant FMU (inputs tau[i]; outputs dq[i]; parameters q0[i])")
    p.add_argument("--pose", help="joint angles q1,...,qn in rad (default: the plant's q0 start values)")
    p.add_argument("--pulse", help="pulse amplitude in N m, one or one per joint (default: 20%% of the plant's "
                                   "effort_limit or torque_limit, else 20)")
    p.add_argument("--duration", type=float, default=2e-3, help="pulse length in s (default 0.002)")
    p.add_argument("--out", required=True, help="JSON to write (M, its diagonal, b0)")
    p.set_defaults(func=cmd_identify_inertia)

    from .tuning.cli import add_parser as add_tune_parser

    add_tune_parser(sub)            # pcvg tune: its own parser and run() (exit codes 0 / 1 / 2 / 130)

    from .sweep.cli import add_parser as add_sweep_parser

    add_sweep_parser(sub)           # pcvg sweep: likewise

    p = sub.add_parser("experiment", help="synthetic experiments on a plant FMU")
    p.add_argument("kind", choices=["friction"], help="friction: constant-velocity runs for identify-friction")
    p.add_argument("--plant", required=True, help="plant FMU (inputs tau[i]; outputs q[i], dq[i])")
    p.add_argument("--joint", type=int, required=True, help="joint to test (1-based); the others hold")
    p.add_argument("--velocities", type=float, nargs="+", required=True, help="speeds in rad/s (each run both ways)")
    p.add_argument("--hold", type=float, default=2.0, help="seconds at each constant speed (default 2)")
    p.add_argument("--min-span", type=float, default=0.0, help="smallest position span per run (rad)")
    p.add_argument("--start-values", help='JSON {"plant": {name: value}} for the plant FMU')
    p.add_argument("--set", action="append", metavar="NAME=VALUE", help="a plant start value, e.g. payload_mass=1")
    p.add_argument("--out", default="results/friction_experiment.csv", help="CSV with t, q, tau")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_experiment)

    p = sub.add_parser("theorem1", help="Theorem 1's bandwidth bound 4 c ||P|| for the paper's gains")
    p.set_defaults(func=cmd_theorem1)

    p = sub.add_parser("margin", help="delay and gain margins of a controller's discrete loop, per joint, linearised "
                                      "at the funnel's end (and a warning when a parallel master's one-step delay "
                                      "exceeds them)")
    p.add_argument("--controller", default="ppc_vgfeso",
                   help="a kind (ppc_vgfeso, adrc, pid: the start values our build gives it) or one of our controller "
                        "FMUs (its start values)")
    p.add_argument("--joints", type=int, default=2, help="joints of a kind (default 2)")
    p.add_argument("--start-values", help="JSON with a 'controller' section (pcvg tune's tuned.json)")
    p.add_argument("--set", action="append", metavar="NAME=VALUE", help="a controller value, e.g. loop_delay=1")
    p.add_argument("--plant-b0", metavar="b1,b2,...", help="the joints' 1/M_ii (default: the controller's b0; for PID "
                                                           "our PPC-VGFESO FMU's)")
    p.add_argument("--velocity", type=float, default=None, help="joint velocity of the operating point (rad/s, "
                                                                "default 0.5)")
    p.add_argument("--step", type=float, help="the master's communication step for the warning (default: the "
                                              "controller's sample period)")
    p.add_argument("--check", action="store_true", help="also compare the predicted delay margin with simulation on "
                                                        "five gain sets of the paper's case (about 1.5 min)")
    p.add_argument("--out", "--json", dest="out", help="write the margins (and the check) as JSON (--json: its old "
                                                         "name)")
    p.set_defaults(func=cmd_margin)

    p = sub.add_parser("plant", help="a plant FMU (FMI 2 and FMI 3, native, no run-time dependency) of any serial arm "
                                     "from its URDF file, over the one rigid-body engine")
    p.add_argument("--urdf", required=True, metavar="ARM.urdf", help="the robot description")
    p.add_argument("--base", metavar="LINK", help="the chain's base link (default: the file's root link)")
    p.add_argument("--tip", metavar="LINK", help="the chain's tip link (default: the end of the only chain of "
                                                 "moving joints)")
    p.add_argument("--joints", metavar="a,b,...", help="the joints that move (default: every joint from base to tip; "
                                                       "the others are locked at 0)")
    p.add_argument("--tool-point", metavar="x,y,z", help="the tool point in the tip link's frame (m, default its origin)")
    p.add_argument("--name", help="the FMUs' name: NAME_fmi2.fmu, NAME_fmi3.fmu (default: from the robot's name)")
    p.add_argument("--out", default="dist/fmus", help="output folder (default dist/fmus)")
    p.set_defaults(func=cmd_plant)

    p = sub.add_parser("bench", help="benchmarks: controller step cost and closed-loop wall times")
    p.add_argument("--fmu", action="store_true", help="also the closed loop through FMUs")
    p.add_argument("--fmu-dir", **fmu_dir)
    p.add_argument("--cycles", type=int, nargs="?", const=1000, default=None, metavar="N",
                   help="only N instantiate/close cycles of a controller + plant FMU pair: RSS, folders, time "
                        "(default N 1000)")
    p.add_argument("--native", action="store_true",
                   help="only the native FMUs: doStep in a C host, the FMI call floor, the closed loops in our "
                        "master, libcosim, a C host and with the Python FMUs, the Elfin3 Case 3 loop")
    p.add_argument("--plant", nargs="+", metavar="FMU", help="only these plant FMUs (FMI 2): us per doStep at 1 ms in "
                                                             "the C host, and per dynamics call for an arm over the engine")
    p.add_argument("--sweep", type=int, nargs="?", const=300, default=None, metavar="RUNS",
                   help="only pcvg sweep on 1 and 2 workers: wall time, runs/s, speed-up (default 300 runs of 10 s)")
    p.set_defaults(func=cmd_bench)
    return parser


def _version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("pcvg-fmu")
    except PackageNotFoundError:          # run from a source tree that was not installed
        return "unknown (not installed)"


def _one_line(exc: BaseException) -> str:
    return " ".join(str(exc).split()) or type(exc).__name__


def main(argv=None) -> int:
    """Exit codes: 0 success; 1 the simulation failed (an FMU error); 2 usage or input error (bad
    option value, missing or corrupt input file, output folder not writable); 130 interrupted."""
    args = build_parser().parse_args(argv)
    from .fmi.ccompiler import CompileError, CompilerMissing
    from .fmi.engines import EngineError, EngineUnavailable
    from .fmi.master import CosimError
    from .io import InputError
    from plant_models.native.build import NativeBuildUnavailable, NativeCompileError

    try:
        return args.func(args)
    except (CompilerMissing, NativeBuildUnavailable) as exc:
        print(f"pcvg: error: {_one_line(exc)}", file=sys.stderr)
        return 2
    except (CompileError, NativeCompileError) as exc:
        first = str(exc).strip().splitlines()
        print(f"pcvg: error: the C compiler failed: {' '.join(first[-1].split()) if first else type(exc).__name__} "
              f"(command: {' '.join(first[0].split()[:1]) if first else '?'} ...)", file=sys.stderr)
        return 1
    except CosimError as exc:
        print(f"pcvg: FMU error: {exc}", file=sys.stderr)
        return 1
    except EngineUnavailable as exc:
        print(f"pcvg: error: {_one_line(exc)}", file=sys.stderr)
        return 2
    except EngineError as exc:
        print(f"pcvg: engine error: {exc}", file=sys.stderr)
        return 1
    except InputError as exc:
        print(f"pcvg: error: {_one_line(exc)}", file=sys.stderr)
        return 2
    except (ValueError, OSError) as exc:
        print(f"pcvg: error: {_one_line(exc)}", file=sys.stderr)
        return 2
    except MemoryError as exc:
        print(f"pcvg: error: out of memory: {_one_line(exc)}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("pcvg: interrupted", file=sys.stderr)
        return 130


def entry() -> None:
    """The ``pcvg`` command: :func:`main`, then the interpreter's normal exit.

    (A process that ran pythonfmu FMUs used to abort at exit now and then: pythonfmu 0.7's binary released
    its interpreter guard twice.  :mod:`pcvg_fmu.fmi.pythonfmu_exit` releases it once, before exit.)
    """
    sys.exit(main())


if __name__ == "__main__":  # pragma: no cover
    entry()
