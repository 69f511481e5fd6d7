"""The paper's studies as data: plant, reference, controllers and funnel of each case."""
from __future__ import annotations

from dataclasses import dataclass

from ..core.controllers import KIND_ORDER
from ..core.observer import ExtendedStateObserver, leso_params
from ..core.params import (PAPER_SAMPLE_PERIOD, paper_adrc_params, paper_pid_params, paper_ppc_params)
from ..references.trajectories import PaperTwoLinkReference

__all__ = ["PaperTwoLinkCase", "CONTROLLER_ORDER", "paper_start_values"]

CONTROLLER_ORDER = KIND_ORDER


@dataclass(frozen=True)
class PaperTwoLinkCase:
    """Section 4: two-link arm, q(0) = [0.5, 0.5], 10 s at 1 kHz, payload step at 3 s."""

    duration: float = 10.0
    sample_period: float = PAPER_SAMPLE_PERIOD
    q0: tuple[float, float] = (0.5, 0.5)
    plant_max_substep: float = 5e-5
    name: str = "paper-2link"

    def controller_params(self) -> dict:
        ts = {"sample_period": self.sample_period}
        return {"ppc_vgfeso": paper_ppc_params(**ts), "adrc": paper_adrc_params(**ts),
                "pid": paper_pid_params(**ts)}

    def reference(self):
        return PaperTwoLinkReference()

    def funnel_params(self):
        return self.controller_params()["ppc_vgfeso"]

    def make_plant(self):
        from plant_models.two_link import TwoLinkArm, TwoLinkParams

        return TwoLinkArm(TwoLinkParams(max_substep=self.plant_max_substep), q0=self.q0)

    def comparison_leso(self) -> ExtendedStateObserver:
        """The constant-gain LESO (omega = omegaT, no friction model) fed the PPC run's data."""
        p = self.controller_params()["ppc_vgfeso"]
        return ExtendedStateObserver(leso_params(p.n_joints, p.b0, p.omegaT, p.sample_period))


def paper_start_values(kind: str) -> tuple[dict, dict]:
    """The paper case's (controller, plant) start values by FMU variable name, as cosimulate_case sets them: for a
    host that starts the FMUs itself (the C host, libcosim, Ecos)."""
    from ..core.params import flat_params

    case = PaperTwoLinkCase()
    return (flat_params(case.controller_params()[kind]),
            {"q0[1]": case.q0[0], "q0[2]": case.q0[1], "max_substep": case.plant_max_substep})
