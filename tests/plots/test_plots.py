"""The figures of the studies (pcvg_fmu.plots): what each panel is scaled to."""
import numpy as np

from pcvg_fmu import plots
from pcvg_fmu.analysis.metrics import Funnel


def test_figure_2s_steady_state_panels_are_scaled_to_the_funnel(python_study, monkeypatch, tmp_path):
    """With the panels at 4x the funnel's start (+-0.06 rad) PPC-VGFESO's curve was a flat line."""
    from pcvg_fmu.studies.scenarios import PaperTwoLinkCase

    results, _ = python_study
    saved = []
    monkeypatch.setattr(plots, "_save", lambda fig, path: saved.append(fig))
    funnel = Funnel.from_params(PaperTwoLinkCase().funnel_params())
    plots.plot_errors_in_funnel(results, funnel, tmp_path / "fig2.png")
    (fig,) = saved
    t = results["ppc_vgfeso"].data["time"]
    lower, upper = funnel.bounds(t)
    steady = [ax for ax in fig.axes if ax.get_title().endswith("steady state")]
    assert len(steady) == 2
    for j, ax in enumerate(steady):
        end = max(upper[-1, j], -lower[-1, j])
        assert np.allclose(ax.get_ylim(), (-plots.STEADY_SPAN * end, plots.STEADY_SPAN * end))
        assert ax.get_ylim()[1] < 0.01                                   # the funnel's end is 0.0055 rad
        assert "PPC-VGFESO" in ax.texts[0].get_text()                   # the peaks the scale may clip
