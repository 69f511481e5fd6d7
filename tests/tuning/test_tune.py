"""`pcvg tune`: the executor (process pool, dask, FMUs reset between runs), the search space, the objective, the
paper case, bad input, and a third plant.

Budgets are small so the file runs in about half a minute on two busy cores once the session's ``fmu_dir``
is built.  The paper case is tuned on 4 s runs (start-up and the payload
step 2 -> 6 kg at 3 s) and compared with the paper's Section 4 set on the whole 10 s case.
"""
import argparse
import json
import math

import numpy as np
import pytest

from pcvg_fmu.core.params import flat_params, paper_friction_model, paper_ppc_params
from pcvg_fmu.references.trajectories import PaperTwoLinkReference
from pcvg_fmu.tuning import Executor, LoopSpec, de_settings, run_loop, search_space, tune
from pcvg_fmu.tuning.cli import add_parser, run
from pcvg_fmu.tuning.executor import loaded_loop
from pcvg_fmu.tuning.objective import PENALTY, Funnel, scale_b0
from pcvg_fmu.tuning.tuner import _evaluate_args, initial_population

#: Quiet two-link plant for the identification experiments: no disturbance, no payload step.
QUIET = {"disturbance_amplitude[1,1]": 0.0, "disturbance_amplitude[1,2]": 0.0, "disturbance_amplitude[2,2]": 0.0,
         "payload_step_time": 1e9}


def _paper_values(observer_start=1.0):
    values = flat_params(paper_ppc_params())
    values["observer_start"] = observer_start
    return values


def _args(*argv):
    parser = argparse.ArgumentParser(prog="pcvg")
    add_parser(parser.add_subparsers(dest="command"))
    return parser.parse_args(["tune", *argv])


@pytest.fixture(scope="module")
def two_link(fmu_dir):
    """(controller FMU, plant FMU): the native twins of the paper's two-link loop."""
    return str(fmu_dir / "PcvgPpcVgfeso2_fmi2.fmu"), str(fmu_dir / "TwoLinkArm_fmi2.fmu")


# ------------------------------------------------------------------------------ search space and settings
@pytest.mark.parametrize("budget, dim", [(1, 6), (12, 6), (200, 6), (400, 6), (50, 3), (7, 36)])
def test_de_settings_stay_within_the_budget(budget, dim):
    s = de_settings(budget, dim)
    assert s["members"] == max(5, s["popsize"] * dim)
    assert s["evaluations"] == s["members"] * (s["maxiter"] + 1)
    assert s["evaluations"] <= max(budget, s["members"])


@pytest.mark.parametrize("kind", ["ppc_vgfeso", "adrc", "pid"])
@pytest.mark.parametrize("per_joint", [False, True])
def test_search_space_round_trip(kind, per_joint):
    space = search_space(kind, 3, 1e-3, per_joint)
    assert space.dimension == (6 if kind == "ppc_vgfeso" else 3) * (3 if per_joint else 1)
    lo, hi = np.array(space.bounds).T
    x = lo + (hi - lo) * np.linspace(0.2, 0.8, space.dimension)
    b0, mu_inf = (0.4, 1.2, 9.0), (0.005,) * 3
    flat = space.to_flat(x, b0, mu_inf)
    assert np.allclose(space.from_flat(flat, b0, mu_inf), x)


def test_the_b0_margin_of_the_pid_scales_its_gains():
    flat = {"kp[1]": 300.0, "ki[1]": 30.0, "kd[1]": 3.0, "b0[1]": 2.0}
    assert scale_b0("pid", flat, 0.5) == {"kp[1]": 600.0, "ki[1]": 60.0, "kd[1]": 6.0, "b0[1]": 2.0}
    assert scale_b0("adrc", {"b0[1]": 2.0, "kp[1]": 1.0}, 0.7) == {"b0[1]": 1.4, "kp[1]": 1.0}


def test_the_adrc_search_may_go_below_the_paper_observer_bandwidth():
    """Issue 23: the ADRC's omega0 is not searched; with the paper's omega0 = omegaT = 120 rad/s as the start, a
    searched omegaT below 120 was an invalid set (omegaT >= omega0), so no observer slower than 120 rad/s could win.
    Now omega0 follows omegaT down (and only down), and every point of the box is a valid parameter set."""
    from pcvg_fmu.core.controllers.registry import default_params, params_from_flat
    from pcvg_fmu.tuning.objective import Criteria, Problem, follow_observer_ramp

    base = flat_params(default_params("adrc", 2))
    assert base["omega0[1]"] == base["omegaT[1]"] == 120.0 and base["tL[1]"] == 0.0
    space = search_space("adrc", 2, 1e-3)
    funnel = Funnel((0.51,) * 2, (0.005,) * 2, (4.0,) * 2, (1.1,) * 2, (1.1,) * 2)
    problem = Problem("adrc", LoopSpec("c.fmu", "p.fmu", 2), "paper", 1.0, tuple(sorted(base.items())), (0.5, 1.0),
                      funnel, (300.0, 200.0), space, Criteria(require_funnel=False), (0, 1))
    (lo_wc, _), (lo_z, _), (lo_w, hi_w) = space.bounds
    for w in np.linspace(lo_w, hi_w, 9):
        flat = problem.flat(np.array([lo_wc + 1.0, lo_z, w]))
        p = params_from_flat("adrc", 2, flat)                   # valid everywhere: no ParameterError
        assert p.omegaT == (10.0 ** w,) * 2 and p.omega0 == (min(120.0, 10.0 ** w),) * 2
    # the paper's start point itself (log10 of 120 read back as 119.99999999999996) is valid
    x0 = space.from_flat(base, (0.5, 1.0), funnel.mu_inf)
    params_from_flat("adrc", 2, problem.flat(x0))
    # a ramp the user gave (omega0 < omegaT) is kept where the search stays above it
    assert follow_observer_ramp({"omega0[1]": 20.0, "omegaT[1]": 300.0}) == {"omega0[1]": 20.0, "omegaT[1]": 300.0}


def test_initial_population_holds_the_start_point_and_is_seeded():
    bounds = [(0.0, 1.0), (-2.0, 2.0)]
    a = initial_population(bounds, [0.5, 0.0], 12, seed=3)
    assert a.shape == (12, 2) and np.array_equal(a[0], [0.5, 0.0])
    assert np.array_equal(a, initial_population(bounds, [0.5, 0.0], 12, seed=3))
    assert np.all((a >= [0.0, -2.0]) & (a <= [1.0, 2.0]))


def test_funnel_settling_time():
    f = Funnel((0.51,), (0.005,), (4.0,), (1.1,), (1.1,))
    assert f.settling_time == pytest.approx(math.log(20.0) / 4.0)


# ------------------------------------------------------------------------------ the executor
def test_executor_resets_the_fmus_between_runs(two_link):
    """Same parameters twice, another run between: identical rows; one instantiation; the plant's values of
    the run between are undone."""
    spec = LoopSpec(*two_link, 2)
    ref = PaperTwoLinkReference()
    a = _paper_values()
    b = dict(a, **{"k2[1]": 80.0, "k2[2]": 80.0})
    with loaded_loop(spec) as loop:
        first = loop.run(ref, a, {}, 0.6)
        other = loop.run(ref, b, {"m2": 3.0, "q0[1]": 0.4}, 0.6)
        again = loop.run(ref, a, {}, 0.6)
        assert loop.reset_mode == "fmu-state" and loop.loads == 1
    assert not np.array_equal(first.tau, other.tau)
    for name in ("t", "q", "q_ref", "tau"):
        assert np.array_equal(getattr(first, name), getattr(again, name)), name


def test_a_pythonfmu_pair_is_instantiated_again_for_each_run(fmu_dir):
    spec = LoopSpec(str(fmu_dir / "PcvgPpcVgfeso2.fmu"), str(fmu_dir / "TwoLinkArm.fmu"), 2)
    ref = PaperTwoLinkReference()
    with loaded_loop(spec) as loop:
        first = loop.run(ref, _paper_values(), {}, 0.1)
        loop.run(ref, dict(_paper_values(), **{"k2[1]": 80.0}), {}, 0.1)
        again = loop.run(ref, _paper_values(), {}, 0.1)
        assert loop.reset_mode == "re-instantiate" and loop.loads == 3
    assert np.array_equal(first.tau, again.tau) and np.array_equal(first.q, again.q)


def test_a_run_stops_when_its_monitor_says_so(two_link):
    seen = []

    def monitor(t, q, q_ref, tau):
        seen.append(len(t))
        return True

    run_ = run_loop(LoopSpec(*two_link, 2), PaperTwoLinkReference(), _paper_values(), {}, 1.0, monitor)
    assert run_.stopped_at == pytest.approx(0.249) and len(run_.t) == 250 and seen == [250]


# ------------------------------------------------------------------------------ bad input: exit 2 through run()
@pytest.mark.parametrize("argv, message", [
    (["--controller", "lqr"], "unknown controller 'lqr'"),
    (["--funnel", "0.1,0.2,4,1,1"], "mu_inf = 0.2 must be < mu0 = 0.1"),
    (["--funnel", "0.5,0.01,4,1"], "expected 5 numbers"),
    (["--funnel", "0.5,0.01,-4,1,1"], "l = -4: must be > 0"),
    (["--funnel", "0.5,x,4,1,1"], "expected numbers separated by commas"),
    (["--budget", "0"], "--budget 0: must be >= 1"),
    (["--set", "plant.no_such_parameter=1"], "TwoLinkArm_fmi2.fmu has no variable 'no_such_parameter'"),
    (["--payload", "2"], "--payload needs the plant parameter 'payload_mass'"),
    (["--reference", "0.1*sin(t);0.2*t;t"], "has 2 joints, reference --reference 0.1*sin(t);0.2*t;t has 3"),
    (["--duration", "0.5"], "the funnel settles at t_s = 0.749 s"),
])
def test_bad_input_exits_2_with_one_line(argv, message, two_link, tmp_path, capsys):
    base = {"--controller": "ppc_vgfeso", "--plant": two_link[1], "--reference": "paper",
            "--out": str(tmp_path / "tuned.json"), "--controller-fmu": two_link[0]}
    for k in range(0, len(argv), 2):
        base[argv[k]] = argv[k + 1]
    code = run(_args(*[x for kv in base.items() for x in kv]))
    err = capsys.readouterr().err
    assert code == 2 and message in err and err.startswith("pcvg: error: ") and err.count("\n") == 1
    assert not (tmp_path / "tuned.json").exists()


def test_a_plant_without_tau_and_q_exits_2(fmu_dir, tmp_path, capsys):
    code = run(_args("--controller", "pid", "--plant", str(fmu_dir / "PcvgPid2_fmi2.fmu"), "--reference", "paper",
                     "--out", str(tmp_path / "t.json")))
    assert code == 2 and "PcvgPid2_fmi2.fmu: the plant FMU has no inputs tau[i]" in capsys.readouterr().err


def test_an_error_outside_the_funnel_at_start_is_reported(two_link, tmp_path, capsys):
    code = run(_args("--controller", "ppc_vgfeso", "--plant", two_link[1], "--reference", "paper", "--funnel",
                     "0.1,0.01,4,1,1", "--out", str(tmp_path / "t.json"), "--controller-fmu", two_link[0]))
    err = capsys.readouterr().err
    assert code == 2 and "no admissible set exists" in err and "e = 0.5 rad" in err


# ------------------------------------------------------------------------------ friction identification
def test_friction_is_identified_on_the_quiet_two_link_plant(two_link):
    from pcvg_fmu.core.params import PAPER_TRUE_FRICTION
    from pcvg_fmu.tuning.plant import identify_b0, identify_friction_model, inspect_plant

    plant = inspect_plant(two_link[1], QUIET)
    b0 = identify_b0(plant, QUIET)
    assert b0["M_diag"] == pytest.approx([2.8609, 0.8481], rel=1e-3)
    with Executor(workers=2) as ex:
        rep = identify_friction_model(plant, QUIET, b0["M_diag"], ex, seed=0)
    for joint in rep["joints"]:
        assert joint["used"] and joint["r2"] > 0.999
        g = joint["gamma"]                      # the Coulomb and viscous terms of the plant's friction
        assert g[3] == pytest.approx(PAPER_TRUE_FRICTION[3], rel=0.02)
        assert g[5] == pytest.approx(PAPER_TRUE_FRICTION[5], rel=0.02)


# ------------------------------------------------------------------------------ the paper case
@pytest.fixture(scope="module")
def paper_tuning(two_link, tmp_path_factory):
    """`pcvg tune` on the two-link plant from the paper's Section 4 gains (the FMU's start values), with the
    paper's friction model given, on 4 s runs, budget 400, 2 workers."""
    d = tmp_path_factory.mktemp("tune")
    friction = d / "friction.json"
    friction.write_text(json.dumps(paper_friction_model(2).to_dict()))
    out = d / "tuned.json"
    code = run(_args("--controller", "ppc_vgfeso", "--plant", two_link[1], "--reference", "paper", "--duration", "4",
                     "--budget", "400", "--workers", "2", "--seed", "0", "--friction", str(friction),
                     "--controller-fmu", two_link[0], "--out", str(out), "--quiet"))
    return code, json.loads(out.read_text()), friction


@pytest.mark.slow
def test_paper_case_tuned_set_is_admissible(paper_tuning):
    code, tuned, _ = paper_tuning
    assert code == 0
    rep = tuned["report"]
    assert rep["admissible"] and [r["label"] for r in rep["winner"]["runs"]] == ["nominal", "b0 x 0.7", "b0 x 1.4"]
    assert all(r["admissible"] and all(r["checks"].values()) for r in rep["winner"]["runs"])
    assert rep["search"]["evaluations"] <= 400 and rep["reset_between_runs"] == "fmu-state"
    # the --start-values format: numbers by FMI name; the funnel is the user's, untouched
    c = tuned["controller"]
    assert all(isinstance(v, float) for v in c.values())
    assert (c["mu0[1]"], c["mu_inf[1]"], c["l[1]"], c["rho1[1]"], c["rho2[1]"]) == (0.51, 0.005, 4.0, 1.1, 1.1)
    assert c["observer_start"] == 1.0 and c["b0[1]"] == pytest.approx(1 / 2.8609, rel=1e-3)


@pytest.mark.slow
def test_paper_case_tuned_set_is_at_least_as_good_as_the_papers(paper_tuning, two_link):
    """On the whole 10 s paper case, in the tuner's scenarios (nominal, b0 x 0.7, x 1.4), the tuned set tracks
    at least as well as the paper's Section 4 set (its own b0 = 0.5, 1 and friction model)."""
    from pcvg_fmu.tuning.tuner import prepare

    _, tuned, friction = paper_tuning
    with Executor(workers=1) as ex:
        setup = prepare("ppc_vgfeso", two_link[1], "paper", executor=ex, friction=str(friction), duration=10.0,
                        controller_fmu=two_link[0])
    problem = setup.problem
    with Executor(workers=2) as ex:
        ours, papers = ex.map(_evaluate_args_flat, [(problem, tuned["controller"]), (problem, _paper_values())])
    assert ours.admissible and papers.admissible
    assert ours.objective <= papers.objective


def _evaluate_args_flat(args):
    problem, flat = args
    return problem.evaluate(flat, full=True)


# ------------------------------------------------------------------------------ dask against the process pool
@pytest.mark.slow
def test_dask_local_cluster_gives_the_process_pools_result(two_link):
    distributed = pytest.importorskip("dask.distributed", reason="install dask[distributed] (the test extra)")
    kw = dict(reference="paper", duration=1.5, budget=12, seed=5, friction=None, controller_fmu=two_link[0],
              controller_values={"b0[1]": 0.35, "b0[2]": 1.18}, bisect=False)
    pool = tune("ppc_vgfeso", two_link[1], workers=2, **kw)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        dask = tune("ppc_vgfeso", two_link[1], scheduler=cluster.scheduler_address, **kw)
    assert "dask.distributed" in dask.report["executor"] and "process pool" in pool.report["executor"]
    assert dask.controller == pool.controller
    assert dask.report["search"]["best_point"] == pool.report["search"]["best_point"]
    assert dask.report["winner"] == pool.report["winner"]


def test_parallel_evaluations_of_one_point_agree(two_link):
    """Each worker loads the pair once and resets it: the same candidate scores the same wherever it runs."""
    kw = dict(duration=1.5, budget=5, seed=1, friction=None, controller_fmu=two_link[0], bisect=False,
              controller_values={"b0[1]": 0.35, "b0[2]": 1.18})
    result = tune("ppc_vgfeso", two_link[1], "paper", workers=2, **kw)
    problem = result.problem
    x = np.array(result.report["search"]["start_point"])
    with Executor(workers=2) as ex:
        evals = ex.map(_evaluate_args, [(problem, x, True)] * 6)
    assert all(e.to_dict() == evals[0].to_dict() for e in evals)
    start = {k: v for k, v in result.report["start"].items() if k != "values"}
    assert evals[0].to_dict() == start


def test_no_admissible_set_is_reported_with_the_narrowest_mu_inf(two_link, tmp_path):
    """A funnel far too narrow for the plant (mu_inf = 1e-5 rad): no admissible set; the bisection says how wide
    a funnel the best candidates hold."""
    result = tune("ppc_vgfeso", two_link[1], "paper", workers=2, duration=1.5, budget=6, seed=0, friction=None,
                  funnel=(0.51, 1e-5, 4.0, 1.1, 1.1), controller_fmu=two_link[0],
                  controller_values={"b0[1]": 0.35, "b0[2]": 1.18})
    rep = result.report
    assert not result.admissible and rep["winner"]["score"] >= PENALTY
    assert "no admissible set found for the funnel mu_inf = 1e-05" in rep["verdict"]
    bis = rep["mu_inf_bisection"]
    assert bis["tried"][0][0] == pytest.approx(0.9 * 0.51)
    if bis["narrowest_mu_inf"] is not None:
        assert 1e-5 < bis["narrowest_mu_inf"] <= 0.9 * 0.51


# ------------------------------------------------------------------------------ a third plant
def test_third_plant_elfin3_without_rotor_inertia_tracks_within_0_01_rad(fmu_dir):
    """The Elfin3 FMU with no reflected rotor inertia and 1 kg at the tool (its link masses are not FMU
    parameters): M_66 drops from ~0.05 to 0.0007 kg m^2.  Tuned on Case 1's joint reference in absolute
    angles, fed straight from the plant (no offset), without friction model; every joint within 0.01 rad
    after 1 s, in every scenario."""
    plant = str(fmu_dir / "Elfin3Arm_fmi2.fmu")
    values = {f"rotor_inertia[{i}]": 0.0 for i in range(1, 7)}
    values["payload_mass"] = 1.0
    result = tune("ppc_vgfeso", plant, "elfin-case-1", workers=2, duration=3.0, budget=30, seed=0, friction=None,
                  controller_fmu=str(fmu_dir / "PcvgPpcVgfeso6_fmi2.fmu"), plant_values=values, payloads=(0.0, 2.0))
    assert result.admissible, result.report.get("verdict")
    assert max(result.report["b0"]["b0"]) > 1000                 # joint 6: 1/M_66, no rotor inertia
    from pcvg_fmu.studies.elfin.cases import elfin_case

    spec = result.problem.loop
    for label, pv in (("nominal", values), ("2 kg", dict(values, payload_mass=2.0))):
        res = run_loop(spec, elfin_case(1).reference(), result.controller, pv, 3.0)
        e = np.abs(res.q - res.q_ref)[res.t >= 1.0]
        assert e.max() < 0.01, (label, e.max(axis=0))
