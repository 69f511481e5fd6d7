"""Issue 8: the pythonfmu binary's PyState is released once, before exit, in every library still loaded."""
import subprocess
import sys

import pytest

SCRIPT = r"""
import sys
from pathlib import Path
from pcvg_fmu.fmi import pythonfmu_exit
from pcvg_fmu.fmi.loops import LoopConfig, cosimulate_closed_loop
from pcvg_fmu.references.trajectories import PaperTwoLinkReference
fmus = Path(sys.argv[1])
for controller in ("PcvgPpcVgfeso2", "PcvgAdrc2"):          # two Cosimulations, four pythonfmu libraries
    cosimulate_closed_loop(LoopConfig(fmus / f"{controller}.fmu", fmus / "TwoLinkArm.fmu",
                                      PaperTwoLinkReference(), 0.05, 1e-3))
assert pythonfmu_exit._INSTALLED[0], "the master did not install the exit release"
# every instance was freed and fmpy unloaded every library, but the first one loaded stays (glibc: it defines
# STB_GNU_UNIQUE symbols first); its PyState is what the exit handlers used to release twice
print("loaded", pythonfmu_exit.release_loaded())
print("again", pythonfmu_exit.release_loaded())               # a second release finds a null pointer: harmless
"""


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="glibc's loader")
def test_the_first_pythonfmu_library_stays_loaded_and_is_released_before_exit(fmu_dir, tmp_path):
    import os

    env = dict(os.environ)
    proc = subprocess.run([sys.executable, "-c", SCRIPT, str(fmu_dir)], capture_output=True, text=True, env=env,
                          cwd=tmp_path, timeout=300)
    assert proc.returncode == 0, proc.stderr[-2000:]
    lines = dict(line.split() for line in proc.stdout.splitlines() if line.startswith(("loaded", "again")))
    assert lines == {"loaded": "1", "again": "1"}
