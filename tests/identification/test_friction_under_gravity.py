"""Section 5.2 on the Elfin3 plant FMU under gravity (issue 23): the identified curve against the plant's own.

The fast test runs one gravity-loaded joint on the native plant (a few seconds); the slow ones run joints
1-3 under the ideal drive and under the plant's real-drive preset (Stribeck law with memory, elastic gears,
torque ripple, encoder noise, quantisation and latency), as ``pcvg reproduce elfin-friction --drive real``.
"""
import itertools

import numpy as np
import pytest

from pcvg_fmu.core.friction import friction_value
from pcvg_fmu.identification import IdentificationError, JointLog, fit_friction, friction_map, identify_friction
from pcvg_fmu.identification.fitting import _box_least_squares
from pcvg_fmu.identification.friction_experiment import FrictionExperiment, loop_gains, run_friction_experiment
from pcvg_fmu.identification.segmentation import commanded_segments
from pcvg_fmu.studies.elfin.friction_check import JOINTS, SPEEDS, friction_check, score, true_friction

#: Acceptance of issue 23: RMS of identified minus true over the tested speeds, both signs, / peak.
LIMIT = 0.10


def _native_elfin(fmu_dir):
    from pcvg_fmu.fmi.loops import plant_path

    return plant_path(fmu_dir, "elfin3", native=True)


def test_gravity_loaded_joint_is_identified_within_ten_percent(fmu_dir, tmp_path):
    """Joint 2 (the shoulder: gravity torque several times its friction) with the CLI's default loops."""
    plant = _native_elfin(fmu_dir)
    csv = tmp_path / "j2.csv"
    exp = FrictionExperiment(velocities=SPEEDS, hold=1.0, ramp=0.2, dwell=0.2)
    log = run_friction_experiment(plant, 2, exp, csv)
    result = identify_friction(csv, tmp_path / "j2.json")
    sc = score(result, true_friction(plant, 2, {}), SPEEDS)
    assert sc["rms_tested"] < LIMIT, sc
    assert result.n_segments == 2 * len(SPEEDS) and result.extra["n_unpaired_segments"] == 0
    # the load is not small: the mean torque of the two directions differs from their half-difference
    assert np.ptp(log["tau"]) > 3 * sc["peak"]
    # every joint's loop is stable: no oscillation at half the sampling rate in the tested joint's torque
    tau = np.asarray(log["tau"])
    steady = np.abs(np.asarray(log["v_ref"])) > 0
    assert np.std(np.diff(tau[steady])) < 0.05 * sc["peak"]


def test_one_gain_for_every_joint_shakes_the_tested_joint(fmu_dir, tmp_path):
    """The root cause of issue 23: a derivative gain fit for a shoulder (200 N m s/rad) on a 0.05 kg m^2 wrist
    (kd h / M = 4 in a 1 kHz loop) oscillates at half the sampling rate, and the tested joint's torque with it."""
    plant = _native_elfin(fmu_dir)
    exp = FrictionExperiment(velocities=(0.01,), hold=0.5, kp=3000.0, ki=3000.0, kd=200.0)
    log = run_friction_experiment(plant, 1, exp)
    tau = np.asarray(log["tau"])[np.abs(np.asarray(log["v_ref"])) > 0]
    assert np.std(np.diff(tau)) > 5.0                       # N m, against a friction of 2.7 N m


def test_loop_gains_place_the_poles_per_joint():
    exp = FrictionExperiment(velocities=(0.1,), bandwidth=50.0, kd=(1.0, 2.0))
    g = loop_gains(exp, (0.5, 0.05), 2)
    m = np.array([0.5, 0.05])
    assert np.allclose(g["kp"], 3 * 50.0 ** 2 * m) and np.allclose(g["ki"], 50.0 ** 3 * m)
    assert g["kd"] == [1.0, 2.0]
    # M s^3 + kd s^2 + kp s + ki = M (s + w)^3 where the design is used
    g = loop_gains(FrictionExperiment(velocities=(0.1,), bandwidth=50.0), (0.5, 0.05), 2)
    for i, mi in enumerate(m):
        assert np.allclose(np.roots([mi, g["kd"][i], g["kp"][i], g["ki"][i]]), -50.0, atol=0.05)
    with pytest.raises(ValueError, match="give the joints' inertias or the gain itself"):
        loop_gains(FrictionExperiment(velocities=(0.1,)), None, 2)
    with pytest.raises(ValueError, match="every M_ii must be finite and > 0"):
        FrictionExperiment(velocities=(0.1,), inertia=(0.5, 0.0))


def test_commanded_segments_follow_v_ref_and_measure_the_mean_speed():
    """A speed modulated by a position-periodic ripple is still one segment, at its mean speed."""
    h = 1e-3
    t = np.arange(0.0, 6.0, h)
    v_ref = np.where((t > 1.0) & (t < 3.0), 0.05, np.where((t > 3.5) & (t < 5.5), -0.05, 0.0))
    q = np.cumsum(v_ref) * h
    q = q + 1e-4 * np.sin(200.0 * q)                      # the velocity swings by 20 % around v_ref
    segs = commanded_segments(t, q, v_ref)
    assert [s.direction for s in segs] == [1, -1]
    assert all(abs(abs(s.speed) - 0.05) < 1e-3 * 0.05 for s in segs)
    assert all(s.t_start >= 1.0 + 0.25 - h and s.t_end <= 3.0 - 0.1 + h for s in segs[:1])


def _rippled_log(gamma, speeds, amplitude=0.8, period=0.03, modulation=0.3, h=1e-3, hold=2.0):
    """Runs both ways over the same angles with tau = F(v) + G(q) - R(q), R = A sin(2 pi q / period): the
    loop cancels the ripple R, and the joint is slower where R brakes it (|v| = v0 (1 + s m R / A))."""
    t, q, tau, v_ref = [], [], [], []
    now, pos = 0.0, 0.0
    for v0 in speeds:
        for s in (1.0, -1.0):
            for _ in range(int(round(0.3 / h))):                      # rest between runs
                t.append(now); q.append(pos); tau.append(5.0 * np.cos(pos)); v_ref.append(0.0)
                now += h
            for _ in range(int(round(hold / h))):
                r = amplitude * np.sin(2 * np.pi * pos / period)
                v = s * v0 * (1.0 + s * modulation * r / amplitude)
                t.append(now); q.append(pos); v_ref.append(s * v0)
                tau.append(friction_value(v, *gamma) + 5.0 * np.cos(pos) - r)
                pos += v * h
                now += h
    return JointLog(np.array(t), np.array(q), np.array(tau), v_ref=np.array(v_ref))


def test_pairing_averages_over_position_so_a_ripple_cancels():
    """The time mean of the ripple opposes the motion in both directions (the joint lingers where it is
    braked), so pairing cannot cancel it; the mean over narrow position bins does."""
    gamma = (0.5, 150.0, 10.0, 2.5, 150.0, 2.0)
    speeds = (0.03, 0.05, 0.08, 0.12, 0.2, 0.3)                       # every run spans two ripple periods
    log = _rippled_log(gamma, speeds)
    peak = np.max(friction_value(np.array(speeds), *gamma))
    by_position = friction_map(log)
    err = by_position.friction - friction_value(by_position.velocity, *gamma)
    assert np.max(np.abs(err)) < 0.02 * peak
    by_time = friction_map(log, pair_bins=1)                           # one bin: the time mean
    err_time = by_time.friction - friction_value(by_time.velocity, *gamma)
    assert np.max(np.abs(err_time)) > 0.03 * peak


def test_box_least_squares_matches_scipy():
    from scipy.optimize import lsq_linear

    rng = np.random.default_rng(3)
    A = rng.normal(size=(40, 12, 3))
    f = rng.normal(size=(40, 12))
    upper = np.array([0.5, 1.0, 2.0])
    x, cost = _box_least_squares(A, f, upper)
    for k in range(40):
        ref = lsq_linear(A[k], f[k], bounds=(np.zeros(3), upper), method="bvls", tol=1e-12)
        assert np.allclose(x[k], ref.x, atol=1e-7)
        assert cost[k] == pytest.approx(np.mean((A[k] @ ref.x - f[k]) ** 2), rel=1e-7, abs=1e-14)


def test_fit_gives_the_same_curve_whatever_the_seed():
    """The rates trade off (the fit is ill-posed in g1..g3), the curve at the map does not."""
    gamma = (0.5, 150.0, 10.0, 2.5, 150.0, 2.0)
    s = np.array(SPEEDS)
    v = np.concatenate((-s[::-1], s))
    f = friction_value(v, *gamma)
    for seed in range(3):
        fit = fit_friction(v, f, seed=seed)
        assert np.max(np.abs(fit.predict(v) - f)) < 1e-4 * np.max(f), seed


def test_five_speeds_are_refused_with_the_reason(tmp_path):
    from pcvg_fmu.identification import synthetic_friction_log

    data = synthetic_friction_log((0.5, 150.0, 10.0, 2.5, 150.0, 2.0), SPEEDS[:5])
    with pytest.raises(IdentificationError, match="5 distinct speed.*eq. \\(10\\) has six parameters: run the "
                                                  "experiment at 6 speeds or more"):
        friction_map(JointLog(data["t"], data["q"], data["tau"]))


@pytest.mark.slow
@pytest.mark.parametrize("drive", ["ideal", "real"])
def test_joints_1_to_3_within_ten_percent(fmu_dir, tmp_path, drive):
    summary, table, written = friction_check(tmp_path, fmu_dir, (drive,), JOINTS, SPEEDS, native=True, log=None)
    assert [r["joint"] for r in summary] == list(JOINTS)
    for r in summary:
        assert r["score"]["rms_tested"] < LIMIT, table
    png = tmp_path / f"friction_{drive}.png"
    assert png in written and png.stat().st_size > 20_000
    if drive == "real":
        # the runs see the static curve of the Stribeck law; its memory shows only along a motion
        assert all("Stribeck" in r["score"]["law"] and r["score"]["friction_lag"] > 0 for r in summary)
        assert all(r["score"]["memory"]["case2"]["memory_vs_static_max"] > 0.05 for r in summary)
