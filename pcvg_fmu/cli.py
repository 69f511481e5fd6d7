"""`pcvg`: the command line. It parses and forwards; the work is in the library."""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

__all__ = ["main", "build_parser"]

#: Most communication steps `pcvg simulate` accepts: every row is kept in memory.
_MAX_STEPS = 10 ** 8


def _progress(args):
    from .progress import ProgressBar, null_progress

    return null_progress if getattr(args, "quiet", False) else ProgressBar


def _log(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)


def _positive_finite(option: str, value: float) -> float:
    import math

    from .io import InputError

    if not math.isfinite(value) or value <= 0:
        raise InputError(f"{option} {value!r}: must be a finite number > 0")
    return value


def _check_fmu(path) -> dict:
    """:func:`pcvg_fmu.io.check_fmu_file`, then fmpy's own reading of the model description."""
    from .io import InputError, check_fmu_file

    info = check_fmu_file(path)
    try:
        from fmpy import read_model_description

        info["model_description"] = read_model_description(path)
    except Exception as exc:              # fmpy's schema or consistency checks
        raise InputError(f"{path}: invalid modelDescription.xml: {exc}") from None
    return info


def _study_fmus(fmu_dir, joints, plants, native=False):
    """The FMUs a study needs in ``fmu_dir`` (those :func:`ensure_fmus` builds)."""
    from .core.controllers.registry import KIND_ORDER
    from .fmi.loops import fmu_path, plant_path

    paths = [fmu_path(fmu_dir, kind, n, native) for n in joints for kind in KIND_ORDER]
    return paths + [plant_path(fmu_dir, p, native) for p in plants]


def _ensure_study_fmus(fmu_dir, joints, plants, native=False) -> None:
    """Check the FMUs already in ``fmu_dir``, build the missing or stale ones, then check them all.

    A corrupt FMU in the folder is reported (exit 2), not silently replaced.
    """
    from .fmi.loops import ensure_fmus
    from .io import InputError, check_fmu_file

    fmu_dir = Path(fmu_dir)
    if fmu_dir.exists() and not fmu_dir.is_dir():
        raise InputError(f"{fmu_dir}: --fmu-dir must be a folder")
    paths = _study_fmus(fmu_dir, joints, plants, native)
    for path in paths:
        if path.exists():
            check_fmu_file(path)
    ensure_fmus(fmu_dir, joints=joints, plants=plants, log=_log, native=native)
    for path in paths:
        check_fmu_file(path)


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
    from .io import check_result_target
    from .studies.paper_2link import reproduce_paper_2link

    check_result_target(args.out)
    _ensure_study_fmus(args.fmu_dir, (2,), ("two_link",), args.native)
    metrics, written = reproduce_paper_2link(args.out, progress=_progress(args),
                                             engine="native" if args.native else "fmu", fmu_dir=args.fmu_dir,
                                             scenario="paper-2link")
    _report(metrics, written)
    return 0


def cmd_reproduce(args) -> int:
    from .io import InputError, check_result_target
    from .studies.paper_2link import reproduce_paper_2link

    args.out = args.out or f"results/{args.study}"
    check_result_target(args.out)
    if args.native:
        if args.engine not in (None, "native"):
            raise InputError(f"--native with --engine {args.engine}: choose one")
        args.engine = "native"
    if args.study == "saturation":
        if args.drive != "ideal":
            raise InputError(f"--drive {args.drive}: only the Elfin3 studies have a drive preset")
        if args.engine not in (None, "python"):
            raise InputError(f"saturation with --engine {args.engine}: this study runs the pure-Python loop (the "
                             "PPC-VGFESO-AS FMUs are tested equal to it)")
        from .studies.saturation import reproduce_saturation

        _, table, written = reproduce_saturation(args.out, progress=_progress(args))
        print(table)
        _wrote(written)
        return 0
    if args.study.startswith("elfin"):
        from .studies.elfin.study import reproduce_elfin

        engine = args.engine or "fmu"
        if engine in ("fmu", "native"):
            _ensure_study_fmus(args.fmu_dir, (6,), ("elfin3",), engine == "native")
        metrics, written, table = reproduce_elfin(args.study, args.out, engine, args.fmu_dir, _progress(args),
                                                  drive=args.drive)
        print(table)
        _wrote(written)
        return 0
    if args.drive != "ideal":
        raise InputError(f"--drive {args.drive}: only the Elfin3 studies have a drive preset (elfin-joint, "
                         "elfin-cartesian)")
    args.engine = args.engine or "python"
    if args.engine in ("fmu", "native"):
        _ensure_study_fmus(args.fmu_dir, (2,), ("two_link",), args.engine == "native")
    metrics, written = reproduce_paper_2link(args.out, progress=_progress(args),
                                             engine=args.engine, fmu_dir=args.fmu_dir)
    _report(metrics, written)
    return 0


def cmd_build(args) -> int:
    from .fmi.build import build_all

    from .core.controllers.registry import BUILD_ORDER
    from .io import InputError

    if args.friction:
        _friction_model(args.friction)
    values, kinds = None, BUILD_ORDER
    if args.start_values:
        from .fmi.loops import load_start_values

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


def _parse_assignments(items, what):
    out = {}
    for item in items or ():
        name, sep, value = item.partition("=")
        if not sep:
            raise ValueError(f"{what} {item!r}: expected NAME=VALUE")
        try:
            out[name.strip()] = float(value)
        except ValueError:
            raise ValueError(f"{what} {item!r}: {value!r} is not a number") from None
    return out


def _friction_model(path):
    """The friction JSON at ``path`` as a FrictionModel, or InputError naming the file."""
    from .core.friction import FrictionModel
    from .io import InputError, load_json_file

    data = load_json_file(path, "friction parameters file")
    try:
        return FrictionModel.from_dict(data)
    except (ValueError, TypeError, KeyError, AttributeError) as exc:
        raise InputError(f"{path}: {exc}") from None


def _friction_start_values(path, n_joints, joint):
    from .fmi.loops import friction_start_values
    from .io import InputError

    _friction_model(path)
    try:
        return friction_start_values(path, n_joints, joint)
    except (ValueError, TypeError, KeyError) as exc:
        msg = str(exc)
        raise InputError(msg if str(path) in msg or msg.startswith("--") else f"{path}: {msg}") from None


def _table_reference(path):
    """A TableReference from a CSV, after checking it: header, at least two rows, finite, increasing time."""
    import warnings

    import numpy as np

    from .io import InputError, check_input_file
    from .references.trajectories import TableReference

    p = check_input_file(path, "reference CSV")
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            data = np.genfromtxt(p, delimiter=",", names=True, deletechars="", dtype=float, encoding="utf-8")
    except (ValueError, UnicodeDecodeError, IndexError) as exc:
        raise InputError(f"{p}: malformed reference CSV: {' '.join(str(exc).split())}") from None
    names = data.dtype.names or ()
    tcol = "time" if "time" in names else ("t" if "t" in names else None)
    if tcol is None or "q_ref[1]" not in names:
        raise InputError(f"{p}: a reference CSV needs the columns 'time' (or 't') and 'q_ref[1]', ...; "
                         f"found {', '.join(names) or 'no header'}")
    data = np.atleast_1d(data)
    if len(data) < 2:
        raise InputError(f"{p}: a reference CSV needs at least two rows; it has {len(data)}")
    for name in names:
        bad = ~np.isfinite(data[name])
        if bad.any():
            raise InputError(f"{p}: column '{name}', data row {int(np.argmax(bad)) + 1}: "
                             "not a finite number (empty, text or inf/nan)")
    if not np.all(np.diff(data[tcol]) > 0):
        k = int(np.argmax(np.diff(data[tcol]) <= 0)) + 2
        raise InputError(f"{p}: column '{tcol}' must increase strictly; data row {k} does not")
    try:
        return TableReference.from_csv(p)
    except (ValueError, TypeError, IndexError) as exc:
        raise InputError(f"{p}: unusable reference CSV: {exc}") from None


def _reference(args, n_joints):
    from .references.trajectories import ExpressionReference, PaperTwoLinkReference

    ref = args.reference
    if ref is None or ref == "paper":
        return PaperTwoLinkReference(n_joints=n_joints)
    if ref.endswith(".csv"):
        return _table_reference(ref)
    exprs = [e.strip() for e in ref.split(";")]
    if len(exprs) == 1:
        exprs *= n_joints
    return ExpressionReference(exprs)


def _native_twin(path) -> str:
    """``dist/fmus/PcvgPid2.fmu`` -> ``dist/fmus/PcvgPid2_fmi2.fmu``, its native twin (a native FMU is kept)."""
    from .fmi.naming import NATIVE_SUFFIX
    from .io import InputError

    p = Path(path)
    if any(p.stem.endswith(sfx) for sfx in NATIVE_SUFFIX.values()):
        return str(p)
    twin = p.with_name(p.stem + NATIVE_SUFFIX[2] + p.suffix)
    if not twin.exists():
        raise InputError(f"{twin}: no native twin of {p} (pcvg build makes one beside each FMU of this project)")
    return str(twin)


def _start_value_targets(args, n_joints=None) -> dict:
    """``{"controller": {...}, "plant": {...}, "reference": {...}}`` from --start-values, --params and --set."""
    from .fmi.loops import load_start_values
    from .io import InputError

    values = load_start_values(args.start_values) if args.start_values else {}
    unknown = sorted(set(values) - {"controller", "plant", "reference"})
    if unknown:
        raise InputError(f"{args.start_values}: unknown section {', '.join(map(repr, unknown))}: "
                         "expected 'controller', 'plant' or 'reference'")
    targets = {fmu: dict(values.get(fmu, {})) for fmu in ("controller", "plant", "reference")}
    if getattr(args, "params", None):
        targets["controller"].update(_friction_start_values(args.params, n_joints, args.friction_joint))
    for key, v in _parse_assignments(args.set, "--set").items():
        fmu, _, var = key.partition(".")
        if fmu not in targets or not var:
            raise ValueError(f"--set {key}: expected controller.NAME=VALUE, plant.NAME=VALUE or reference.NAME=VALUE")
        targets[fmu][var] = v
    return targets


def _check_steps(args) -> None:
    from .io import InputError

    _positive_finite("--stop-time", args.stop_time)
    _positive_finite("--step", args.step)
    if args.step > args.stop_time:
        raise InputError(f"--step {args.step:g} is longer than --stop-time {args.stop_time:g}")
    if args.stop_time / args.step > _MAX_STEPS:
        raise InputError(f"--stop-time {args.stop_time:g} / --step {args.step:g}: more than {_MAX_STEPS:.0e} steps "
                         "(every row is kept in memory)")


def _print_errors(data, n, out) -> None:
    from .analysis.metrics import run_summary

    print("\n".join(run_summary(data, n)))
    print(f"wrote {out}")


def _simulate_engine(args) -> int:
    """`pcvg simulate --engine E` on an SSP (--ssp) or on FMUs with libcosim or Ecos: pcvg_fmu.fmi.engines.run."""
    from .fmi import engines
    from .fmi.joints import loop_joints
    from .io import InputError, check_input_file, check_writable_folder

    order = args.order or ("gauss-seidel" if args.engine == "pcvg" else "jacobi")
    if args.ssp:
        if args.controller or args.plant or args.native or args.reference:
            raise InputError("--ssp carries the loop's FMUs and its reference: give --ssp alone, or --controller "
                             "and --plant (and --reference)")
        if args.params:
            raise InputError("--params with --ssp: the friction file is mapped onto the joints of --controller; "
                             "give the friction values with --start-values or --set")
        source = str(check_input_file(args.ssp, "SSP archive"))
        n = None
    else:
        if args.native:
            args.controller, args.plant = _native_twin(args.controller), _native_twin(args.plant)
        if args.reference and not args.reference.endswith(".fmu"):
            raise InputError(f"--reference {args.reference}: --engine {args.engine} runs FMUs only: give a reference "
                             "FMU, or none (the controller's q_ref[i], dq_ref[i], ddq_ref[i] keep their start values); "
                             "'paper', CSV and expression references are Python references of --engine pcvg")
        md = _check_fmu(args.controller)["model_description"]
        _check_fmu(args.plant)
        if args.reference:
            _check_fmu(args.reference)
        n = loop_joints(args.controller, args.plant, args.reference, models={"controller": md})
        source = {"controller": args.controller, "plant": args.plant, "reference": args.reference}
    for option, value in (("--stop-time", args.stop_time), ("--step", args.step)):
        if value is not None:
            _positive_finite(option, value)
    if args.stop_time is not None and args.step is not None:
        _check_steps(args)
    targets = _start_value_targets(args, n)
    check_writable_folder(Path(args.out).parent)
    if isinstance(source, dict):
        _explain_step(source["controller"], targets["controller"], args.step or 1e-3, order)
    run = engines.run(args.engine, source, args.stop_time, args.step, order,
                      {k: v for k, v in targets.items() if v}, args.out, progress=_progress(args))
    _print_errors(run.data, sum(1 for c in run.columns() if c.startswith("q_ref[")), args.out)
    stepping = f", stepping {run.stepping_s:.3g} s" if run.stepping_s is not None else ""
    print(f"engine {run.engine}, {run.order} order, {len(run.data)} steps of {run.step_size:g} s: "
          f"{run.wall_s:.3g} s{stepping}")
    for note in run.notes:
        print(f"note: {note}")
    return 0


def _explain_step(controller_fmu, controller_values: dict, step: float, order: str) -> None:
    """Before the run: what the communication step means for the controller (samples per step, the extra loop
    delay against the delay margin: :func:`pcvg_fmu.fmi.margins.step_report`), and the parallel master's warning."""
    from .fmi.margins import step_report

    notes, warnings = step_report(controller_fmu, controller_values, step, order)
    for note in notes:
        print(f"pcvg: note: {note}", file=sys.stderr)
    for warn in warnings:
        print(f"pcvg: {warn}", file=sys.stderr)
    if order == "jacobi" and not warnings:
        _warn_parallel_master(controller_fmu, controller_values, step)


def _warn_parallel_master(controller_fmu, controller_values: dict, step: float) -> None:
    """Print the margin warning for a parallel (Jacobi) master when the loop's delay margin is below one step
    (our controller FMUs only; any failure to compute it stays silent: it is advice, not the run)."""
    from .fmi.margins import controller_values as start_values, kind_of_fmu, margins_of
    from .analysis.margins import parallel_master_warning

    found = kind_of_fmu(controller_fmu) if controller_fmu else None
    if found is None:
        return
    kind, n = found
    try:
        params, rows = margins_of(kind, n, start_values(kind, n, controller_fmu, controller_values))
    except (ValueError, ArithmeticError, OSError):
        return
    warn = parallel_master_warning(rows, step, int(getattr(params, "loop_delay", 0)), params.sample_period)
    if warn:
        print(f"pcvg: {warn} (pcvg margin --controller {controller_fmu})", file=sys.stderr)


def cmd_simulate(args) -> int:
    from .fmi.joints import loop_joints
    from .fmi.loops import simulate
    from .io import InputError, check_writable_folder

    if not args.ssp and not (args.controller and args.plant):
        raise InputError("give --controller and --plant, or --ssp")
    if args.ssp or args.engine != "pcvg":
        return _simulate_engine(args)
    args.stop_time = 10.0 if args.stop_time is None else args.stop_time
    args.step = 1e-3 if args.step is None else args.step
    if args.native:
        args.controller, args.plant = _native_twin(args.controller), _native_twin(args.plant)
    _check_steps(args)
    md = _check_fmu(args.controller)["model_description"]
    _check_fmu(args.plant)
    ref_fmu = args.reference if args.reference and args.reference.endswith(".fmu") else None
    if ref_fmu:
        _check_fmu(ref_fmu)
    n = loop_joints(args.controller, args.plant, ref_fmu, models={"controller": md})
    targets = _start_value_targets(args, n)
    cvals, pvals, rvals = targets["controller"], targets["plant"], targets["reference"]
    reference = None if ref_fmu else _reference(args, n)
    check_writable_folder(Path(args.out).parent)
    _explain_step(args.controller, cvals, args.step, args.order or "gauss-seidel")
    result = simulate(args.controller, args.plant, reference, args.stop_time,
                      args.step, controller_values=cvals, plant_values=pvals, order=args.order or "gauss-seidel",
                      out=args.out, progress=_progress(args), reference_fmu=ref_fmu, reference_values=rvals,
                      reference_label=f"--reference {args.reference}")
    _print_errors(result.data, n, args.out)
    return 0


def cmd_export_ssp(args) -> int:
    from .fmi.joints import loop_joints
    from .fmi.ssp import export_ssp, validate_ssp
    from .io import check_writable_folder

    if args.native:
        args.controller, args.plant = _native_twin(args.controller), _native_twin(args.plant)
    _check_steps(args)
    for path in (args.controller, args.plant, args.reference):
        if path:
            _check_fmu(path)
    loop_joints(args.controller, args.plant, args.reference)
    targets = _start_value_targets(args)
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
    import math

    from .studies.friction_experiment import FrictionExperiment, run_friction_experiment
    from .fmi.loops import load_start_values

    from .io import InputError, check_writable_folder

    _check_fmu(args.plant)
    _positive_finite("--hold", args.hold)
    for v in args.velocities:
        if not math.isfinite(v):
            raise InputError(f"--velocities {v!r}: must be finite")
    if not math.isfinite(args.min_span) or args.min_span < 0:
        raise InputError(f"--min-span {args.min_span!r}: must be a finite number >= 0")
    values = load_start_values(args.start_values).get("plant", {}) if args.start_values else {}
    check_writable_folder(Path(args.out).parent)
    values.update({k.partition(".")[2] or k: v for k, v in _parse_assignments(args.set, "--set").items()})
    exp = FrictionExperiment(velocities=tuple(args.velocities), hold=args.hold, min_span=args.min_span)
    log = run_friction_experiment(args.plant, args.joint, exp, args.out, plant_values=values, progress=_progress(args))
    print(f"{len(exp.velocities)} speeds x 2 directions, {log['t'][-1]:.1f} s of runs on joint {args.joint}; "
          f"wrote {args.out}\nnext: pcvg identify-friction {args.out} --out params.json")
    return 0


def cmd_identify_inertia(args) -> int:
    from .fmi.joints import check_joints, count_part, fmu_part
    from .io import InputError, check_writable_folder, parse_numbers, write_json
    from .studies.inertia_experiment import identify_inertia

    _check_fmu(args.plant)
    check_writable_folder(Path(args.out).parent)
    pose = parse_numbers("--pose", args.pose, "joint angles (rad)") if args.pose else None
    pulse = parse_numbers("--pulse", args.pulse, "amplitudes (N m)") if args.pulse else None
    check_joints(fmu_part(args.plant, "plant"),
                 count_part(len(pose), "pose", "--pose", f"{len(pose)} angles") if pose else None,
                 count_part(len(pulse), "pulse", "--pulse", f"{len(pulse)} amplitudes")
                 if pulse and len(pulse) > 1 else None)
    _positive_finite("--duration", args.duration)
    try:
        est = identify_inertia(args.plant, pose, pulse if pulse is None or len(pulse) > 1 else pulse[0],
                               duration=args.duration)
    except InputError:
        raise                                       # names the plant already
    except ValueError as exc:
        raise InputError(f"{args.plant}: {exc}") from None
    n = len(est["M_diag"])
    out = {"plant": str(args.plant), "pose": est["pose"], "pulse": est["pulse"], "duration": est["duration"],
           "M_diag": est["M_diag"].tolist(), "b0": est["b0"].tolist(), "M": est["M"].tolist(),
           "Minv": est["Minv"].tolist(), "sign_mismatch": est["sign_mismatch"].tolist(),
           "pulse_spread": est["pulse_spread"].tolist(), "pulse_spread_tolerance": est["pulse_spread_tolerance"],
           "rewind": est["rewind"], "rewind_reason": est["rewind_reason"], "instances": est["instances"],
           "method": "torque pulses of +-1, 2, 3 x pulse for duration s from rest at the pose, slope of dq(T) "
                     "over the amplitude (pcvg_fmu.identification.inertia)",
           "controller": {f"b0[{i + 1}]": float(est["b0"][i]) for i in range(n)}}
    write_json(out, args.out)
    print(" joint   M_ii (kg m2)   b0 = 1/M_ii   +/- mismatch")
    for i in range(n):
        print(f"{i + 1:6d}   {est['M_diag'][i]:12.5g}   {est['b0'][i]:11.5g}   {est['sign_mismatch'][i]:.2%}")
    print(f"the plant returned to rest between pulses by {est['rewind']} ({est['rewind_reason']}); the pulses agree "
          f"within {max(est['pulse_spread']):.2%} (tolerance {est['pulse_spread_tolerance']:.0%})")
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
    from .analysis.margins import check_against_simulation, format_margins, paper_gain_sets, parallel_master_warning
    from .core.controllers.registry import get_kind
    from .fmi.loops import load_start_values
    from .fmi.joints import check_joints, count_part, fmu_part, values_part
    from .fmi.margins import controller_values, kind_of_fmu, margins_of
    from .tuning.cli import set_values
    from .io import InputError, parse_numbers, write_json

    fmu = None
    if args.controller.endswith(".fmu"):
        fmu = args.controller
        _check_fmu(fmu)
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
        table = check_against_simulation(paper_gain_sets())
        for r in table:
            print(f"{r['gain_set']:<26}{r['predicted_ms']:>8.3f} ms{r['small_signal_ms']:>11.3f} ms"
                  f"{r['simulated_ms']:>8.3f} ms{r['ratio']:>7.2f}")
        out["check"] = table
    if args.json:
        write_json(out, args.json)
        print(f"wrote {args.json}")
    return 0


def cmd_bench(args) -> int:
    if args.sweep is not None:
        from .sweep.bench import main as bench_sweep

        bench_sweep(["--runs", str(args.sweep), "--fmu-dir", args.fmu_dir])
        return 0
    if args.native:
        from .bench_native import bench_native

        bench_native(fmu_dir=args.fmu_dir)
        return 0
    from .bench import main as bench

    bench(fmu=args.fmu, fmu_dir=args.fmu_dir, cycles=args.cycles)
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="pcvg", description="PPC-VGFESO robot-arm control as FMI co-simulation FMUs")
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
    p.add_argument("study", choices=["paper-2link", "elfin-joint", "elfin-cartesian", "saturation"],
                   help="paper-2link: Section 4; elfin-joint: Cases 1-2; elfin-cartesian: Cases 3-5 (Table 4); "
                        "saturation: PPC-VGFESO against PPC-VGFESO-AS under torque limits (beyond the paper)")
    p.add_argument("--engine", choices=["python", "fmu", "native"],
                   help="pure-Python closed loop, the FMUs co-simulated by fmpy, or their native twins (default: "
                        "python for paper-2link, fmu for the Elfin3 studies)")
    p.add_argument("--native", **native)
    p.add_argument("--drive", choices=["ideal", "real"], default="ideal",
                   help="Elfin3 studies: real = also run with the plant FMU's real-drive preset (encoder noise and "
                        "latency, torque ripple, joint elasticity, Stribeck friction with memory) and the gains tuned "
                        "under it; Table 4 shows both beside the paper's")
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
    p.add_argument("--params", help="friction parameters JSON (from pcvg identify-friction) for the controller")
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
    p.add_argument("--json", help="write the margins (and the check) as JSON")
    p.set_defaults(func=cmd_margin)

    p = sub.add_parser("bench", help="benchmarks: controller step cost and closed-loop wall times")
    p.add_argument("--fmu", action="store_true", help="also the closed loop through FMUs")
    p.add_argument("--fmu-dir", **fmu_dir)
    p.add_argument("--cycles", type=int, nargs="?", const=1000, default=None, metavar="N",
                   help="only N instantiate/close cycles of a controller + plant FMU pair: RSS, folders, time "
                        "(default N 1000)")
    p.add_argument("--native", action="store_true",
                   help="only the native FMUs: doStep in a C host, the FMI call floor, the closed loops in our "
                        "master, libcosim, a C host and with the Python FMUs, the Elfin3 Case 3 loop")
    p.add_argument("--sweep", type=int, nargs="?", const=300, default=None, metavar="RUNS",
                   help="only pcvg sweep on 1 and 2 workers: wall time, runs/s, speed-up (default 300 runs of 10 s)")
    p.set_defaults(func=cmd_bench)
    return parser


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
