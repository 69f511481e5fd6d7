"""The ``pcvg sweep`` sub-command: :func:`add_parser` registers it, :func:`run` forwards to
:func:`pcvg_fmu.sweep.plan_sweep` and :func:`pcvg_fmu.sweep.run_sweep`.

Exit codes: 0 the table is complete; 1 a worker died or an FMU failed outside a run; 2 a usage or input
error; 130 interrupted (the runs done are in the table; the same command resumes).
"""
from __future__ import annotations

import sys

__all__ = ["add_parser", "run"]

HELP = ("many closed-loop runs over a design of plant and controller parameters (payload, friction, b0 error, "
        "loop delay, disturbance, initial pose, any FMU parameter) on a process pool or a dask cluster: a table "
        "with one row per run and robustness maps of where each controller holds its funnel")

EXAMPLE = ("example: pcvg sweep --controllers ppc_vgfeso,adrc,pid --vary payload=0:8 fric_scale=0.5:2 "
           "--samples 5 --design grid --out results/sweep")


def add_parser(subparsers):
    import argparse

    p = subparsers.add_parser("sweep", help=HELP, description=HELP, epilog=EXAMPLE,
                              formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--controllers", default="ppc_vgfeso,adrc,pid",
                   help="controller kinds, comma-separated (default ppc_vgfeso,adrc,pid)")
    p.add_argument("--vary", nargs="+", required=True, metavar="AXIS",
                   help="NAME=LO:HI, NAME=V1,V2,... or NAME=V; NAME is payload (kg), fric_scale, b0_scale, "
                        "loop_delay (0 or 1 step), disturbance (factor), q0 or q0_offset (rad), plant.VAR or "
                        "controller.VAR")
    p.add_argument("--samples", type=int, default=10,
                   help="lhs/random: samples in all; grid: points on each range (default 10)")
    p.add_argument("--design", choices=["grid", "lhs", "random"], default="lhs", help="sample design (default lhs)")
    p.add_argument("--seed", type=int, default=0, help="seed of the lhs/random design (default 0)")
    p.add_argument("--reference", default="paper",
                   help="'paper' (default), 'elfin-case-N', a CSV, or expressions of t (as pcvg tune)")
    p.add_argument("--duration", type=float, help="length of each run in s (default: the reference's, else 10)")
    p.add_argument("--step", type=float, help="communication step in s (default: the controllers' sample period)")
    p.add_argument("--plant", help="plant FMU (default: the two-link arm in --fmu-dir, native when possible)")
    p.add_argument("--fmu-dir", default="dist/fmus", help="folder of the FMUs (built there if missing)")
    p.add_argument("--funnel", metavar="mu0,mu_inf,l,rho1,rho2",
                   help="the funnel every run is judged by (default: the PPC-VGFESO FMU's start values)")
    p.add_argument("--set", action="append", metavar="FMU.NAME=VALUE",
                   help="a fixed start value of every run, e.g. plant.payload_step_time=2 or controller.tL[1]=0.3")
    where = p.add_mutually_exclusive_group()
    where.add_argument("--workers", type=int, help="processes of the local pool (default: all cores)")
    where.add_argument("--scheduler", metavar="ADDRESS", help="a dask.distributed scheduler, e.g. tcp://10.0.0.5:8786 "
                                                              "(the FMU paths must exist on its workers)")
    p.add_argument("--restart", action="store_true", help="discard a table already in --out and start over")
    p.add_argument("--no-maps", action="store_true", help="write the table only")
    p.add_argument("--out", required=True, help="output folder: runs.csv (+ runs.parquet), map_*.png, sweep.json")
    p.add_argument("--quiet", action="store_true", help="no progress bar and no log")
    p.set_defaults(func=run)
    return p


def _log(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)


def _values(items) -> tuple[dict, dict]:
    from ..fmi.start_values import set_values

    out = set_values(items, {"controller": {}, "plant": {}})
    return out["controller"], out["plant"]


def _report(result) -> str:
    s = result.summary
    lines = [f"{'controller':<12}{'runs':>6}{'held':>7}{'mean inside':>13}"]
    for kind, c in s["controllers"].items():
        mean = "-" if c["mean_fraction_inside"] is None else f"{c['mean_fraction_inside']:.3f}"
        lines.append(f"{kind:<12}{c['runs']:>6}{c['held_funnel']:>7}{mean:>13}")
    if s["ran_now"]:
        lines.append(f"{s['ran_now']} runs in {s['wall_time_s']:.1f} s ({s['seconds_per_run']:.3f} s per run, "
                     f"{s['executor']})")
    else:
        lines.append("nothing to run: the table was complete")
    lines.append(f"wrote {result.table}" + "".join(f", {p.name}" for p in result.maps))
    return "\n".join(lines)


def run(args) -> int:
    from concurrent.futures import BrokenExecutor

    from ..fmi.master import CosimError
    from ..io import InputError, check_writable_folder, parse_numbers
    from ..progress import ProgressBar, null_progress
    from .design import parse_axes
    from .runner import plan_sweep, run_sweep

    say = None if args.quiet else _log
    try:
        if args.workers is not None and args.workers < 1:
            raise InputError(f"--workers {args.workers}: must be >= 1")
        axes = parse_axes(args.vary)
        funnel = parse_numbers("--funnel", args.funnel) if args.funnel else None
        check_writable_folder(args.out)
        cvals, pvals = _values(args.set)
        controllers = [c.strip() for c in args.controllers.split(",") if c.strip()]
        plan = plan_sweep(controllers, axes, samples=args.samples, design=args.design, seed=args.seed,
                          reference=args.reference, duration=args.duration, step_size=args.step, plant_fmu=args.plant,
                          fmu_dir=args.fmu_dir, funnel=funnel, controller_values=cvals, plant_values=pvals, log=say)
        result = run_sweep(plan, args.out, workers=args.workers, scheduler=args.scheduler, restart=args.restart,
                           progress=null_progress if args.quiet else ProgressBar, log=say, maps=not args.no_maps)
    except (CosimError, BrokenExecutor) as exc:
        print(f"pcvg: FMU error: {' '.join(str(exc).split())}", file=sys.stderr)
        return 1
    except (InputError, ValueError, OSError) as exc:
        print(f"pcvg: error: {' '.join(str(exc).split()) or type(exc).__name__}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("pcvg: interrupted (the runs done are in the table; run the same command to resume)",
              file=sys.stderr)
        return 130
    print(_report(result))
    return 0
