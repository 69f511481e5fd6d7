"""Session fixtures shared by the test modules: the FMUs built once, the pure-Python paper study run once."""
import os
import shutil
import sys
from contextlib import contextmanager

import pytest

# One OpenBLAS thread in the test process and in every process it starts (command lines, worker pools, the
# Python inside pythonfmu FMUs): the tests' matrices are tiny (3 x 3 to 20 x 20), and OpenBLAS's idle worker
# threads spin for a core; on a machine whose cores are busy a tiny eig or expm then takes 10 to 40 times as
# long (tests/analysis/test_margins.py: 0.16 s alone, 1-12 s in the suite on a loaded two-core machine).  The
# results are the same: below OpenBLAS's threading thresholds every call runs on one thread anyway.  It must
# be set before numpy is first imported; a value already in the environment is kept.
if "numpy" not in sys.modules:
    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")


@pytest.fixture(scope="session")
def fmu_dir(tmp_path_factory):
    """Every FMU of the project (pythonfmu and native), built into a temporary folder.

    ``PCVG_TEST_FMU_DIR=DIR`` uses the FMUs already in DIR instead (``pcvg build --out DIR``): a developer's
    shortcut for repeated runs; CI never sets it.
    """
    import os
    from pathlib import Path

    from pcvg_fmu.fmi.build import build_all

    prebuilt = os.environ.get("PCVG_TEST_FMU_DIR")
    if prebuilt:
        _SESSION_FMUS.append(Path(prebuilt))
        return Path(prebuilt)
    # one build for the run: the workers of a parallel run (pytest-xdist) share the parent of their temporary
    # folders, and the first to get the lock builds while the others wait for it
    root = tmp_path_factory.getbasetemp()
    if os.environ.get("PYTEST_XDIST_WORKER"):
        root = root.parent
    out = root / "session-fmus"
    with _exclusive(root / "session-fmus.lock"):
        if not (out / ".complete").is_file():
            shutil.rmtree(out, ignore_errors=True)
            out.mkdir()
            _build_all_on_two_processes(build_all, out, joints=(2, 6))
            (out / ".complete").touch()
    _SESSION_FMUS.append(out)
    return out


@contextmanager
def _exclusive(path):
    """Hold an exclusive lock on the file ``path`` (made if missing) for the block."""
    import fcntl

    with open(path, "a") as f:
        fcntl.flock(f, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(f, fcntl.LOCK_UN)


#: What the second process runs: ``build_all`` of the kinds it is given, without the plants and the reference.
_BUILD_CHILD = """import sys
from pathlib import Path
from pcvg_fmu.fmi.build import build_all
build_all(Path(sys.argv[1]), joints=tuple(int(n) for n in sys.argv[2].split(",")), kinds=tuple(sys.argv[3].split(",")),
          plants=False)
"""


def _build_all_on_two_processes(build_all, out, joints):
    """``build_all(out, joints=joints)``: the first half of the controller kinds built by a second interpreter
    while this one builds the other half, the plants and the reference.  The same FMUs (``build_all`` of some
    kinds builds those kinds' FMUs, and the plants and the reference only with ``plants=True``), in 9 s instead
    of 15 s on two idle cores, for the same CPU time (the compiler runs dominate)."""
    import subprocess
    from pathlib import Path

    import pcvg_fmu
    from pcvg_fmu.core.controllers.registry import BUILD_ORDER

    half = len(BUILD_ORDER) // 2
    theirs, ours = BUILD_ORDER[:half], BUILD_ORDER[half:]
    env = dict(os.environ)
    root = str(Path(pcvg_fmu.__file__).resolve().parent.parent)        # the pcvg_fmu this session imported
    env["PYTHONPATH"] = os.pathsep.join([root, *filter(None, [env.get("PYTHONPATH")])])
    log = out.parent / f"{out.name}-build.log"
    with open(log, "w") as err:
        child = subprocess.Popen([sys.executable, "-c", _BUILD_CHILD, str(out), ",".join(map(str, joints)),
                                  ",".join(theirs)], env=env, stdin=subprocess.DEVNULL, stdout=err, stderr=err)
        try:
            build_all(out, joints=joints, kinds=ours)
        finally:
            code = child.wait()
    if code != 0:
        raise RuntimeError(f"building the FMUs of {', '.join(theirs)} failed (exit {code}):\n{log.read_text()}")


#: The folder of the session's FMUs, once the fmu_dir fixture has made it.
_SESSION_FMUS: list = []


@pytest.fixture(scope="session")
def build_fmu():
    """``build_fmu(spec, out)``: what ``spec.build(out)`` gives, for the modules that build their own set --
    a copy of the session's FMU (fmu_dir, if it was made already) when that one is current for ``spec`` (built
    from the same digest: sources, start values, kind, joints, FMI version), else ``spec.build(out)``."""
    import shutil
    from pathlib import Path

    from pcvg_fmu.fmi.build import _is_current

    def build(spec, out):
        out = Path(out)
        for folder in _SESSION_FMUS:
            if _is_current(spec, folder):
                out.mkdir(parents=True, exist_ok=True)
                return Path(shutil.copy2(folder / f"{spec.model_identifier}.fmu", out))
        return spec.build(out)

    return build


@pytest.fixture(scope="session")
def python_study():
    """The paper's two-link study in pure Python: (results, metrics)."""
    from pcvg_fmu.studies.paper_2link import run_paper_2link, score
    from pcvg_fmu.studies.scenarios import PaperTwoLinkCase

    case = PaperTwoLinkCase()
    results = run_paper_2link(case)
    return results, score(results, case)


# Extracted FMUs go into one folder per test session (the master's PCVG_EXTRACT_DIR, inherited by the
# CLI runs the tests start), removed when the session ends: also what a killed subprocess or an unclosed
# Cosimulation left there.  The master itself removes each folder at close, or at exit the few it keeps.
def pytest_configure(config):
    import os
    import tempfile

    from pcvg_fmu.fmi.master import EXTRACT_DIR_ENV

    if EXTRACT_DIR_ENV not in os.environ:
        folder = tempfile.mkdtemp(prefix="pcvg-test-extractions-")
        config._pcvg_extract_dir = folder
        os.environ[EXTRACT_DIR_ENV] = folder


@pytest.hookimpl(trylast=True)
def pytest_unconfigure(config):
    import os
    import shutil

    from pcvg_fmu.fmi.master import EXTRACT_DIR_ENV

    folder = getattr(config, "_pcvg_extract_dir", None)
    if folder is not None:
        shutil.rmtree(folder, ignore_errors=True)
        if os.environ.get(EXTRACT_DIR_ENV) == folder:
            del os.environ[EXTRACT_DIR_ENV]


# docs/compatibility.md: the outcome of each test that proves a line of the page (tests/fmi/compat_hosts.py),
# kept in pytest's cache, which tests/fmi/test_compatibility_page.py checks against the page's rows.
_COMPAT_OUTCOMES: dict = {}


def pytest_runtest_logreport(report):
    from tests.fmi.compat_hosts import proving_tests

    if report.nodeid.split("[")[0] not in proving_tests():
        return
    if report.when == "call" or (report.when == "setup" and not report.passed):
        reason = report.longrepr[2] if report.skipped and isinstance(report.longrepr, tuple) else ""
        _COMPAT_OUTCOMES[report.nodeid] = {"outcome": report.outcome, "reason": str(reason)[:500]}


def pytest_sessionfinish(session):
    from tests.fmi.compat_hosts import CACHE_KEY

    cache = getattr(session.config, "cache", None)
    if _COMPAT_OUTCOMES and cache is not None:
        cache.set(CACHE_KEY, {**cache.get(CACHE_KEY, {}), **_COMPAT_OUTCOMES})
