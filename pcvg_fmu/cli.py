"""`pcvg`: the command line. It parses and forwards; the work is in the library."""
from __future__ import annotations

import argparse
import sys

__all__ = ["main"]


def _progress(args):
    from .progress import ProgressBar, null_progress

    return null_progress if getattr(args, "quiet", False) else ProgressBar


def cmd_reproduce(args) -> int:
    from .metrics import metrics_table

    if args.study == "paper-2link":
        from .reproduce import reproduce_paper_2link

        metrics, written = reproduce_paper_2link(args.out or "results/paper-2link", progress=_progress(args))
    else:  # pragma: no cover - argparse restricts the choices
        raise SystemExit(f"unknown study {args.study}")
    print(metrics_table(metrics))
    _print_observer(metrics)
    print(f"wrote {len(written)} files to {written[0].parent}")
    return 0


def _print_observer(metrics):
    obs = metrics.get("observer_comparison")
    if obs:
        vg = ", ".join(f"{v:.1f}" for v in obs["vgfeso_peak_abs_x3_hat_0_0.5"])
        le = ", ".join(f"{v:.1f}" for v in obs["leso_peak_abs_x3_hat_0_0.5"])
        print(f"start-up peak |x3_hat| (0-0.5 s): VGFESO [{vg}]  vs constant-gain LESO [{le}]")


def cmd_demo(args) -> int:
    from .metrics import metrics_table
    from .reproduce import reproduce_paper_2link

    metrics, written = reproduce_paper_2link(args.out or "results/demo", progress=_progress(args))
    print(metrics_table(metrics))
    _print_observer(metrics)
    print(f"wrote {len(written)} files to {written[0].parent}")
    return 0


def cmd_theorem1(args) -> int:
    from .lyapunov import theorem1_diagnostic
    from .params import paper_ppc_params

    d = theorem1_diagnostic(paper_ppc_params())
    print(f"||P|| = {d['P_norm']:.4f}  ({d['note']})")
    for j, (c, b, w, ok) in enumerate(zip(d["c"], d["bound"], d["omegaT"], d["satisfied"])):
        print(f"joint {j + 1}: c = {c:.1f}, 4 c ||P|| = {b:.1f}, omegaT = {w:.1f}: {'met' if ok else 'not met'}")
    return 0


def cmd_bench(args) -> int:
    from .benchmark import main as bench

    bench()
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="pcvg", description=__doc__.split("\n")[0].strip("`"))
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("demo", help="the main job: the paper's two-link study, metrics table and figures")
    p.add_argument("--out", help="output folder (default results/demo)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_demo)

    p = sub.add_parser("reproduce", help="reproduce a study of the paper")
    p.add_argument("study", choices=["paper-2link"])
    p.add_argument("--out", help="output folder (default results/<study>)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_reproduce)

    p = sub.add_parser("bench", help="benchmarks: controller step cost and closed-loop wall times")
    p.set_defaults(func=cmd_bench)

    p = sub.add_parser("theorem1", help="Theorem 1's bandwidth bound 4 c ||P|| for the paper's gains")
    p.set_defaults(func=cmd_theorem1)
    return parser


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except (ValueError, FileNotFoundError) as exc:
        print(f"pcvg: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
