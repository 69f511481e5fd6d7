"""``pcvg bench --plant FMU ...``: what a plant FMU costs, per doStep at 1 ms (in the C host, no Python in the
loop) and, for a native plant over the engine (its ``sources/`` hold ``arm_engine.c``), per dynamics call (forward
dynamics and one RK4 substep, timed in C from the FMU's own sources).  Figures only, never assertions."""
from __future__ import annotations

import tempfile
from pathlib import Path

from plant_models.native.bench import fmu_dynamics_speed

__all__ = ["bench_plant", "plant_dostep_us"]


def plant_dostep_us(fmu, work, steps: int = 20000, h: float = 1e-3) -> dict:
    """µs per doStep of the FMI 2 plant ``fmu`` at ``h`` in the C host (the fastest and the median of 5 blocks),
    at rest at the pose q_i = 0.3 + 0.1 i rad (gravity 0, zero torque: the cost does not depend on the state, but
    sin and cos are cheaper at 0)."""
    from ..fmi.native_host import compile_host, extract_fmu, run_host

    work = Path(work)
    plant = extract_fmu(fmu, work / "plant")
    if plant.fmi != 2:
        raise ValueError(f"{fmu}: an FMI {plant.fmi} FMU: the C host times FMI 2 FMUs (take the _fmi2 twin)")
    n = sum(1 for name in plant.vr if name.startswith("tau[") and plant.causality[name] == "input")
    if n == 0:
        raise ValueError(f"{fmu}: no inputs tau[i]: not a plant FMU of the arm contract")
    vrs = lambda base: " ".join(str(plant.vr[f"{base}[{i}]"]) for i in range(1, n + 1))  # noqa: E731
    ext = "tau_ext" if "tau_ext[1]" in plant.vr else "tau"
    lines = [f"controller_so {plant.so}", f"controller_guid {plant.guid}", f"controller_resources {plant.resources}",
             f"n {n}", f"h {h!r}", f"steps {int(steps)}", f"c_q {vrs('tau')}", f"c_qref {vrs(ext)}",
             f"c_dqref {vrs('tau')}", f"c_ddqref {vrs(ext)}", f"c_tau {vrs('q')}", "fixed " + " ".join(["0.0"] * 4 * n)]
    if "gravity" in plant.vr:
        lines.append(f"c_param {plant.vr['gravity']} 0.0")
    for i in range(1, n + 1):       # a pose away from 0, where sin and cos take their general path
        if f"q0[{i}]" in plant.vr:
            lines.append(f"c_param {plant.vr[f'q0[{i}]']} {0.3 + 0.1 * i!r}")
    config = work / "plant_time.cfg"
    config.write_text("\n".join(lines) + "\n", encoding="utf-8")
    out = run_host(compile_host(work), "time", config)
    return {"joints": n, "us_per_dostep": out["us_per_dostep"], "us_per_dostep_median": out["us_per_dostep_median"]}


def bench_plant(fmus, report=print) -> list[dict]:
    """Print and return, per plant FMU: µs per doStep at 1 ms and, for an arm over the engine, ns per dynamics call."""
    rows = []
    for fmu in fmus:
        row = {"fmu": str(fmu)}
        with tempfile.TemporaryDirectory(prefix="pcvg_bench_plant_") as tmp:
            row.update(plant_dostep_us(fmu, tmp))
            row.update(fmu_dynamics_speed(fmu, Path(tmp) / "dynamics"))
        rows.append(row)
        fd = row.get("fd_ns")
        rk4 = row.get("rk4_ns")
        report(f"{Path(fmu).name}: {row['joints']} joints, doStep at 1 ms {row['us_per_dostep_median']:.3g} us "
               f"(fastest {row['us_per_dostep']:.3g})"
               + (f", forward dynamics {fd / 1e3:.3g} us per call, RK4 substep {rk4 / 1e3:.3g} us" if fd else
                  ", dynamics per call: not an arm over the engine"))
    return rows
