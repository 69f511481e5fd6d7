"""Session fixtures shared by the test modules: the FMUs built once, the pure-Python paper study run once."""
import pytest


@pytest.fixture(scope="session")
def fmu_dir(tmp_path_factory):
    """Every FMU of the project, built into a temporary folder."""
    from pcvg_fmu.fmi.build import build_all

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


# pythonfmu 0.7's binary is loaded here once per FMU instance (each extraction is its own copy of the
# library).  When many of them have been loaded and freed in one process, glibc sometimes finds the
# C heap corrupted while the libraries' finalisers run at process exit ("corrupted double-linked
# list" in libgfortran's exit handler, SIGABRT), about one run in two of the FMU test modules, after
# every test has passed and been reported.  The same FMUs run cleanly in `pcvg demo` and in separate
# processes.  So the test process leaves without running the C exit handlers, with pytest's own
# exit status, once pytest has written its report.
def pytest_sessionfinish(session, exitstatus):
    session.config._pcvg_exit_status = int(exitstatus)


def pytest_unconfigure(config):
    import os
    import sys

    status = getattr(config, "_pcvg_exit_status", None)
    if status is not None and os.environ.get("PCVG_TEST_NORMAL_EXIT") != "1":
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(status)
