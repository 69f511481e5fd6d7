"""The ``pcvg tune`` sub-command: :func:`add_parser` registers it, :func:`run` parses nothing and forwards to
:func:`pcvg_fmu.tuning.tune`.

Exit codes of :func:`run`: 0 an admissible set was found and written; 1 none was found (the least
inadmissible one is written, its report says why and, for PPC-VGFESO, the narrowest mu_inf it holds) or an
FMU failed; 2 a usage or input error (one line naming what is wrong); 130 interrupted.
"""
from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

__all__ = ["add_parser", "run", "main"]

HELP = ("tune a controller FMU for a plant FMU: b0 from torque pulses, the friction model from constant-velocity "
        "runs, the gains by differential evolution on a process pool or a dask cluster; writes --start-values JSON "
        "with a report")


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Add ``tune`` to ``subparsers`` (from ``parser.add_subparsers()``); returns its parser."""
    p = subparsers.add_parser("tune", help=HELP, description=HELP)
    p.add_argument("--controller", required=True, metavar="{ppc_vgfeso,ppc_vgfeso_as,adrc,pid}", help="controller kind")
    p.add_argument("--plant", required=True, help="plant FMU (FMI 2.0; inputs tau[i]; outputs q[i], dq[i])")
    p.add_argument("--reference", required=True,
                   help="'paper', 'elfin-case-N' (N = 1-5, the Elfin3 cases in absolute angles), a CSV with "
                        "time,q_ref[1],..., or expressions of t (one for all joints, or one per joint separated by ';')")
    p.add_argument("--out", required=True, help="tuned start values + report (JSON) to write")
    p.add_argument("--order", choices=["gauss-seidel", "jacobi"], default="gauss-seidel",
                   help="master order of every run (jacobi: the plant gets the torque one step late)")
    p.add_argument("--payload", type=float, nargs="+", default=[], metavar="KG",
                   help="payloads the tuned set must also be admissible with (one more run each)")
    p.add_argument("--payload-parameter", default="payload_mass",
                   help="the plant parameter a --payload sets (default payload_mass)")
    p.add_argument("--budget", type=int, default=300, help="candidate evaluations of the search (default 300)")
    where = p.add_mutually_exclusive_group()
    where.add_argument("--workers", type=int, help="processes of the local pool (default: all cores)")
    where.add_argument("--scheduler", metavar="ADDRESS", help="a dask.distributed scheduler, e.g. tcp://10.0.0.5:8786 "
                                                              "(the FMU paths must exist on its workers)")
    p.add_argument("--seed", type=int, default=0, help="seed of the search and of the friction fits (default 0)")
    p.add_argument("--funnel", metavar="mu0,mu_inf,l,rho1,rho2",
                   help="the prescribed performance on every joint (default: the controller FMU's start values); "
                        "never changed by the tuning")
    fr = p.add_mutually_exclusive_group()
    fr.add_argument("--no-friction-model", action="store_true", help="PPC-VGFESO without friction compensation")
    fr.add_argument("--friction", nargs="+", metavar="PARAMS.json",
                    help="friction model(s) from pcvg identify-friction instead of identifying them on the plant")
    p.add_argument("--duration", type=float, help="length of each run in s (default: the reference's, else 10)")
    p.add_argument("--step", type=float, help="communication step in s (default: the controller's sample period)")
    p.add_argument("--per-joint", action="store_true", help="search each joint's gains (default: one shared set)")
    p.add_argument("--start-values", help='JSON {"controller": {...}, "plant": {...}}: fixed controller values and the '
                                          "search's start; the plant as you run it")
    p.add_argument("--set", action="append", metavar="FMU.NAME=VALUE",
                   help="one start value, e.g. plant.rotor_inertia[1]=0 or controller.tL[1]=0.3")
    p.add_argument("--experiment-set", action="append", metavar="NAME=VALUE",
                   help="a plant start value for the identification experiments only (b0, friction), e.g. "
                        "payload_step_time=1e9")
    p.add_argument("--controller-fmu", help="the controller FMU to tune (default: the native twin in --fmu-dir)")
    p.add_argument("--fmu-dir", default="dist/fmus", help="folder of the controller FMUs (built there if missing)")
    p.add_argument("--quiet", action="store_true", help="no progress bar and no log")
    p.set_defaults(func=run)
    return p


def _log(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)


def _start_values(args) -> tuple[dict, dict, dict]:
    from ..fmi.start_values import gather_start_values
    from ..io import InputError

    sections = gather_start_values(args.start_values, args.set, ("controller", "plant"))
    experiment = {}
    for item in args.experiment_set or ():
        key, sep, value = item.partition("=")
        key = key.strip()
        key = key[len("plant."):] if key.startswith("plant.") else key
        if not sep or not key:
            raise InputError(f"--experiment-set {item!r}: expected NAME=VALUE (a plant parameter)")
        try:
            experiment[key] = float(value)
        except ValueError:
            raise InputError(f"--experiment-set {item!r}: {value!r} is not a number") from None
    return sections["controller"], sections["plant"], experiment


def _summary(result) -> str:
    rep = result.report
    lines = []
    w = rep["winner"]
    lines.append(f"{'scenario':<18}{'ok':>4}  {'objective (rad)':>16}  failed checks")
    funnel_required = rep["criteria"]["funnel_held"]
    for r in w["runs"]:
        bad = [k if k != "funnel_held" or funnel_required else "funnel_held (not required)"
               for k, v in r["checks"].items() if not v]
        obj = "-" if r["objective_rad"] is None else f"{r['objective_rad']:.4g}"
        lines.append(f"{r['label']:<18}{'yes' if r['admissible'] else 'no':>4}  {obj:>16}  {', '.join(bad) or '-'}")
    nominal = w["runs"][0] if w["runs"] else None
    if nominal:
        lines.append(f"{'joint':>5}  {'RMS e after t_s':>15}  {'max|e| after t_s':>16}  {'max e/bound':>11}  "
                     f"{'max|tau|':>9}  {'TV/s / limit':>12}")
        for j, m in enumerate(nominal["joints"], start=1):
            rms = m["rms_error_after_settling"]
            mx = m["max_abs_error_after_settling"]
            lines.append(f"{j:>5}  {'-' if rms is None else f'{rms:.3g}':>15}  {'-' if mx is None else f'{mx:.3g}':>16}  "
                         f"{m['max_error_over_bound']:>11.3f}  {m['max_abs_torque']:>9.1f}  {m['chatter_ratio']:>12.3f}")
    t = rep["wall_time_s"]
    lines.append(f"{rep['search']['evaluations']} evaluations in {t['search']:.1f} s ({t['per_evaluation']:.3f} s each, "
                 f"{rep['executor']}); total {t['total']:.1f} s; seed {rep['search']['seed']}")
    return "\n".join(lines)


def _check_values(args, kind, controller_values, plant_values, experiment_values) -> None:
    """The start values against the plant FMU and the law's rules, before anything runs (InputError)."""
    from ..fmi.joints import fmu_part
    from ..fmi.start_values import check_fmu_values, check_law_values
    from ..io import check_fmu_file

    check_fmu_file(args.plant)
    check_fmu_values(args.plant, "plant", plant_values)
    check_fmu_values(args.plant, "plant", experiment_values)
    check_law_values(kind, fmu_part(args.plant, "plant").n, controller_values, "--set/--start-values")


def run(args) -> int:
    """Run ``pcvg tune`` for parsed ``args``; returns the exit code (errors are printed, not raised)."""
    from concurrent.futures import BrokenExecutor

    from ..fmi.master import CosimError
    from ..io import InputError, check_writable_folder, parse_numbers
    from ..progress import ProgressBar, null_progress
    from .tuner import parse_funnel, tune

    try:
        from ..core.controllers.registry import get_kind

        kind = get_kind(args.controller).key
        if args.budget < 1:
            raise InputError(f"--budget {args.budget}: must be >= 1")
        if args.workers is not None and args.workers < 1:
            raise InputError(f"--workers {args.workers}: must be >= 1")
        for option in ("duration", "step"):
            v = getattr(args, option)
            if v is not None and not (math.isfinite(v) and v > 0):
                raise InputError(f"--{option} {v!r}: must be a finite number > 0")
        funnel = None
        if args.funnel is not None:
            funnel = parse_numbers("--funnel", args.funnel)
            parse_funnel(funnel, 1)                      # the rules, before anything runs
        check_writable_folder(Path(args.out).parent)
        controller_values, plant_values, experiment_values = _start_values(args)
        _check_values(args, kind, controller_values, plant_values, experiment_values)
        friction = None if args.no_friction_model else (args.friction or "identify")
        result = tune(kind, args.plant, args.reference, order=args.order, payloads=args.payload,
                      payload_parameter=args.payload_parameter, budget=args.budget, workers=args.workers,
                      scheduler=args.scheduler, seed=args.seed, funnel=funnel, friction=friction,
                      duration=args.duration, step_size=args.step, per_joint=args.per_joint,
                      controller_fmu=args.controller_fmu, fmu_dir=args.fmu_dir, controller_values=controller_values,
                      plant_values=plant_values, experiment_values=experiment_values, progress=null_progress if args.quiet else ProgressBar,
                      log=None if args.quiet else _log)
        result.write(args.out)
    except CosimError as exc:
        print(f"pcvg: FMU error: {exc}", file=sys.stderr)
        return 1
    except BrokenExecutor as exc:
        print(f"pcvg: error: a worker process died (an FMU crashed it?): {exc}", file=sys.stderr)
        return 1
    except (InputError, ValueError, OSError) as exc:
        print(f"pcvg: error: {' '.join(str(exc).split()) or type(exc).__name__}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("pcvg: interrupted", file=sys.stderr)
        return 130
    print(_summary(result))
    if not result.admissible:
        print(f"pcvg tune: {result.report['verdict']}; wrote the least inadmissible set to {args.out}",
              file=sys.stderr)
        return 1
    print(f"wrote {args.out} (use it with pcvg simulate --start-values {args.out})")
    return 0


def main(argv=None) -> int:
    """``python -m pcvg_fmu.tuning.cli ...``: the sub-command on its own (before it is wired into ``pcvg``)."""
    parser = argparse.ArgumentParser(prog="pcvg")
    sub = parser.add_subparsers(dest="command", required=True)
    add_parser(sub)
    args = parser.parse_args(["tune", *(sys.argv[1:] if argv is None else argv)])
    return args.func(args)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
