"""Session fixtures shared by the test modules: the FMUs built once, the pure-Python paper study run once."""
import pytest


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
        return Path(prebuilt)
    out = tmp_path_factory.mktemp("fmus")
    build_all(out, joints=(2, 6))
    return out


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


# KNOWN DEFECT, NOT FIXED (issue 8): a process that ran pythonfmu FMUs can abort in the C library's exit
# handlers after its work is done ("corrupted double-linked list", SIGABRT).  Reproducer:
# `PCVG_NORMAL_EXIT=1 pcvg demo` aborts in 4-7 of 8 runs on this machine; `pcvg demo --native` 0 of 6, and the
# three pythonfmu loops alone 0 of 6.  The `pcvg` command leaves through os._exit for that reason
# (pcvg_fmu.cli.entry).  The test process has pythonfmu FMUs loaded too: it leaves with pytest's own status
# once pytest has written its report, so that an abort after the report does not turn a passing suite red.
# PCVG_NORMAL_EXIT=1 runs the normal interpreter exit here as well.
def pytest_sessionfinish(session, exitstatus):
    session.config._pcvg_exit_status = int(exitstatus)


@pytest.hookimpl(trylast=True)
def pytest_unconfigure(config):
    import os
    import shutil
    import sys

    from pcvg_fmu.fmi.master import EXTRACT_DIR_ENV, release_at_exit

    folder = getattr(config, "_pcvg_extract_dir", None)
    if folder is not None:
        shutil.rmtree(folder, ignore_errors=True)
        if os.environ.get(EXTRACT_DIR_ENV) == folder:
            del os.environ[EXTRACT_DIR_ENV]
    status = getattr(config, "_pcvg_exit_status", None)
    if status is not None and os.environ.get("PCVG_NORMAL_EXIT") != "1":
        sys.stdout.flush()
        sys.stderr.flush()
        release_at_exit()
        os._exit(status)
