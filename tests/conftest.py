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
