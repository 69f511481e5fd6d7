"""Friction identification, Section 5.2 of Chen et al. (2024): map from constant-velocity
runs, gravity removal, DE fit of eq. (10), and the errors bad data must raise."""
from __future__ import annotations

import json
import math

import numpy as np
import pytest

from pcvg_fmu.core.friction import FrictionModel, friction_value
from pcvg_fmu.identification import (
    DEFAULT_BOUNDS,
    FitResult,
    IdentificationError,
    JointLog,
    ParameterBounds,
    detect_segments,
    estimate_velocity,
    fit_friction,
    friction_map,
    identify_friction,
    read_friction_map,
    read_joint_log,
    save_joint_log,
    synthetic_friction_log,
)
from pcvg_fmu.identification.logs import MIN_SPEEDS

# Table 2 of the paper, joint 2, and the friction of the Section 4 two-link simulation.
PAPER_JOINT2 = (0.0386, 1500.0, 99.0837, 0.1970, 1500.0, 0.3320)
TWO_LINK = (0.5, 1000.0, 60.0, 2.5, 1000.0, 3.0)
PARAMETER_SETS = {"paper_joint2": PAPER_JOINT2, "two_link": TWO_LINK}

#: 19-bit encoder behind a 100:1 gear.
ENCODER_STEP = 2 * math.pi / (2**19 * 100)
#: Speeds of the runs: log-spaced so that the Stribeck region is sampled, both directions.
SPEEDS = np.geomspace(0.002, 1.0, 10)
#: Torque noise, as a fraction of the peak friction (per sample, white).
NOISE_FRACTION = 0.02
#: Acceptance: RMS of (fitted - true) curve over the tested speeds, fraction of peak friction.
CURVE_RMS_LIMIT = 0.05
#: Stribeck region (|v| <= STRIBECK_V): max |fitted - true| as a fraction of g1 (hump height).
STRIBECK_V = 0.05
STRIBECK_LIMIT = 0.25


def peak_friction(gamma, speeds=SPEEDS):
    return float(np.max(np.abs(friction_value(np.asarray(speeds), *gamma))))


def gravity_for(gamma, factor=20.0):
    """A gravity torque `factor` times the peak friction, not symmetric in q."""
    a = factor * peak_friction(gamma)

    def gravity(q):
        return a * np.cos(q + 0.3) + 0.2 * a * np.sin(3.0 * q)

    return gravity


def curve_errors(result: FitResult, gamma, speeds=SPEEDS):
    """(RMS, max over the Stribeck region) of fitted minus true eq. (10), both directions."""
    s = np.geomspace(speeds.min(), speeds.max(), 400)
    v = np.concatenate((-s[::-1], s))
    err = result.predict(v) - friction_value(v, *gamma)
    low = np.abs(v) <= STRIBECK_V
    return float(np.sqrt(np.mean(err**2))), float(np.max(np.abs(err[low])))


def make_log(gamma, *, seed=1, gravity_factor=20.0, speeds=SPEEDS, **kw):
    return synthetic_friction_log(
        gamma, speeds, gravity=None if gravity_factor is None else gravity_for(gamma, gravity_factor),
        quantisation=ENCODER_STEP, torque_noise_std=NOISE_FRACTION * peak_friction(gamma), seed=seed, **kw)


def as_log(data):
    return JointLog(data["t"], data["q"], data["tau"])


@pytest.fixture(scope="module", params=sorted(PARAMETER_SETS))
def identified(request):
    gamma = PARAMETER_SETS[request.param]
    data = make_log(gamma)
    fmap = friction_map(as_log(data))
    fit = fit_friction(fmap.velocity, fmap.friction, seed=0, method=fmap.method, n_segments=fmap.n_segments)
    return gamma, data, fmap, fit


# ------------------------------------------------------------------ accuracy of the fitted curve
def test_fitted_curve_matches_true_curve(identified):
    gamma, _, fmap, fit = identified
    rms, stribeck = curve_errors(fit, gamma)
    peak = peak_friction(gamma)
    assert fit.method == "pairing" and fit.n_segments == 2 * len(SPEEDS)
    assert rms < CURVE_RMS_LIMIT * peak, f"curve RMS {100 * rms / peak:.3f} % of peak"
    # the hump is resolved, not just the Coulomb + viscous line
    assert stribeck < STRIBECK_LIMIT * gamma[0], f"Stribeck-region error {stribeck / gamma[0]:.3f} g1"
    assert fit.r2 > 0.999


def test_stribeck_check_can_fail(identified):
    """Without the Stribeck term (g1 forced ~0) the same data fail the Stribeck-region check."""
    gamma, _, fmap, _ = identified
    f, v = fmap.friction, fmap.velocity
    scale_f, scale_v = np.max(np.abs(f)), np.max(np.abs(v))
    no_hump = ParameterBounds((0.0, 0.1, 0.1, 0.0, 0.1, 0.0),
                              (1e-9 * scale_f, 1e4, 1e4, 2 * scale_f, 1e4, 2 * scale_f / scale_v))
    fit = fit_friction(v, f, bounds=no_hump)
    _, stribeck = curve_errors(fit, gamma)
    assert stribeck > STRIBECK_LIMIT * gamma[0]


def test_same_seed_gives_bit_identical_parameters(identified):
    _, _, fmap, fit = identified
    again = fit_friction(fmap.velocity, fmap.friction, seed=0)
    assert np.array_equal(again.gamma, fit.gamma)
    assert again.rms == fit.rms


def test_other_seed_gives_the_same_curve(identified):
    gamma, _, fmap, _ = identified
    fit = fit_friction(fmap.velocity, fmap.friction, seed=7)
    assert fit.seed == 7
    assert curve_errors(fit, gamma)[0] < CURVE_RMS_LIMIT * peak_friction(gamma)


@pytest.mark.parametrize("noise_seed, speeds, gravity_factor", [
    (2, SPEEDS, 20.0),
    (3, np.geomspace(0.003, 0.8, 12), 5.0),
    (4, np.geomspace(0.002, 1.0, 8), None),
])
def test_different_data_still_pass(noise_seed, speeds, gravity_factor):
    gamma = TWO_LINK
    data = make_log(gamma, seed=noise_seed, speeds=speeds, gravity_factor=gravity_factor)
    fmap = friction_map(as_log(data))
    fit = fit_friction(fmap.velocity, fmap.friction)
    rms, stribeck = curve_errors(fit, gamma, speeds)
    assert rms < CURVE_RMS_LIMIT * peak_friction(gamma, speeds)
    assert stribeck < STRIBECK_LIMIT * gamma[0]


# ------------------------------------------------------------------ gravity removal
def test_pairing_cancels_a_large_gravity_term():
    gamma = PAPER_JOINT2
    peak = peak_friction(gamma)
    data = make_log(gamma, gravity_factor=100.0)
    log = as_log(data)
    paired = friction_map(log, "pairing")
    naive = friction_map(log, "none")
    true_paired = friction_value(paired.velocity, *gamma)
    # every paired map point is the friction alone (noise-limited) ...
    assert np.max(np.abs(paired.friction - true_paired)) < 0.01 * peak
    # ... while without removal the points carry the gravity torque (this data is not horizontal)
    assert np.max(np.abs(naive.friction - friction_value(naive.velocity, *gamma))) > 10 * peak
    fit = fit_friction(paired.velocity, paired.friction)
    assert curve_errors(fit, gamma)[0] < CURVE_RMS_LIMIT * peak


def test_gravity_model_method_subtracts_the_callable():
    gamma = TWO_LINK
    gravity = gravity_for(gamma, 50.0)
    data = synthetic_friction_log(gamma, SPEEDS, gravity=gravity, quantisation=ENCODER_STEP)
    fmap = friction_map(as_log(data), "model", gravity)
    assert fmap.method == "model" and fmap.gravity is not None and "gravity" in fmap.gravity
    assert np.max(np.abs(fmap.friction - friction_value(fmap.velocity, *gamma))) < 1e-3 * peak_friction(gamma)


def test_horizontal_joint_with_method_none():
    gamma = PAPER_JOINT2
    data = make_log(gamma, gravity_factor=None)
    fmap = friction_map(as_log(data), "none")
    fit = fit_friction(fmap.velocity, fmap.friction, method=fmap.method)
    assert fit.method == "none" and fmap.n_segments == 2 * len(SPEEDS)
    assert curve_errors(fit, gamma)[0] < CURVE_RMS_LIMIT * peak_friction(gamma)


def test_method_arguments_are_checked():
    log = as_log(make_log(TWO_LINK, speeds=SPEEDS[:MIN_SPEEDS]))
    with pytest.raises(ValueError, match="method 'model'.*gravity=callable"):
        friction_map(log, "model")
    with pytest.raises(ValueError, match="method 'none' removes no gravity"):
        friction_map(log, "none", gravity=np.cos)
    with pytest.raises(ValueError, match="expected one of"):
        friction_map(log, "mirror")


def test_pairing_needs_common_positions():
    """Forward runs near q = 0 and backward runs near q = 5 rad cannot be paired."""
    fwd = make_log(TWO_LINK, directions="positive", gravity_factor=None, speeds=SPEEDS[:MIN_SPEEDS])
    bwd = make_log(TWO_LINK, directions="negative", gravity_factor=None, speeds=SPEEDS[:MIN_SPEEDS], q_start=5.0)
    dt = fwd["t"][1] - fwd["t"][0]
    log = JointLog(np.concatenate((fwd["t"], fwd["t"][-1] + dt + bwd["t"])),
                   np.concatenate((fwd["q"], bwd["q"])), np.concatenate((fwd["tau"], bwd["tau"])))
    with pytest.raises(IdentificationError, match=r"too few forward/backward segment pairs.*0 pair"):
        friction_map(log, "pairing")
    assert friction_map(log, "none").n_segments == 2 * MIN_SPEEDS


# ------------------------------------------------------------------ velocity and segments
def test_velocity_estimate_is_exact_on_a_ramp_and_zero_phase_on_a_sine():
    t = np.arange(5000) * 1e-3
    assert np.allclose(estimate_velocity(t, 0.3 * t + 1.0), 0.3, rtol=0, atol=1e-12)
    w = 2 * math.pi * 1.0  # 1 Hz, well inside the 10 Hz pass band
    q = np.round(0.2 * np.sin(w * t) / ENCODER_STEP) * ENCODER_STEP
    v = estimate_velocity(t, q)
    inner = slice(500, -500)
    err = v[inner] - 0.2 * w * np.cos(w * (t[inner] - 0.5e-3))  # backward difference: half-sample lag
    assert np.max(np.abs(err)) < 0.01 * 0.2 * w
    lagged = v[inner] - 0.2 * w * np.cos(w * (t[inner] - 0.01))  # a 10 ms lag would be visible
    assert np.max(np.abs(lagged)) > 3 * np.max(np.abs(err))


def test_velocity_estimate_rejects_bad_sampling():
    t = np.arange(200) * 1e-3
    with pytest.raises(IdentificationError, match=r"cut-off 600 Hz must lie in \(0, 500\) Hz"):
        estimate_velocity(t, t, cutoff_hz=600.0)
    t_jitter = t.copy()
    t_jitter[100:] += 0.5e-3
    with pytest.raises(IdentificationError, match=r"sampling is not uniform: step 0\.0015 s at data row 101"):
        estimate_velocity(t_jitter, t_jitter)
    with pytest.raises(IdentificationError, match="data too short: 20 samples"):
        estimate_velocity(t[:20], t[:20])


def test_segments_found_at_each_speed_and_free_of_transients():
    gamma = TWO_LINK
    data = synthetic_friction_log(gamma, SPEEDS)  # unquantised: diff(q)/dt is the true speed
    segs = detect_segments(data["t"], data["q"])
    assert len(segs) == 2 * len(SPEEDS)
    speeds = sorted(s.speed for s in segs)
    assert np.allclose(speeds, np.concatenate((-SPEEDS[::-1], SPEEDS)), rtol=1e-9)
    dq = np.diff(data["q"]) / np.diff(data["t"])
    for s in segs:
        inside = dq[s.start:s.stop - 1]
        assert np.ptp(inside) <= 1e-9 * abs(s.speed), f"transient inside segment at {s.t_start:.2f} s"
        assert s.duration >= 0.5


# ------------------------------------------------------------------ end to end, files
def test_identify_friction_writes_params_and_figure(tmp_path):
    gamma = PAPER_JOINT2
    csv_path = tmp_path / "joint2.csv"
    save_joint_log(csv_path, make_log(gamma))
    out, png = tmp_path / "params.json", tmp_path / "fig6.png"
    result = identify_friction(csv_path, out, png=png, seed=3)
    data = json.loads(out.read_text())
    assert np.array_equal(FrictionModel.load(out).gamma, result.model.gamma)
    fit = data["fit"]
    for key in ("rms", "r2", "seed", "bounds", "method", "n_segments", "velocity_range", "map"):
        assert key in fit
    assert fit["seed"] == 3 and fit["method"] == "pairing" and fit["n_segments"] == 20
    assert fit["velocity_range"] == pytest.approx([SPEEDS[0], SPEEDS[-1]], rel=1e-6)
    assert set(fit["bounds"]) == {"g1", "g2", "g3", "g4", "g5", "g6"}
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["fig6.png", "joint2.csv", "params.json"]
    assert curve_errors(result, gamma)[0] < CURVE_RMS_LIMIT * peak_friction(gamma)


def test_multi_joint_log_selects_the_joint(tmp_path):
    a, b = make_log(TWO_LINK), make_log(PAPER_JOINT2, seed=5)
    n = min(a["t"].size, b["t"].size)
    csv_path = tmp_path / "arm.csv"
    save_joint_log(csv_path, {"t": a["t"][:n], "q": np.column_stack((a["q"][:n], b["q"][:n])),
                              "tau": np.column_stack((a["tau"][:n], b["tau"][:n]))})
    assert read_joint_log(csv_path, joint=2).joint == 2
    result = identify_friction(csv_path, tmp_path / "j2.json", joint=2)
    assert result.joint == 2
    assert curve_errors(result, PAPER_JOINT2)[0] < CURVE_RMS_LIMIT * peak_friction(PAPER_JOINT2)
    with pytest.raises(IdentificationError, match=r"holds joints 1, 2 .*joint=N"):
        identify_friction(csv_path, tmp_path / "x.json")
    with pytest.raises(IdentificationError, match=r"missing columns: q\[3\], tau\[3\]; present: t, q\[1\]"):
        identify_friction(csv_path, tmp_path / "x.json", joint=3)
    assert not (tmp_path / "x.json").exists()


def test_prepared_map_path(tmp_path):
    gamma = TWO_LINK
    s = np.geomspace(0.002, 1.0, 15)
    v = np.concatenate((-s[::-1], s))
    f = friction_value(v, *gamma) + np.random.default_rng(0).normal(0, 0.005 * peak_friction(gamma), v.size)
    csv_path = tmp_path / "map.csv"
    np.savetxt(csv_path, np.column_stack((v, f)), delimiter=",", header="velocity,friction", comments="")
    assert read_friction_map(csv_path).velocity.size == v.size
    out = tmp_path / "map.json"
    result = identify_friction(csv_path, out, png=tmp_path / "map.png")
    assert result.method == "map" and result.n_segments == v.size
    assert json.loads(out.read_text())["fit"]["method"] == "map"
    assert curve_errors(result, gamma, s)[0] < CURVE_RMS_LIMIT * peak_friction(gamma, s)


# ------------------------------------------------------------------ bad data: error, nothing written
@pytest.fixture(scope="module")
def good_log():
    return make_log(TWO_LINK)


def _write_csv(path, columns: dict):
    np.savetxt(path, np.column_stack(list(columns.values())), delimiter=",", header=",".join(columns),
               comments="", fmt="%.17g")


def _bad_case(case, good_log, path):
    d = {k: np.array(v) for k, v in good_log.items()}
    if case == "too_few_segments":
        save_joint_log(path, make_log(TWO_LINK, speeds=[0.01, 0.1, 1.0]))
    elif case == "one_direction":
        save_joint_log(path, make_log(TWO_LINK, directions="positive"))
    elif case == "nan":
        d["tau"][1234] = np.nan
        save_joint_log(path, d)
    elif case == "inf":
        d["q"][99] = np.inf
        save_joint_log(path, d)
    elif case == "time_not_increasing":
        d["t"][500] = d["t"][499]
        save_joint_log(path, d)
    elif case == "missing_columns":
        _write_csv(path, {"t": d["t"], "q": d["q"], "torque": d["tau"]})
    elif case == "too_short":
        save_joint_log(path, {k: v[:30] for k, v in d.items()})
    elif case == "too_short_duration":
        save_joint_log(path, {k: v[:300] for k, v in d.items()})
    elif case == "not_a_number":
        save_joint_log(path, d)
        lines = path.read_text().splitlines()
        lines[10] = lines[10].rsplit(",", 1)[0] + ",abc"
        path.write_text("\n".join(lines) + "\n")
    elif case == "map_too_few_points":
        _write_csv(path, {"velocity": [-1.0, -0.1, 0.1, 1.0], "friction": [-5.0, -2.9, 2.9, 5.0]})
    elif case == "map_missing_column":
        _write_csv(path, {"velocity": [-1.0, 1.0], "torque": [-5.0, 5.0]})


BAD_CASES = {
    "too_few_segments": r"too few steady segments: found 6 \(3 forward, 3 backward\), at least 12 needed",
    "one_direction": r"one direction only: found 10 forward \(positive-velocity\) segment\(s\) and no backward",
    "nan": r"column 'tau' has a NaN value at data row 1235 \(line 1236 of the file\)",
    "inf": r"column 'q' has an infinite value at data row 100",
    "time_not_increasing": r"time 't' is not strictly increasing at data row 501",
    "missing_columns": r"missing columns: tau; present: t, q, torque",
    "too_short": r"data too short: 30 samples, at least 50 needed",
    "too_short_duration": r"data too short: 0\.299 s long",
    "not_a_number": r"column 'tau' at data row 10 \(line 11\): 'abc' is not a number",
    "map_too_few_points": r"friction map: too few points: 2 distinct speed\(s\) in 4 point\(s\)",
    "map_missing_column": r"missing columns: friction; present: velocity, torque",
}


@pytest.mark.parametrize("case", sorted(BAD_CASES))
def test_bad_data_raises_and_writes_nothing(case, good_log, tmp_path):
    csv_path = tmp_path / "data.csv"
    _bad_case(case, good_log, csv_path)
    out, png = tmp_path / "params.json", tmp_path / "fig.png"
    with pytest.raises(IdentificationError, match=BAD_CASES[case]):
        identify_friction(csv_path, out, png=png)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["data.csv"]


def test_failure_while_writing_leaves_nothing(tmp_path, good_log, monkeypatch):
    """Outputs are moved into place only after both are complete."""
    import pcvg_fmu.identification.pipeline as ident  # identify_friction looks plot_friction_fit up here

    def broken_plot(result, path, **kw):
        raise RuntimeError("plotting failed")

    monkeypatch.setattr(ident, "plot_friction_fit", broken_plot)
    csv_path = tmp_path / "data.csv"
    save_joint_log(csv_path, good_log)
    with pytest.raises(RuntimeError, match="plotting failed"):
        identify_friction(csv_path, tmp_path / "params.json", png=tmp_path / "fig.png")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["data.csv"]


def test_identification_error_is_a_value_error():
    assert issubclass(IdentificationError, ValueError)


def test_single_joint_file_rejects_other_joint(tmp_path, good_log):
    path = tmp_path / "one.csv"
    save_joint_log(path, good_log)
    with pytest.raises(IdentificationError, match=r"joint 2 requested, but the file holds a single joint"):
        read_joint_log(path, joint=2)


# ------------------------------------------------------------------ fit arguments
def test_fit_accepts_absolute_bounds_and_checks_them():
    s = np.geomspace(0.002, 1.0, 10)
    v = np.concatenate((-s, s))
    f = friction_value(v, *TWO_LINK)
    fit = fit_friction(v, f, bounds=[(0, 2), (10, 1e4), (10, 1e4), (0, 5), (10, 1e4), (0, 5)])
    assert fit.bounds.upper == (2.0, 1e4, 1e4, 5.0, 1e4, 5.0) and not fit.bounds.relative
    assert fit.rms < 1e-3 * peak_friction(TWO_LINK)
    assert DEFAULT_BOUNDS.relative
    with pytest.raises(ValueError, match="bounds of g4 = \\(3.0, 1.0\\)"):
        ParameterBounds((0, 1, 1, 3, 1, 0), (1, 10, 10, 1, 10, 1))
    with pytest.raises(ValueError, match="g2: a tanh rate's lower bound must be > 0"):
        ParameterBounds((0, 0, 1, 0, 1, 0), (1, 10, 10, 1, 10, 1))
    with pytest.raises(IdentificationError, match="column 'friction' has a NaN value at data row 3"):
        fit_friction(v, np.where(np.arange(v.size) == 2, np.nan, f))
