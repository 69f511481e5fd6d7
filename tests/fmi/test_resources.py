"""Bounded resources (issue 13, section 3): memory, extracted folders and FMU states.

The cycle tests run in a fresh interpreter with its own extraction folder
(``PCVG_EXTRACT_DIR``): the folder counts are then this process's alone, the
imports start from nothing (so a later instantiation really finds the earlier
folders removed), and the interpreter's exit is part of the test (exit code 0,
nothing left behind).
"""
from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from pcvg_fmu.fmi.master import EXTRACT_DIR_ENV, Cosimulation, CosimError, extracted_folders

ROOT = Path(__file__).resolve().parents[2]

#: Issue 13: 1000 cycles keep RSS within 20 MB; a test of fewer cycles gets the same share.
RSS_BUDGET_MB_PER_CYCLE = 20.0 / 1000


def _run_fresh(script: str, tmp_path, *args, timeout=900):
    """Run ``script`` in a new interpreter extracting into a private folder; (completed process, folder)."""
    folder = tmp_path / "extractions"
    folder.mkdir()
    env = dict(os.environ, TMPDIR=str(folder))
    env[EXTRACT_DIR_ENV] = str(folder)
    proc = subprocess.run([sys.executable, "-c", script, *map(str, args)], cwd=ROOT, env=env,
                          capture_output=True, text=True, timeout=timeout)
    return proc, folder


def _last_json(proc) -> dict:
    assert proc.returncode == 0, f"exit code {proc.returncode}\n{proc.stdout[-3000:]}\n{proc.stderr[-3000:]}"
    return json.loads(proc.stdout.strip().splitlines()[-1])


def _leftovers(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir() if p.name.startswith("pcvg_"))


CYCLES_SCRIPT = r"""
import json, sys
from pcvg_fmu.benchmarks.loops import bench_cycles
from pcvg_fmu.fmi import master
n, warmup = int(sys.argv[1]), int(sys.argv[2])
figures = bench_cycles(sys.argv[3], n, warmup=warmup, report=lambda line: None)
figures["sys_path_end"] = len(sys.path)
figures["held"] = master.extracted_folders()
print(json.dumps(figures))
"""


@pytest.mark.slow
def test_cycles_release_memory_and_folders(fmu_dir, tmp_path):
    n = 200
    proc, folder = _run_fresh(CYCLES_SCRIPT, tmp_path, n, 50, fmu_dir)
    figures = _last_json(proc)
    growth = figures["rss_end"] - figures["rss_warm"]
    assert growth < RSS_BUDGET_MB_PER_CYCLE * n, figures
    # Kept until exit: at most the first controller and plant folder (their modules were imported).
    assert figures["held_after"] <= 2, figures
    assert figures["folders_after"] == figures["held_after"], figures
    assert _leftovers(folder) == [], "the interpreter's exit left extracted folders"


STATE_FMUS = ("ppc_vgfeso", 2)


def _pair(fmu_dir, **controller_parameters) -> Cosimulation:
    from pcvg_fmu.fmi.naming import fmu_file

    sim = Cosimulation(1e-3)
    sim.add_fmu("controller", fmu_file(fmu_dir, *STATE_FMUS), controller_parameters or None)
    sim.add_fmu("plant", Path(fmu_dir) / "TwoLinkArm.fmu")
    for i in (1, 2):
        sim.connect(f"plant.q[{i}]", f"controller.q[{i}]")
        sim.connect(f"controller.tau[{i}]", f"plant.tau[{i}]")
    sim.record(["plant.q[1]"])
    return sim


def test_freed_state_is_refused(fmu_dir):
    with _pair(fmu_dir) as sim:
        sim.run(0.01)
        state = sim.get_state()
        sim.run(0.02)
        sim.set_state(state)                        # a live state restores
        assert sim.time == pytest.approx(0.01)
        sim.free_state(state)
        with pytest.raises(ValueError, match="freed"):
            sim.set_state(state)
        with pytest.raises(ValueError, match="freed"):
            sim.free_state(state)
        assert len(sim.run(0.02)) == 10             # the FMUs are unharmed
        kept = sim.get_state()
    with pytest.raises(ValueError, match="closed"):   # close freed the states left
        sim.set_state(kept)
    with pytest.raises(ValueError, match="closed"):
        sim.run(0.05)


def test_state_of_another_cosimulation_is_refused(fmu_dir):
    with _pair(fmu_dir) as a, _pair(fmu_dir) as b:
        a.run(0.01)
        b.run(0.01)
        state = a.get_state()
        with pytest.raises(ValueError, match="another Cosimulation"):
            b.set_state(state)
        with pytest.raises(ValueError, match="another Cosimulation"):
            b.free_state(state)
        with pytest.raises(ValueError, match="get_state"):
            b.set_state(dict(state))                # a plain dict is not a state either
        a.set_state(state)
        a.free_state(state)


def test_each_cosimulation_gets_its_own_fmus_messages(fmu_dir):
    """fmpy's logger proxy has one static target: both Cosimulations' FMUs log through one callback."""
    with _pair(fmu_dir, **{"b0[1]": -1.0}) as bad, _pair(fmu_dir) as good:
        with pytest.raises(CosimError, match="b0") as info:
            bad.initialize()
        assert info.value.fmu == "controller"
        good.run(0.01)
        assert not any("b0" in m for inst in good.fmus.values() for m in inst.messages)


def test_a_failed_initialisation_releases_its_folder(fmu_dir):
    with _pair(fmu_dir) as sim:                     # the first import of these FMUs' modules, if any
        sim.run(0.01)
    before = set(extracted_folders())
    with _pair(fmu_dir, **{"b0[1]": -1.0}) as sim:
        with pytest.raises(CosimError):
            sim.initialize()
        mine = {inst.unzip_dir for inst in sim.fmus.values()}
    assert not mine & set(extracted_folders())
    assert set(extracted_folders()) <= before


AGAIN_SCRIPT = r"""
import json, os, sys
from pathlib import Path
from pcvg_fmu.fmi import master
from pcvg_fmu.fmi.master import Cosimulation

fmu_dir, cycles = Path(sys.argv[1]), int(sys.argv[2])
root = master.extraction_root()
report = {}
for fmu in sorted(fmu_dir.glob("*.fmu")):
    if fmu.stem.endswith("_fmi3"):                   # our master runs FMI 2 FMUs
        continue
    name = fmu.stem
    reference = name == "PcvgElfinReference"
    for k in range(cycles):
        with Cosimulation(1e-3) as sim:
            # The reference reads its Elfin3 data on first use: the first cycle does not step (nor read it),
            # the later ones run the Cartesian square (which does), after the first folder was released.
            params = {"trajectory": 3.0} if reference and k else None
            sim.add_fmu("fmu", fmu, params)
            sim.record(["fmu.*"])
            if k or not reference:
                data = sim.run(0.005)
                assert len(data) == 5, name
    master.extracted_folders()                       # wait for the removals under way
    report[name] = sorted(p for p in os.listdir(root) if p.startswith("pcvg_"))
print(json.dumps(report))
"""


@pytest.mark.slow
def test_instantiate_again_after_close_every_fmu(fmu_dir, tmp_path):
    fmus = sorted(p.stem for p in Path(fmu_dir).glob("*.fmu") if not p.stem.endswith("_fmi3"))
    assert {"Elfin3Arm", "PcvgElfinReference", "PcvgPpcVgfeso6", "TwoLinkArm"} <= set(fmus)
    proc, folder = _run_fresh(AGAIN_SCRIPT, tmp_path, fmu_dir, 20)
    report = _last_json(proc)
    assert sorted(report) == fmus
    for k, name in enumerate(fmus):
        # One folder at most per FMU so far (the one its modules were imported from), not one per cycle.
        assert len(report[name]) <= k + 1, (name, report[name])
    assert _leftovers(folder) == [], "the interpreter's exit left extracted folders"
