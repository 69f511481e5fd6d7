"""`pcvg bench`: controller step cost and closed-loop wall times (prints figures; asserts nothing).

``main(cycles=N)`` (``python -m pcvg_fmu.benchmarks.loops --cycles N``) runs only the
resource benchmark :func:`bench_cycles`: N instantiate / short run / close
cycles of a controller + plant FMU pair in this process, with its RSS and the
extracted FMU folders in the temporary folder.
"""
from __future__ import annotations

import glob
import os
import time
import timeit

from ..core.controllers import KIND_ORDER

__all__ = ["bench_controller_steps", "bench_paper_case", "bench_cycles", "rss_mb", "main"]


def _six_joint_params():
    from ..core.friction import FrictionModel
    from ..core.params import PAPER_TRUE_FRICTION, PPCParams, ADRCParams, PIDParams

    n = 6
    fr = FrictionModel.repeat(PAPER_TRUE_FRICTION, n).scaled(0.8)
    return {"ppc_vgfeso": PPCParams(n_joints=n, mu0=0.51, mu_inf=0.005, l=4.0, rho1=1.1, rho2=1.1, k1=0.01,
                                    k2=40.0, omegaT=120.0, b0=1.0, R=2000.0, tL=0.5, friction=fr,
                                    torque_limit=300.0),
            "adrc": ADRCParams(n_joints=n, kp=400.0, kv=30.0, b0=1.0, omegaT=120.0, omega0=120.0, torque_limit=300.0),
            "pid": PIDParams(n_joints=n, kp=5000.0, ki=2000.0, kd=400.0, torque_limit=300.0)}


def bench_controller_steps(repeat: int = 5, number: int = 2000) -> list[tuple[str, int, float]]:
    """Microseconds per controller step for 2 and 6 joints (best of ``repeat``)."""
    from ..core.controllers import make_controller
    from ..core.params import paper_adrc_params, paper_pid_params, paper_ppc_params

    rows = []
    for n, params in ((2, {"ppc_vgfeso": paper_ppc_params(), "adrc": paper_adrc_params(),
                           "pid": paper_pid_params()}), (6, _six_joint_params())):
        q = [0.01 * (i + 1) for i in range(n)]
        zero = [0.0] * n
        for name, p in params.items():
            c = make_controller(name, p)
            k = [0]

            def one():
                k[0] += 1
                c.step(k[0] * 1e-3, q, zero, zero, zero)

            best = min(timeit.repeat(one, repeat=repeat, number=number)) / number
            rows.append((name, n, best * 1e6))
    return rows


def bench_paper_case() -> list[tuple[str, float, float]]:
    """Wall seconds of the 10 s paper case per controller, and of the plant alone."""
    from ..studies.paper_2link import run_paper_2link
    from ..studies.scenarios import PaperTwoLinkCase

    case = PaperTwoLinkCase()
    rows = []
    for name in KIND_ORDER:
        t0 = time.perf_counter()
        run_paper_2link(case, controllers=(name,))
        rows.append((name, time.perf_counter() - t0, case.duration))
    plant = case.make_plant()
    t0 = time.perf_counter()
    for _ in range(int(case.duration / case.sample_period)):
        plant.step((10.0, 5.0), case.sample_period)
    rows.append(("plant alone", time.perf_counter() - t0, case.duration))
    return rows


def bench_fmu_loop(fmu_dir="dist/fmus", duration: float = 10.0) -> list[dict]:
    """The paper case through FMUs per controller: wall time and its split per FMI call."""
    from collections import defaultdict

    from ..fmi import master as cosim
    from ..fmi.loops import cosimulate_case, ensure_fmus
    from ..studies.scenarios import PaperTwoLinkCase

    ensure_fmus(fmu_dir, joints=(2,))
    case = PaperTwoLinkCase(duration=duration)
    rows = []
    original = cosim.Cosimulation._call
    for name in KIND_ORDER:
        spent = defaultdict(float)

        def timed(self, inst, function, *args, _spent=spent, **kwargs):
            t0 = time.perf_counter()
            try:
                return original(self, inst, function, *args, **kwargs)
            finally:
                _spent[(inst.name, function)] += time.perf_counter() - t0

        cosim.Cosimulation._call = timed
        try:
            t0 = time.perf_counter()
            cosimulate_case(case, name, fmu_dir=fmu_dir)
            wall = time.perf_counter() - t0
        finally:
            cosim.Cosimulation._call = original
        steps = int(round(duration / case.sample_period))
        rows.append({"controller": name, "wall": wall, "steps": steps,
                     "controller_doStep": spent[("controller", "doStep")],
                     "plant_doStep": spent[("plant", "doStep")],
                     "get_set": sum(v for (f, fn), v in spent.items() if fn in ("getReal", "setReal")),
                     "other": wall - sum(spent[(f, "doStep")] for f in ("controller", "plant"))
                     - sum(v for (f, fn), v in spent.items() if fn in ("getReal", "setReal"))})
    return rows


def bench_elfin_fmu(fmu_dir="dist/fmus", case_number: int = 3) -> list[tuple[str, float, float]]:
    """Six-joint closed loop through FMUs (Elfin3 plant FMU): wall seconds per simulated second per controller."""
    from ..studies.elfin.cases import CONTROLLER_ORDER, elfin_case
    from ..studies.elfin.study import cosimulate_elfin_case

    case = elfin_case(case_number)
    rows = []
    for name in CONTROLLER_ORDER:
        t0 = time.perf_counter()
        cosimulate_elfin_case(case, name, fmu_dir=fmu_dir)
        rows.append((name, time.perf_counter() - t0, case.duration))
    return rows


def rss_mb() -> float:
    """This process's resident set size (MB), from /proc; the peak RSS where there is no /proc."""
    try:
        with open("/proc/self/status", encoding="ascii") as fh:
            for line in fh:
                if line.startswith("VmRSS:"):
                    return int(line.split()[1]) / 1024.0
    except OSError:
        pass
    import resource

    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def _temp_folders() -> int:
    """Extracted FMU folders (``pcvg_*``) in the master's extraction folder, this process's or not."""
    from ..fmi.master import extraction_root

    return sum(os.path.isdir(p) for p in glob.glob(os.path.join(extraction_root(), "pcvg_*")))


def bench_cycles(fmu_dir="dist/fmus", n: int = 1000, warmup: int = 20, block: int = 200,
                 steps: int = 10, report=print) -> dict:
    """``warmup`` + ``n`` cycles of: add a controller FMU (PPC-VGFESO, 2 joints) and the two-link plant FMU,
    connect them, run ``steps`` steps of 1 ms, close.  Returns the figures (and ``report``s them as it goes).

    Keys: ``rss_start``, ``rss_warm``, ``rss_end`` (MB), ``rss_blocks`` (MB after each ``block`` cycles),
    ``seconds_per_block``, ``folders_before``, ``folders_warm``, ``folders_after`` (``pcvg_*`` folders in
    the extraction folder, the temporary folder by default: these count other processes' too), ``held_after`` (this process's extracted folders
    still on disk: those kept until exit because modules were imported from them), ``cycles``.
    """
    from ..fmi import master as cosim
    from ..fmi.build import ensure_fmus
    from ..fmi.naming import fmu_file

    if n < 1 or warmup < 0 or block < 1:
        raise ValueError(f"n = {n}, warmup = {warmup}, block = {block}: need n >= 1, warmup >= 0, block >= 1")
    ensure_fmus(fmu_dir, kinds=("ppc_vgfeso",), joints=(2,), plants=("two_link",))
    controller = str(fmu_file(fmu_dir, "ppc_vgfeso", 2))
    plant = os.path.join(os.fspath(fmu_dir), "TwoLinkArm.fmu")
    stop = steps * 1e-3

    def cycle():
        with cosim.Cosimulation(1e-3) as sim:
            sim.add_fmu("controller", controller)
            sim.add_fmu("plant", plant)
            for i in (1, 2):
                sim.connect(f"plant.q[{i}]", f"controller.q[{i}]")
                sim.connect(f"controller.tau[{i}]", f"plant.tau[{i}]")
            sim.record(["plant.q[1]", "controller.tau[1]"])
            sim.run(stop)

    figures = {"cycles": n, "folders_before": _temp_folders(), "rss_start": rss_mb()}
    report(f"{n} cycles of controller + plant FMU ({os.path.basename(controller)}, TwoLinkArm.fmu), "
           f"{steps} steps each, after {warmup} warm-up cycles; extraction folder {cosim.extraction_root()}")
    report(f"start:         RSS {figures['rss_start']:8.1f} MB   pcvg_* folders {figures['folders_before']}")
    for _ in range(warmup):
        cycle()
    figures["rss_warm"], figures["folders_warm"] = rss_mb(), _temp_folders()
    report(f"after warm-up: RSS {figures['rss_warm']:8.1f} MB   pcvg_* folders {figures['folders_warm']}")
    figures["rss_blocks"], figures["seconds_per_block"] = [], []
    done, t0 = 0, time.perf_counter()
    while done < n:
        size = min(block, n - done)
        for _ in range(size):
            cycle()
        done += size
        seconds = time.perf_counter() - t0
        figures["rss_blocks"].append(rss_mb())
        figures["seconds_per_block"].append(seconds * block / size)
        report(f"cycle {done:6d}:  RSS {figures['rss_blocks'][-1]:8.1f} MB   {seconds:6.2f} s for {size} cycles"
               f"   pcvg_* folders {_temp_folders()}")
        t0 = time.perf_counter()
    held = cosim.extracted_folders()          # waits for the removals under way
    figures.update(rss_end=rss_mb(), folders_after=_temp_folders(), held_after=len(held))
    report(f"end:           RSS {figures['rss_end']:8.1f} MB   (+{figures['rss_end'] - figures['rss_warm']:.1f} MB "
           f"after warm-up, +{figures['rss_end'] - figures['rss_start']:.1f} MB from the start)")
    report(f"pcvg_* folders in the extraction folder: {figures['folders_before']} before, "
           f"{figures['folders_after']} after; {figures['held_after']} of this process kept until exit "
           "(modules were imported from them)")
    return figures


def main(fmu: bool = False, fmu_dir="dist/fmus", cycles: int | None = None) -> None:
    """Print the benchmarks; with ``cycles`` only the instantiate/close cycles of :func:`bench_cycles`."""
    if cycles is not None:
        bench_cycles(fmu_dir, cycles, report=lambda line: print(line, flush=True))
        return
    print("controller step (pure Python core), best of 5 x 2000 calls")
    print(f"{'controller':<12}{'joints':>7}{'us/step':>10}")
    for name, n, us in bench_controller_steps():
        print(f"{name:<12}{n:>7}{us:>10.2f}")
    print()
    print("paper two-link case, 10 s at 1 kHz (plant RK4, 50 us substeps), pure-Python loop incl. recording")
    print(f"{'run':<14}{'wall s':>8}{'x real time':>13}")
    py = {}
    for name, wall, sim in bench_paper_case():
        py[name] = wall
        print(f"{name:<14}{wall:>8.2f}{sim / wall:>13.2f}")
    if not fmu:
        return
    print()
    print("paper two-link case through FMUs (fmpy master, 1 ms communication step); per step in us")
    print(f"{'controller':<12}{'wall s':>8}{'x real':>8}{'vs python':>10}{'ctrl doStep':>13}{'plant doStep':>14}"
          f"{'get/set':>9}{'master':>8}")
    for r in bench_fmu_loop(fmu_dir):
        us = 1e6 / r["steps"]
        print(f"{r['controller']:<12}{r['wall']:>8.2f}{10.0 / r['wall']:>8.2f}{r['wall'] / py[r['controller']]:>10.2f}"
              f"{r['controller_doStep'] * us:>13.1f}{r['plant_doStep'] * us:>14.1f}{r['get_set'] * us:>9.1f}"
              f"{r['other'] * us:>8.1f}")
    print()
    print("six-joint Elfin3 closed loop through FMUs (Case 3, 1 ms communication step)")
    print(f"{'controller':<12}{'wall s':>8}{'sim s':>7}{'wall s per sim s':>18}")
    for name, wall, sim in bench_elfin_fmu(fmu_dir):
        print(f"{name:<12}{wall:>8.2f}{sim:>7.2f}{wall / sim:>18.2f}")


def _parse(argv=None):
    import argparse

    parser = argparse.ArgumentParser(prog="python -m pcvg_fmu.benchmarks.loops", description=__doc__.splitlines()[0])
    parser.add_argument("--fmu", action="store_true", help="also the closed loop through FMUs")
    parser.add_argument("--fmu-dir", default="dist/fmus", help="folder of the FMUs (built if missing)")
    parser.add_argument("--cycles", type=int, nargs="?", const=1000, default=None, metavar="N",
                        help="only N instantiate/close cycles of an FMU pair: RSS, folders, time (default N 1000)")
    return parser.parse_args(argv)


if __name__ == "__main__":
    _args = _parse()
    main(fmu=_args.fmu, fmu_dir=_args.fmu_dir, cycles=_args.cycles)
