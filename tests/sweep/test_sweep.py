"""`pcvg sweep`: the axes and designs, what a sample sets on the FMUs, the runs against direct runs, the
one-step delay of loop_delay = 1, resuming an interrupted table, the process pool against a dask cluster,
and the maps."""
import argparse
import csv
import json
import math

import numpy as np
import pytest

from pcvg_fmu.io import InputError
from pcvg_fmu.sweep import design_points, parse_axes, parse_axis, plan_sweep, read_table, run_sweep
from pcvg_fmu.sweep.cli import add_parser, run
from pcvg_fmu.sweep.design import apply_point
from pcvg_fmu.sweep.maps import cells
from pcvg_fmu.sweep.runner import TABLE, run_task


# ------------------------------------------------------------------------------ axes and designs
@pytest.mark.parametrize("text, why", [
    ("payload", "expected NAME=LO:HI"),
    ("mass=0:1", "unknown axis 'mass'"),
    ("payload=-1:2", "-1 is not a payload"),
    ("payload=3:1", "ends below its start"),
    ("b0_scale=0:2", "0 is not a factor > 0"),
    ("loop_delay=0:1", "listed values"),
    ("loop_delay=0,2", "2 is not 0 or 1"),
    ("fric_scale=0.5:x", "'x' is not a number"),
    ("q0=nan", "is not finite"),
])
def test_bad_axes_are_named(text, why):
    with pytest.raises(InputError, match=why):
        parse_axis(text)


def test_an_axis_given_twice_is_an_error():
    with pytest.raises(InputError, match="payload given more than once"):
        parse_axes(["payload=0:1", "payload=2:3"])


def test_grid_is_the_product_of_the_axes():
    axes = parse_axes(["payload=0:8", "loop_delay=0,1", "fric_scale=1"])
    pts = design_points(axes, 5, "grid")
    assert len(pts) == 5 * 2 * 1
    assert sorted({p["payload"] for p in pts}) == [0.0, 2.0, 4.0, 6.0, 8.0]
    assert {p["loop_delay"] for p in pts} == {0.0, 1.0} and {p["fric_scale"] for p in pts} == {1.0}


def test_lhs_is_seeded_and_stratified():
    axes = parse_axes(["payload=0:8", "b0_scale=0.5:2", "loop_delay=0,1"])
    a = design_points(axes, 20, "lhs", seed=3)
    assert a == design_points(axes, 20, "lhs", seed=3)
    assert a != design_points(axes, 20, "lhs", seed=4)
    strata = sorted(int(p["payload"] / 8 * 20) for p in a)       # one sample in each twentieth of the range
    assert strata == list(range(20))
    assert sum(p["loop_delay"] for p in a) == 10                  # listed values by equal shares


def test_a_sample_sets_what_its_axes_name():
    plant = {"m2": 2.0, "m2_after_step": 6.0, "friction_coulomb[1]": 2.5, "friction_coulomb_rate[1]": 1000.0,
             "friction_viscous[1]": 3.0, "disturbance_amplitude[1,1]": 0.2, "q0[1]": 0.5, "q0[2]": 0.5}
    ctrl = {"b0[1]": 0.5, "b0[2]": 1.0, "k2[1]": 40.0, "k2[2]": 40.0}
    c, p, order = apply_point({"payload": 3.0, "fric_scale": 2.0, "disturbance": 0.5, "q0_offset": -0.1,
                               "b0_scale": 1.4, "loop_delay": 1.0, "controller.k2": 7.0}, "ppc_vgfeso", ctrl, plant)
    assert p["m2_after_step"] == 5.0                              # m2 + payload
    assert p["friction_coulomb[1]"] == 5.0 and p["friction_viscous[1]"] == 6.0
    assert "friction_coulomb_rate[1]" not in p                    # shape rates stay
    assert p["disturbance_amplitude[1,1]"] == 0.1 and p["q0[1]"] == p["q0[2]"] == 0.4
    assert c == {"b0[1]": 0.5 * 1.4, "b0[2]": 1.4, "k2[1]": 7.0, "k2[2]": 7.0}
    assert order == "jacobi"
    c, _, _ = apply_point({"b0_scale": 2.0}, "pid", {"kp[1]": 10.0, "ki[1]": 4.0, "kd[1]": 1.0}, plant)
    assert c == {"kp[1]": 5.0, "ki[1]": 2.0, "kd[1]": 0.5}        # PID gains are J = 1/b0 times normalised ones
    with pytest.raises(InputError, match="no disturbance_amplitude"):
        apply_point({"disturbance": 1.0}, "pid", {}, {"m1": 1.0})


# ------------------------------------------------------------------------------ runs
@pytest.fixture(scope="module")
def plant_fmu(fmu_dir):
    return str(fmu_dir / "TwoLinkArm_fmi2.fmu")


def _plan(fmu_dir, plant_fmu, axes, samples=2, design="grid", controllers=("ppc_vgfeso", "adrc", "pid"), **kw):
    kw.setdefault("duration", 1.0)
    return plan_sweep(controllers, parse_axes(axes), samples=samples, design=design, plant_fmu=plant_fmu,
                      fmu_dir=fmu_dir, **kw)


def test_a_table_row_is_the_direct_run(fmu_dir, plant_fmu, tmp_path):
    """Each row's metrics are those of the same loop run directly in this process."""
    from pcvg_fmu.references.trajectories import PaperTwoLinkReference
    from pcvg_fmu.tuning import run_loop
    from pcvg_fmu.tuning.objective import Funnel, run_metrics

    plan = _plan(fmu_dir, plant_fmu, ["fric_scale=0.5:2", "b0_scale=0.8,1.2"])
    res = run_sweep(plan, tmp_path / "s", workers=2, maps=False)
    assert len(res.rows) == plan.runs == 4 * 3
    row = next(r for r in res.rows if r["controller"] == "adrc" and float(r["fric_scale"]) == 2.0
               and float(r["b0_scale"]) == 1.2)
    from pcvg_fmu.tuning import LoopSpec

    ctrl = str(fmu_dir / "PcvgAdrc2_fmi2.fmu")
    from pcvg_fmu.tuning.tuner import _controller_start_values

    base = _controller_start_values(ctrl, "adrc", 2)
    cvals = {**base, "b0[1]": base["b0[1]"] * 1.2, "b0[2]": base["b0[2]"] * 1.2}
    pvals = {f"friction_{k}[{i}]": v * 2.0 for i in (1, 2) for k, v in
             (("stiction", 0.5), ("coulomb", 2.5), ("viscous", 3.0))}
    direct = run_loop(LoopSpec(ctrl, plant_fmu, 2), PaperTwoLinkReference(), cvals, pvals, 1.0)
    fun = Funnel(**{k: tuple(v) for k, v in plan.funnel.items()})
    m = run_metrics(direct, fun, (300.0, 200.0), (0, 1), fun.settling_time, 1.0, True)
    assert float(row["inside"]) == min(j["fraction_inside_funnel"] for j in m.joints)
    assert float(row["max_error[2]"]) == m.joints[1]["max_abs_error_after_settling"]
    assert row["order"] == "gauss-seidel" and row["error"] == ""


def test_loop_delay_one_is_the_jacobi_order_and_loses_the_paper_funnel(fmu_dir, plant_fmu, tmp_path):
    """With one communication step of delay the paper's gains leave the funnel (issue 11's table: ~25 % inside);
    without it they hold it."""
    plan = _plan(fmu_dir, plant_fmu, ["loop_delay=0,1"], controllers=("ppc_vgfeso",), duration=10.0)
    rows = run_sweep(plan, tmp_path / "s", workers=1, maps=False).rows
    by = {r["order"]: r for r in rows}
    assert set(by) == {"gauss-seidel", "jacobi"}
    assert by["gauss-seidel"]["holds"] == "1" and float(by["gauss-seidel"]["inside"]) == 1.0
    assert by["jacobi"]["holds"] == "0" and float(by["jacobi"]["inside"]) < 0.6


def test_an_interrupted_sweep_resumes_from_its_table(fmu_dir, plant_fmu, tmp_path):
    plan = _plan(fmu_dir, plant_fmu, ["payload=0:8", "disturbance=0:3"], samples=3, design="lhs", seed=2)
    full = run_sweep(plan, tmp_path / "a", workers=2, maps=False)
    whole = (tmp_path / "a" / TABLE).read_text()
    out = tmp_path / "b"
    out.mkdir()
    (out / "sweep.json").write_text((tmp_path / "a" / "sweep.json").read_text())
    lines = whole.splitlines(keepends=True)
    (out / TABLE).write_text("".join(lines[:5]) + lines[5][:17])  # 4 rows, then a half-written one
    again = run_sweep(plan, out, workers=2, maps=False)
    assert again.summary["ran_now"] == plan.runs - 4
    assert (out / TABLE).read_text() == whole
    assert again.rows == full.rows
    assert run_sweep(plan, out, workers=1, maps=False).summary["ran_now"] == 0


def test_a_folder_of_another_sweep_is_not_overwritten(fmu_dir, plant_fmu, tmp_path):
    run_sweep(_plan(fmu_dir, plant_fmu, ["payload=0:8"], controllers=("pid",)), tmp_path, workers=1, maps=False)
    before = (tmp_path / TABLE).read_text()
    other = _plan(fmu_dir, plant_fmu, ["payload=0:4"], controllers=("pid",))
    with pytest.raises(InputError, match="holds another sweep.*axes"):
        run_sweep(other, tmp_path, workers=1, maps=False)
    assert (tmp_path / TABLE).read_text() == before
    assert run_sweep(other, tmp_path, workers=1, maps=False, restart=True).summary["ran_now"] == 2


@pytest.mark.slow
def test_process_pool_and_dask_cluster_give_identical_tables(fmu_dir, plant_fmu, tmp_path):
    distributed = pytest.importorskip("dask.distributed")
    plan = _plan(fmu_dir, plant_fmu, ["payload=0:8", "fric_scale=0.5:2", "loop_delay=0,1"], samples=6,
                 design="lhs", seed=11)
    pool = run_sweep(plan, tmp_path / "pool", workers=2, maps=False)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cl:
        dask = run_sweep(plan, tmp_path / "dask", scheduler=cl.scheduler_address, maps=False)
    assert "dask.distributed" in dask.summary["executor"]
    assert (tmp_path / "pool" / TABLE).read_bytes() == (tmp_path / "dask" / TABLE).read_bytes()


def test_a_run_that_cannot_start_is_a_row_with_its_reason(fmu_dir, plant_fmu):
    from pcvg_fmu.tuning import LoopSpec

    spec = LoopSpec(str(fmu_dir / "PcvgPid2_fmi2.fmu"), plant_fmu, 2)
    funnel = {"mu0": [0.51] * 2, "mu_inf": [0.005] * 2, "l": [4.0] * 2, "rho1": [1.1] * 2, "rho2": [1.1] * 2}
    row = run_task((0, 0, "pid", "gauss-seidel", spec, "paper", 0.5, {"kp[1]": -1.0}, {}, funnel,
                    (300.0, 200.0), (0, 1)))
    assert row["completed"] == 0 and row["holds"] == 0 and "kp" in row["error"]


# ------------------------------------------------------------------------------ maps and the command
def test_cells_average_inside_and_keep_the_worst_error():
    rows = [{"a": "0", "b": "0", "inside": "1.0", "max_error": "0.001"},
            {"a": "0", "b": "0", "inside": "0.5", "max_error": "0.004"},
            {"a": "1", "b": "0", "inside": "0.25", "max_error": "nan"},
            {"a": "1", "b": "2", "inside": "1.0", "max_error": "0.002"}]
    ca, cb, mean, worst, count = cells(rows, "a", "b", "grid")
    assert ca.tolist() == [0.0, 1.0] and cb.tolist() == [0.0, 2.0]
    assert mean[0, 0] == 0.75 and mean[0, 1] == 0.25 and math.isnan(mean[1, 0]) and mean[1, 1] == 1.0
    assert worst[0, 0] == 0.004 and math.isinf(worst[0, 1]) and count.tolist() == [[2, 1], [0, 1]]


def test_the_maps_name_units_and_their_titles_fit(tmp_path, monkeypatch):
    """map_*_error.png's title was clipped and ``payload`` had no unit."""
    import types

    from pcvg_fmu.sweep import maps

    figures = []
    monkeypatch.setattr(maps, "_save", lambda plt, fig, path: figures.append((path.name, fig)) or path)
    rows = [{"controller": k, "payload": str(p), "fric_scale": str(f), "inside": "1.0", "max_error": "0.001"}
            for k in ("ppc_vgfeso", "pid") for p in (0, 4, 8) for f in (0.5, 2.0)]
    plan = types.SimpleNamespace(design="grid", controllers=("ppc_vgfeso", "pid"),
                                 axes=("payload=0:8", "fric_scale=0.5:2"))
    maps.plot_maps(rows, plan, tmp_path)
    assert [n for n, _ in figures] == ["map_ppc_vgfeso.png", "map_ppc_vgfeso_error.png", "map_pid.png",
                                       "map_pid_error.png", "map_compare.png"]
    for name, fig in figures:
        renderer = fig.canvas.get_renderer()
        box, page = fig._suptitle.get_window_extent(renderer), fig.bbox
        assert page.x0 <= box.x0 and box.x1 <= page.x1 and box.y1 <= page.y1, name
        labels = [ax.get_xlabel() for ax in fig.axes if ax.get_visible()] + [ax.get_ylabel() for ax in fig.axes]
        assert "payload (kg)" in labels and "fric_scale (\u00d7 nominal)" in labels, (name, labels)
    assert "worst run" in dict(figures)["map_pid_error.png"]._suptitle.get_text()
    assert "mean" in dict(figures)["map_pid.png"]._suptitle.get_text()


def _args(*argv):
    parser = argparse.ArgumentParser(prog="pcvg")
    add_parser(parser.add_subparsers(dest="command"))
    return parser.parse_args(["sweep", *argv])


def test_the_command_writes_table_maps_and_summary(fmu_dir, plant_fmu, tmp_path, capsys):
    import matplotlib.image

    out = tmp_path / "sweep"
    code = run(_args("--vary", "payload=0:8", "fric_scale=0.5:2", "--samples", "2", "--design", "grid",
                     "--duration", "1", "--plant", plant_fmu, "--fmu-dir", str(fmu_dir), "--workers", "2",
                     "--out", str(out), "--quiet"))
    assert code == 0
    text = capsys.readouterr().out
    assert "12 runs in" in text and "per run" in text
    header, rows = read_table(out / TABLE)
    assert header[:5] == ["run", "sample", "controller", "payload", "fric_scale"] and len(rows) == 12
    maps = ("map_ppc_vgfeso.png", "map_adrc.png", "map_pid.png", "map_compare.png", "map_pid_error.png")
    for name in maps:
        img = matplotlib.image.imread(out / name)
        assert img.shape[0] > 200 and img.shape[1] > 400
    summary = json.loads((out / "sweep.json").read_text())
    assert summary["status"] == "done" and summary["summary"]["runs"] == 12
    with open(out / TABLE, newline="") as fh:
        assert len(list(csv.reader(fh))) == 13


@pytest.mark.parametrize("argv, why", [
    (["--vary", "mass=0:1"], "unknown axis"),
    (["--vary", "payload=0:1", "--controllers", "lqr"], "lqr"),
    (["--vary", "payload=0:1", "--samples", "0"], "--samples 0"),
    (["--vary", "payload=0:1", "--workers", "0"], "--workers 0"),
    (["--vary", "disturbance=0:1", "--plant", "missing.fmu"], "missing.fmu"),
])
def test_bad_input_is_one_line_and_exit_2(argv, why, fmu_dir, tmp_path, capsys):
    code = run(_args(*argv, "--fmu-dir", str(fmu_dir), "--out", str(tmp_path / "o"), "--quiet"))
    err = capsys.readouterr().err
    assert code == 2 and why in err and err.count("\n") == 1


def test_samples_a_failed_run_did_not_reach_count_as_outside():
    """A run that stopped on an FMU error after a quarter of its samples is inside for at most a quarter of
    them, never holds the funnel, and its message stays on one line of the table."""
    from pcvg_fmu.sweep.runner import _metrics
    from pcvg_fmu.tuning.objective import RunResult

    joint = {"fraction_inside_funnel": 1.0, "max_abs_error_after_settling": 1e-3, "rms_error_after_settling": 1e-4,
             "max_error_over_bound": 0.5, "fraction_saturated": 0.0}
    m = RunResult("x", False, 1.0, 1e-4, {"completed": False, "funnel_held": True}, [joint, joint],
                  error="doStep failed\nat t = 1")
    row = _metrics(m, (0, 1), 2, 0.25)
    assert row["inside"] == 0.25 and row["inside[2]"] == 0.25 and row["holds"] == 0 and row["completed"] == 0
    assert row["error"] == "doStep failed at t = 1"


def test_a_failed_run_marks_its_cell_whatever_the_order():
    rows = [{"a": "0", "b": "0", "inside": "1.0", "max_error": "0.001"},
            {"a": "0", "b": "0", "inside": "0.0", "max_error": "nan"}]
    for order in (rows, rows[::-1]):
        _, _, _, worst, _ = cells(order, "a", "b", "grid")
        assert math.isinf(worst[0, 0])
