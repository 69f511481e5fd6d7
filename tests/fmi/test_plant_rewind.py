"""Issue 19, item 2: a plant FMU that cannot save its state must not give a wrong b0 without a word.

Every experiment that returns a user's plant to its start does it one way (:mod:`pcvg_fmu.fmi.rewind`):
setFMUstate where the FMU declares it and the probe (the first run repeated after setFMUstate) gives the
same bits, else a fresh instance per run.  Inertia pulses that disagree with each other beyond
:data:`~pcvg_fmu.identification.inertia.PULSE_SPREAD_TOLERANCE` are refused (exit 2, one line), and
``pcvg tune`` stops on that refusal before any gain search.

The test plants (built here, :mod:`_rewind_plant`): one joint, J = 0.8 kg m^2; one declares
canGetAndSetFMUstate="false", one declares true with pythonfmu's default state (which does not restore
the integrator), one restores, one has a saturating drive.  Before the fix the first two gave
M_11 = 0.32 kg m^2 (b0 = 3.125) with exit 0.
"""
import json

import numpy as np
import pytest

from pcvg_fmu.fmi.rewind import FMU_STATE, RE_INSTANTIATE, same_bits
from pcvg_fmu.identification.inertia import PULSE_SPREAD_TOLERANCE, inertia_from_pulses
from pcvg_fmu.io import InputError
from pcvg_fmu.identification.inertia_experiment import MULTIPLES, check_pulse_agreement, identify_inertia
from tests.fmi._rewind_plant import INERTIA, build_plant


@pytest.fixture(scope="module")
def plants(tmp_path_factory):
    folder = tmp_path_factory.mktemp("rewind_plants")
    return {f: build_plant(folder, f) for f in ("no-state", "false-state", "good", "saturating")}


def _cli(plant, out):
    from tests.cli._run import run_cli

    return run_cli(["identify-inertia", "--plant", str(plant), "--out", str(out)])


# ------------------------------------------------------------------------------ the numbers
def test_pulses_that_pile_up_spread_by_a_fifth_and_are_refused():
    """Not returned to rest, the pulses a, 2a, 3a, -a, -2a, -3a leave dq = 1, 3, 6, 5, 3, 0 x aT/J."""
    T, a, J = 2e-3, 4.0, INERTIA
    amps = np.array([[m * a for m in MULTIPLES]])
    piled = np.cumsum(amps[0]) * T / J
    est = inertia_from_pulses(amps, piled.reshape(1, -1, 1), T)
    assert est["M_diag"][0] == pytest.approx(J / 2.5)            # the wrong figure of the issue
    assert est["pulse_spread"][0] == pytest.approx(0.2) and est["sign_mismatch"][0] == pytest.approx(0, abs=1e-12)
    assert est["step_labels"][0] == ["+1>+2", "+2>+3", "-1>-2", "-2>-3"]
    assert est["step_inertia"][0] == pytest.approx([J / 2, J / 3, J / 2, J / 3])
    with pytest.raises(InputError) as err:
        check_pulse_agreement(est, "plant.fmu")
    msg = str(err.value)
    for part in ("plant.fmu", "joint 1", "spread of 20.0%", "tolerance 5%", "+1>+2 0.4", "+2>+3 0.2667",
                 "M_11 = 0.32"):
        assert part in msg, (part, msg)
    fresh = inertia_from_pulses(amps, (amps[0] * T / J).reshape(1, -1, 1), T)
    assert fresh["M_diag"][0] == pytest.approx(J) and fresh["pulse_spread"][0] < 1e-12
    check_pulse_agreement(fresh, "plant.fmu")                     # no refusal


def test_same_bits_is_bitwise():
    a = np.array([1.0, 2.0, np.nan])
    assert same_bits([a, a.copy()], [a, a.copy()]) and not same_bits(np.array([0.0]), np.array([-0.0]))
    assert not same_bits(np.array([1.0, 2.0]), np.array([1.0, np.nextafter(2.0, 3.0)]))
    assert not same_bits(np.zeros(2), np.zeros(3))


# ------------------------------------------------------------------------------ the broken plants
@pytest.mark.parametrize("flavour", ["no-state", "false-state"])
def test_identify_inertia_cli_gives_the_true_inertia_on_a_plant_that_cannot_rewind(plants, flavour, tmp_path):
    out = tmp_path / "j.json"
    r = _cli(plants[flavour], out)
    assert r.returncode == 0, r.stderr
    data = json.loads(out.read_text())
    assert data["M_diag"][0] == pytest.approx(INERTIA, rel=0.01)
    assert data["controller"]["b0[1]"] == pytest.approx(1 / INERTIA, rel=0.01)


@pytest.mark.parametrize("flavour, mode, why", [
    ("no-state", RE_INSTANTIATE, "does not declare canGetAndSetFMUstate"),
    ("false-state", RE_INSTANTIATE, "differs from it: an FMU does not restore its state"),
    ("good", FMU_STATE, "gave the same bits"),
])
def test_the_experiment_says_how_it_returned_the_plant_to_rest(plants, flavour, mode, why):
    est = identify_inertia(plants[flavour])
    assert est["M_diag"][0] == pytest.approx(INERTIA, rel=1e-9)
    assert est["rewind"] == mode and why in est["rewind_reason"]
    # one instance when setFMUstate holds; a fresh one for every pulse (and the probe's) when it does not
    assert est["instances"] == (1 if mode == FMU_STATE else len(MULTIPLES))


def test_a_plant_whose_response_is_not_linear_is_refused_in_one_line(plants, tmp_path):
    out = tmp_path / "j.json"
    r = _cli(plants["saturating"], out)
    assert r.returncode == 2 and not out.exists()
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("pcvg: error: "), r.stderr
    for part in (str(plants["saturating"]), "joint 1", "disagree", f"tolerance {PULSE_SPREAD_TOLERANCE:.0%}",
                 "+1>+2", "spread of 50.7%"):
        assert part in lines[0], (part, lines[0])


# ------------------------------------------------------------------------------ our own plants
@pytest.mark.parametrize("name", ["TwoLinkArm", "TwoLinkArm_fmi2", "Elfin3Arm", "Elfin3Arm_fmi2"])
def test_our_plants_rewind_by_fmu_state_and_their_pulses_agree_well_inside_the_tolerance(fmu_dir, name):
    """Native twins and our pythonfmu plants (whose slaves restore their full state) pass the probe."""
    path = fmu_dir / f"{name}.fmu"
    if not path.exists():
        pytest.skip(f"{path.name} not built (no C compiler)")
    est = identify_inertia(path)
    assert est["rewind"] == FMU_STATE and est["instances"] == 1
    assert np.max(est["pulse_spread"]) < PULSE_SPREAD_TOLERANCE / 10      # measured: <= 0.29 % at the start pose


def test_the_executor_takes_its_rules_from_rewind(fmu_dir):
    from fmpy import read_model_description

    from pcvg_fmu.fmi.rewind import may_take_state
    from pcvg_fmu.tuning.executor import _restores_phase

    for name, before_init in (("TwoLinkArm", False), ("TwoLinkArm_fmi2", True)):
        path = fmu_dir / f"{name}.fmu"
        if path.exists():
            md = read_model_description(str(path))
            assert may_take_state(md) and may_take_state(md, before_initialisation=True) == before_init
            assert _restores_phase(md) == before_init


# ------------------------------------------------------------------------------ pcvg tune
def _tune_args(plant, out, ctrl_dir):
    import argparse

    from pcvg_fmu.tuning.cli import add_parser

    parser = argparse.ArgumentParser(prog="pcvg")
    add_parser(parser.add_subparsers(dest="command"))
    return parser.parse_args(["tune", "--controller", "pid", "--plant", str(plant), "--reference", "0.2*sin(t)",
                              "--duration", "2", "--budget", "4", "--workers", "1", "--fmu-dir", str(ctrl_dir),
                              "--out", str(out), "--quiet"])


def test_tune_refuses_the_untrusted_b0_before_any_search(plants, tmp_path, capsys, monkeypatch):
    from pcvg_fmu.tuning import tuner
    from pcvg_fmu.tuning.cli import run

    def no_search(*args, **kwargs):
        raise AssertionError("the gain search started")

    monkeypatch.setattr(tuner, "_de", no_search)
    out = tmp_path / "tuned.json"
    code = run(_tune_args(plants["saturating"], out, tmp_path / "ctrl"))
    err = capsys.readouterr().err
    assert code == 2 and not out.exists()
    assert err.startswith("pcvg: error: the torque pulses on ") and err.count("\n") == 1, err
    assert "joint 1, disagree" in err and "tolerance 5%" in err


def test_tune_on_a_plant_without_fmu_state_uses_the_true_b0_and_says_how(plants, tmp_path):
    from pcvg_fmu.tuning.cli import run

    out = tmp_path / "tuned.json"
    assert run(_tune_args(plants["no-state"], out, tmp_path / "ctrl")) == 0
    report = json.loads(out.read_text())["report"]
    assert report["b0"]["b0"][0] == pytest.approx(1 / INERTIA, rel=0.01)
    assert report["b0"]["rewind"] == RE_INSTANTIATE and report["reset_between_runs"] == RE_INSTANTIATE
    assert report["b0"]["pulse_spread_tolerance"] == PULSE_SPREAD_TOLERANCE


def test_a_failed_tuning_run_discards_the_rewound_pair_and_the_next_run_starts_clean(fmu_dir):
    """The executor's loaded pair on :class:`~pcvg_fmu.fmi.rewind.Rewind`: a run that fails (a bad start value)
    leaves no trace; the next run gets a new instance, its start state taken again, and the first run's bits."""
    from pcvg_fmu.core.params import flat_params, paper_ppc_params
    from pcvg_fmu.references.trajectories import PaperTwoLinkReference
    from pcvg_fmu.tuning.executor import LoadedLoop, LoopSpec

    ctrl, plant = fmu_dir / "PcvgPpcVgfeso2_fmi2.fmu", fmu_dir / "TwoLinkArm_fmi2.fmu"
    if not ctrl.exists() or not plant.exists():
        pytest.skip("native FMUs not built (no C compiler)")
    values = dict(flat_params(paper_ppc_params()), observer_start=1.0)
    ref = PaperTwoLinkReference()
    loop = LoadedLoop(LoopSpec(str(ctrl), str(plant), 2))
    try:
        first = loop.run(ref, values, {}, 0.1)
        assert loop.reset_mode == FMU_STATE and loop.loads == 1
        bad = loop.run(ref, dict(values, sample_period=-1.0), {}, 0.1)
        again = loop.run(ref, values, {}, 0.1)
    finally:
        loop.close()
    assert bad.error and "sample_period" in bad.error and len(bad.t) == 0
    assert again.error is None and loop.reset_mode == FMU_STATE and loop.loads == 2 and loop.runs == 3
    assert same_bits([first.t, first.q, first.tau], [again.t, again.q, again.tau])
