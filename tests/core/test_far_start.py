"""Issue 19, item 3: a start far from the reference (docs/equations.md 5b, ``start_mode``).

The case: the two-link plant with q0[1] = -1 rad, the reference 0.5 + 0.1 sin(pi t) on both joints, 3 s at 1 ms,
controller then plant (Gauss-Seidel): |e1(0)| = 1.5 rad, far outside the start funnel rho mu0 = 0.561.  With the
paper's start (``start_mode = 0``) the law sits at +-300 N m for the whole run and never enters its funnel; with
the start-up shift (the default) the error is inside its stated funnel from the first sample on, the torque never
reaches its limit, and |e| < 0.01 rad from t = 1 s on -- in the Python core loop, the pythonfmu FMU and its native
FMI 2 twin (the FMI 3 twin gives the FMI 2 twin's torques bit for bit on the same inputs).
"""
import hashlib
import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from pcvg_fmu.core.controllers.registry import default_params, make_controller
from pcvg_fmu.core.params import ParameterError, flat_params
from pcvg_fmu.references.trajectories import ExpressionReference
from pcvg_fmu.simulation import run_closed_loop

REFERENCE = "0.5+0.1*sin(pi*t)"
Q0 = (-1.0, 0.5)
DURATION = 3.0
#: What the case must show.
MAX_MS_AT_LIMIT = 50
SETTLED_BY, SETTLED_TO = 1.0, 0.01


def _reference(n=2):
    return ExpressionReference([REFERENCE] * n)


def _far_params(kind="ppc_vgfeso", **over):
    """The FMUs' start values (observer_start = 1: absolute angles), with overrides."""
    return replace(default_params(kind, 2), observer_start=1.0, **over)


def _python_far(kind="ppc_vgfeso", duration=DURATION, **over):
    from plant_models.two_link import TwoLinkArm, TwoLinkParams

    return run_closed_loop(make_controller(kind, _far_params(kind, **over)), TwoLinkArm(TwoLinkParams(), q0=list(Q0)),
                           _reference(), duration)


def _fmu_far(fmu_dir, kind="ppc_vgfeso", suffix="", duration=DURATION, **over):
    from pcvg_fmu.fmi.loops import LoopConfig, cosimulate_closed_loop

    ident = {"ppc_vgfeso": "PcvgPpcVgfeso2", "ppc_vgfeso_as": "PcvgPpcVgfesoAs2"}[kind]
    ctrl, plant = Path(fmu_dir) / f"{ident}{suffix}.fmu", Path(fmu_dir) / f"TwoLinkArm{suffix}.fmu"
    if not ctrl.exists():
        pytest.skip("no native FMUs (no C compiler when they were built)")
    values = {k: v for k, v in flat_params(_far_params(kind, **over)).items()}
    return cosimulate_closed_loop(LoopConfig(ctrl, plant, _reference(), duration, 1e-3, controller_params=values,
                                             plant_params={"q0[1]": Q0[0], "q0[2]": Q0[1]}))


def _figures(data, n=2):
    """Per joint: (share of samples inside the stated funnel, ms at the torque limit, max |e| from 1 s, final e)."""
    t = data["time"]
    out = []
    for i in range(1, n + 1):
        e = data[f"q[{i}]"] - data[f"q_ref[{i}]"]
        inside = (data[f"e_lower[{i}]"] < e) & (e < data[f"e_upper[{i}]"])
        assert np.array_equal(inside, data[f"inside[{i}]"] != 0)      # the output says what the bounds say
        out.append((inside.mean(), int(round(np.sum(data[f"saturated[{i}]"] != 0) * 1e-3 * 1e3)),
                    float(np.abs(e[t >= SETTLED_BY - 1e-9]).max()), float(e[-1])))
    return out


def _assert_holds(data, n=2):
    for i, (inside, ms, settled, final) in enumerate(_figures(data, n), start=1):
        assert inside == 1.0, (i, inside)
        assert ms <= MAX_MS_AT_LIMIT, (i, ms)
        assert settled < SETTLED_TO, (i, settled)


# ------------------------------------------------------------------ the far case
@pytest.mark.parametrize("kind", ["ppc_vgfeso", "ppc_vgfeso_as"])
def test_far_start_python_core(kind):
    res = _python_far(kind)
    d = res.data
    _assert_holds(d)
    # joint 1 got the offset e0 - centre = -1.5 rad (a symmetric funnel: centre 0); joint 2 (e0 = 0) none
    assert d["start_offset[1]"][0] == pytest.approx(-1.5) and not d["start_offset[2]"].any()
    t = d["time"]
    assert not d["start_offset[1]"][t >= 0.8].any()                 # T = start_time_min = 0.8 s here, then 0
    assert np.all(np.diff(np.abs(d["start_offset[1]"])) <= 0)       # the offset only fades
    assert d["e_upper[1]"][0] == pytest.approx(0.561 - 1.5) and d["e_lower[1]"][0] == pytest.approx(-0.561 - 1.5)


def test_far_start_fails_with_the_papers_start():
    """The case is a real one: without the shift (start_mode = 0) the law saturates for seconds, outside its funnel."""
    figures = _figures(_python_far(start_mode=0.0).data)
    assert figures[0][0] < 0.2 and figures[0][1] > 2000 and figures[0][2] > 0.1


@pytest.mark.parametrize("suffix", ["", "_fmi2"])
@pytest.mark.parametrize("kind", ["ppc_vgfeso", "ppc_vgfeso_as"])
def test_far_start_fmus(fmu_dir, kind, suffix):
    fmu = _fmu_far(fmu_dir, kind, suffix)
    _assert_holds(fmu.data)
    python = _python_far(kind)
    assert len(fmu.data) == len(python.data)
    for base in ("tau", "start_offset", "e_upper", "e_lower"):
        for i in (1, 2):
            np.testing.assert_allclose(fmu.data[f"{base}[{i}]"], python.data[f"{base}[{i}]"], rtol=0, atol=1e-9)


def test_far_start_fmi3_twin_gives_the_fmi2_torques(fmu_dir):
    """The FMI 3 twin fed the FMI 2 loop's inputs gives its torques and start offsets bit for bit."""
    from fmpy import extract, read_model_description
    from fmpy.fmi3 import FMU3Slave

    path = Path(fmu_dir) / "PcvgPpcVgfeso2_fmi3.fmu"
    if not path.exists():
        pytest.skip("no native FMUs")
    loop = _fmu_far(fmu_dir, suffix="_fmi2", duration=1.0).data
    md = read_model_description(str(path))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    s = FMU3Slave(guid=md.instantiationToken, unzipDirectory=extract(str(path)),
                  modelIdentifier=md.coSimulation.modelIdentifier, instanceName="far")
    s.instantiate()
    s.enterInitializationMode(startTime=0.0)
    s.exitInitializationMode()
    tau, offset = [], []
    for k in range(len(loop)):
        for base in ("q", "q_ref", "dq_ref", "ddq_ref"):
            s.setFloat64([vr[base]], [float(loop[f"{base}[1]"][k]), float(loop[f"{base}[2]"][k])])
        s.doStep(k * 1e-3, 1e-3)
        tau.append(s.getFloat64([vr["tau"]], nValues=2))
        offset.append(s.getFloat64([vr["start_offset"]], nValues=2))
    s.terminate()
    s.freeInstance()
    assert np.array_equal(np.array(tau), np.column_stack([loop["tau[1]"], loop["tau[2]"]]))
    assert np.array_equal(np.array(offset), np.column_stack([loop["start_offset[1]"], loop["start_offset[2]"]]))


def test_far_start_with_loop_delay_one_in_a_parallel_loop():
    """loop_delay = 1 with the plant a sample late: the start is taken at t_p = t + Ts and the shift evaluated there."""
    from plant_models.two_link import TwoLinkArm, TwoLinkParams

    class Late:
        def __init__(self, plant):
            self.plant, self.last = plant, [0.0, 0.0]

        q = property(lambda self: self.plant.q)
        dq = property(lambda self: self.plant.dq)

        def step(self, tau, dt):
            self.plant.step(self.last, dt)
            self.last = list(tau)

    c = make_controller("ppc_vgfeso", _far_params(loop_delay=1.0))
    res = run_closed_loop(c, Late(TwoLinkArm(TwoLinkParams(), q0=list(Q0))), _reference(), DURATION)
    assert c.start[0] == 1e-3                                        # the law's first time is t_p = 0 + 1 Ts
    d = res.data
    # the law's e (the prediction's) is inside the stated funnel at every sample; the measured one settles
    assert d["inside[1]"].all() and d["inside[2]"].all()
    ms = [int(np.sum(d[f"saturated[{i}]"] != 0)) for i in (1, 2)]
    assert max(ms) <= MAX_MS_AT_LIMIT
    t = d["time"]
    assert np.abs((d["q[1]"] - d["q_ref[1]"])[t >= 1.0]).max() < SETTLED_TO


# ------------------------------------------------------------------ six joints
def test_six_joint_far_start(fmu_dir):
    """Elfin3 Case 1 (Case 1's gains, reference and plant) with joint 2 starting 1 rad further off (e0 = 1.0175 rad
    against a start funnel of 0.0275 rad): native FMI 2 twins and the pythonfmu FMUs."""
    import dataclasses

    from pcvg_fmu.fmi.loops import LoopConfig, cosimulate_closed_loop
    from pcvg_fmu.studies.elfin import elfin_case, elfin_controller_params

    case = dataclasses.replace(elfin_case(1), duration=DURATION)
    params = elfin_controller_params()["ppc_vgfeso"]
    plant = case.plant_params()
    plant["q0[2]"] += 1.0
    results = {}
    for suffix in ("_fmi2", ""):
        ctrl = Path(fmu_dir) / f"PcvgPpcVgfeso6{suffix}.fmu"
        if not ctrl.exists():
            continue
        for mode in (1.0, 0.0) if suffix == "_fmi2" else (1.0,):
            res = cosimulate_closed_loop(LoopConfig(ctrl, Path(fmu_dir) / f"Elfin3Arm{suffix}.fmu",
                                                    case.controller_reference(), case.duration, 1e-3,
                                                    controller_params=flat_params(replace(params, start_mode=mode)),
                                                    plant_params=plant))
            results[suffix, mode] = res.data
    for (suffix, mode), d in results.items():
        figures = _figures(d, 6)
        if mode:
            _assert_holds(d, 6)
            assert d["start_offset[2]"][0] == pytest.approx(1.0175) and not d["start_offset[3]"].any()
        else:                                            # the paper's start: joint 2 at its limit nearly throughout
            assert figures[1][0] < 0.1 and figures[1][1] > 2000


# ------------------------------------------------------------------ the paper's start is untouched
def _digest(data, names):
    return hashlib.sha256(b"".join(np.ascontiguousarray(data[c]).tobytes() for c in names)).hexdigest()


_COLUMNS = [f"{b}[{i}]" for b in ("tau", "q", "x3_hat", "z", "e_upper") for i in (1, 2)]
#: Written by the core of commit 539736e (before the start-up shift existed): the paper's Section 4 case over 1 s
#: (both kinds give the same: nothing saturates), and the far case over 0.5 s under the paper's start.
BEFORE = {"paper": "878e32c512b9c717b9af29d4028e45882ac1aa974c633a0602986dc95ea36c73",
          ("ppc_vgfeso", 0): "e57587c1492c6ba1b3a903b5b15a83195b0bfb567d8d3dffb7e1faf231e22a16",
          ("ppc_vgfeso", 1): "b770c59e2a1f9eeee726b597fa5dbb1ce21f379c417936a0702ecae90c5fecbd",
          ("ppc_vgfeso_as", 0): "92db0b738eaead4a093a5e157b12470f2a896697128ae0b622d3727ba5be2bd2",
          ("ppc_vgfeso_as", 1): "9a9a52dc2a71b39318aac6a07eb57558c2d3e20766e9280976ee20e822845882"}


@pytest.mark.parametrize("kind", ["ppc_vgfeso", "ppc_vgfeso_as"])
def test_the_papers_case_is_bit_for_bit_the_law_before(kind):
    """e(0) = 0.5 is 89 % of the half-width (< START_MARGIN): no offset, the same bits as before the change."""
    from pcvg_fmu.studies.scenarios import PaperTwoLinkCase

    case = PaperTwoLinkCase()
    params = case.controller_params().get(kind) or default_params(kind, 2)
    runs = [run_closed_loop(make_controller(kind, replace(params, start_mode=m)), case.make_plant(), case.reference(),
                            1.0).data for m in (1.0, 0.0)]
    assert params.start_mode == 1.0 and not runs[0]["start_offset[1]"].any() and not runs[0]["start_offset[2]"].any()
    assert _digest(runs[0], _COLUMNS) == _digest(runs[1], _COLUMNS) == BEFORE["paper"]


@pytest.mark.parametrize("delay", [0, 1])
@pytest.mark.parametrize("kind", ["ppc_vgfeso", "ppc_vgfeso_as"])
def test_start_mode_zero_is_the_law_before_whatever_the_start(kind, delay):
    res = _python_far(kind, duration=0.5, start_mode=0.0, loop_delay=float(delay))
    assert _digest(res.data, _COLUMNS) == BEFORE[kind, delay]


# ------------------------------------------------------------------ the start-up time
def test_start_up_time_rule():
    """T = max(start_time_min, max_i sqrt(5.7735 |sigma0_i| / (share b0_i limit_i))); an infinite limit adds nothing."""
    def start(**over):
        c = make_controller("ppc_vgfeso", _far_params(**over))
        c.step(0.0, [-1.0, 2.0], [0.5, 0.5], [0.0, 0.0], [0.0, 0.0])
        return c.start

    t0, T, sigma0 = start(start_time_min=0.1)
    assert t0 == 0.0 and sigma0 == [-1.5, 1.5]
    need = [math.sqrt(5.773502691896258 * 1.5 / (0.5 * b0 * lim)) for b0, lim in ((0.5, 300.0), (1.0, 200.0))]
    assert T == max(need) == need[0]                                 # joint 1: the smaller b0 * limit
    assert start(start_time_min=0.1, start_torque_share=1.0)[1] == pytest.approx(need[0] / math.sqrt(2))
    assert start(start_time_min=0.1, torque_limit=math.inf)[1] == 0.1
    assert start()[1] == 0.8                                         # the default start_time_min wins here
    assert start(start_mode=0.0)[2] == [0.0, 0.0]
    # an asymmetric funnel: the offset takes e0 to its centre mu0 (rho2 - rho1) / 2, where z = 0
    c = make_controller("ppc_vgfeso", _far_params(rho1=0.5, rho2=1.5))
    c.step(0.0, [-1.0, 0.5], [0.5, 0.5], [0.0, 0.0], [0.0, 0.0])
    assert c.start[2][0] == pytest.approx(-1.5 - 0.51 * 0.5) and c.signals["z"][0] == pytest.approx(0.0, abs=1e-12)


def test_inside_the_margin_takes_no_offset():
    half = 1.1 * 0.51
    for e0, shifted in ((0.94 * half, False), (-0.94 * half, False), (0.96 * half, True), (-0.96 * half, True)):
        c = make_controller("ppc_vgfeso", _far_params())
        c.step(0.0, [0.5 + e0, 0.5], [0.5, 0.5], [0.0, 0.0], [0.0, 0.0])
        assert (c.start[2][0] != 0.0) == shifted, e0


def test_quintic_profile():
    from pcvg_fmu.core.controllers.ppc_vgfeso import start_profile

    assert start_profile(0.0, 0.5) == (1.0, -0.0, -0.0)
    s, ds, dds = start_profile(0.5, 2.0)
    assert s == 0.5 and ds == pytest.approx(-1.875 / 2.0) and dds == pytest.approx(0.0, abs=1e-15)
    x = 0.5 - math.sqrt(3) / 6                                       # where |s''| peaks
    assert abs(start_profile(x, 1.0)[2]) == pytest.approx(5.773502691896258)
    assert start_profile(1.0 - 1e-9, 1.0)[0] == pytest.approx(10e-27, rel=1e-6)     # (1 - x)^3 (1 + 3x + 6x^2)
    assert all(start_profile(x, 1.0)[0] == pytest.approx(1 - 10 * x**3 + 15 * x**4 - 6 * x**5, abs=1e-14)
               for x in np.linspace(0.0, 1.0, 101)[:-1])


# ------------------------------------------------------------------ state
def test_core_state_round_trip_across_the_start():
    from plant_models.two_link import TwoLinkArm, TwoLinkParams

    ref = _reference()

    def run(c, plant, k0, k1):
        out = []
        for k in range(k0, k1):
            t = k * 1e-3
            tau = c.step(t, list(plant.q), *ref.evaluate(t))
            plant.step(tau, 1e-3)
            out.append(tau + c.signals["start_offset"])
        return out

    for kind in ("ppc_vgfeso", "ppc_vgfeso_as"):
        c, plant = make_controller(kind, _far_params(kind)), TwoLinkArm(TwoLinkParams(), q0=list(Q0))
        fresh = c.get_state()
        assert fresh["start"] is None
        run(c, plant, 0, 100)
        saved, plant_saved = c.get_state(), plant.get_state() if hasattr(plant, "get_state") else None
        assert saved["start"][2][0] == pytest.approx(-1.5)
        other = make_controller(kind, _far_params(kind))
        other.set_state(saved)
        assert other.start == c.start
        c.set_state(fresh)
        assert c.start is None


@pytest.mark.parametrize("suffix", ["", "_fmi2"])
def test_fmu_state_round_trip_across_the_start(fmu_dir, suffix):
    """getFMUstate during the start-up (sigma0, t0, T taken) and before any step (not taken yet): setFMUstate gives the
    same continuation, pythonfmu and native."""
    from pcvg_fmu.fmi.master import Cosimulation

    ctrl = Path(fmu_dir) / f"PcvgPpcVgfeso2{suffix}.fmu"
    if not ctrl.exists():
        pytest.skip("no native FMUs")
    with Cosimulation(1e-3) as sim:
        sim.add_fmu("controller", ctrl)
        sim.add_fmu("plant", Path(fmu_dir) / f"TwoLinkArm{suffix}.fmu", {"q0[1]": Q0[0], "q0[2]": Q0[1]})
        for i in (1, 2):
            sim.connect(f"plant.q[{i}]", f"controller.q[{i}]")
            sim.connect(f"controller.tau[{i}]", f"plant.tau[{i}]")
        sim.set_reference(_reference(), "controller")
        sim.record(["controller.tau[1]", "controller.tau[2]", "controller.start_offset[1]", "controller.e_upper[1]"])
        sim.run(0.2)                                                 # mid start-up (T = 0.8 s)
        saved = sim.get_state()
        first = sim.run(1.2)
        sim.set_state(saved)
        again = sim.run(1.2)
        sim.free_state(saved)
    for name in first.dtype.names:
        assert np.array_equal(first[name], again[name]), name
    assert first["controller.start_offset[1]"][0] < -1.0 and first["controller.start_offset[1]"][-1] == 0.0


# ------------------------------------------------------------------ parameters
@pytest.mark.parametrize("over, message", [
    ({"start_torque_share": 0.0}, "start_torque_share = 0.0: must be > 0 and <= 1"),
    ({"start_torque_share": 1.5}, "start_torque_share = 1.5: must be > 0 and <= 1"),
    ({"start_torque_share": math.nan}, "start_torque_share = nan: must be > 0 and <= 1"),
    ({"start_time_min": 0.0}, "start_time_min = 0.0: must be > 0 and <= 60"),
    ({"start_mode": 0.5}, "start_mode = 0.5: must be 0"),
])
def test_bad_start_parameters(over, message):
    for kind in ("ppc_vgfeso", "ppc_vgfeso_as"):
        with pytest.raises(ParameterError) as err:
            replace(default_params(kind, 2), **over)
        assert str(err.value).startswith(message)


@pytest.mark.parametrize("suffix", ["", "_fmi2"])
@pytest.mark.parametrize("name, value, message", [
    ("start_torque_share", 1.5, r"start_torque_share = 1.5: must be > 0 and <= 1"),
    ("start_mode", 0.5, r"start_mode = 0.5: must be 0 \(the paper's start"),
])
def test_bad_start_parameter_fails_fmu_initialisation(fmu_dir, suffix, name, value, message):
    from pcvg_fmu.fmi.master import Cosimulation, CosimError

    ctrl = Path(fmu_dir) / f"PcvgPpcVgfeso2{suffix}.fmu"
    if not ctrl.exists():
        pytest.skip("no native FMUs")
    with Cosimulation(1e-3) as sim:
        sim.add_fmu("controller", ctrl, {name: value})
        with pytest.raises(CosimError, match=message) as info:
            sim.initialize()
    assert info.value.status > 1 and info.value.function == "exitInitializationMode"
