"""The doStep contract on every FMU, one test per rule (issue 13, list 2), through plain fmpy calls.

pythonfmu FMUs can fail a doStep with fmi2Discard (the call returns False) but any other call only
with fmi2Fatal (an exception): these tests assert the non-OK status and the message that names the
problem.  Each call must return promptly (doStep(h = inf) used to hang).
"""
import math

import pytest
from fmpy.fmi1 import FMICallException

from tests.fmi._host import OK, FmuHost

FMUS = ["PcvgPpcVgfeso2", "PcvgAdrc2", "PcvgPid2", "PcvgPpcVgfeso6", "TwoLinkArm", "Elfin3Arm",
        "PcvgElfinReference"]


def Instance(path, params=None) -> FmuHost:
    """One FMU instance in fmpy with its log, set up and initialised at t = 0."""
    return FmuHost(path, name="probe").init(params)


@pytest.fixture(params=FMUS)
def inst(request, fmu_dir):
    i = Instance(fmu_dir / f"{request.param}.fmu")
    yield i
    i.close()


@pytest.mark.parametrize("h", [math.inf, 0.0, -1e-3, math.nan, 5.0])
def test_a_bad_step_size_is_refused_promptly(inst, h):
    assert inst.try_step(0.0, h) > OK
    assert inst.try_step(0.0, 1e-3) == OK          # the instance is still usable afterwards


@pytest.mark.parametrize("t", [math.nan, -1e-3, 0.5])
def test_a_step_must_start_where_the_last_one_ended(inst, t):
    assert inst.try_step(0.0, 1e-3) == OK
    assert inst.try_step(t, 1e-3) > OK              # NaN, backwards, or a forward jump over stale inputs
    assert inst.try_step(1e-3, 1e-3) == OK


def test_steps_in_sequence_are_accepted_and_a_rollback_moves_the_time(inst):
    assert inst.try_step(0.0, 1e-3) == OK
    state = inst.slave.getFMUstate()
    assert inst.try_step(1e-3, 1e-3) == OK and inst.try_step(2e-3, 1e-3) == OK
    inst.slave.setFMUstate(state)
    assert inst.try_step(1e-3, 1e-3) == OK          # after the rollback the FMU is at 1 ms again
    inst.slave.freeFMUstate(state)


def test_no_call_after_terminate(fmu_dir):
    for name in FMUS:
        i = Instance(fmu_dir / f"{name}.fmu")
        assert i.try_step(0.0, 1e-3) == OK
        i.slave.terminate()
        assert i.try_step(1e-3, 1e-3) > OK, name
        i.slave.freeInstance()
        i.close(free=False)


def _fatal(call):
    with pytest.raises(FMICallException) as info:
        call()
    return info.value.status


def test_a_fixed_parameter_set_after_initialisation_is_refused(fmu_dir):
    for name, param in (("PcvgPpcVgfeso2", "k2[1]"), ("PcvgPid2", "kp[1]"), ("TwoLinkArm", "m1"),
                        ("PcvgElfinReference", "omega")):
        i = Instance(fmu_dir / f"{name}.fmu")
        before = i.slave.getReal([i.vr[param]])[0]
        assert _fatal(lambda: i.slave.setReal([i.vr[param]], [before * 2])) > OK, name
        i.close(free=False)                     # a fatal instance is not called again


def test_an_invalid_value_reference_is_refused(fmu_dir):
    for name in ("PcvgPpcVgfeso2", "TwoLinkArm", "PcvgElfinReference"):
        i = Instance(fmu_dir / f"{name}.fmu")
        assert _fatal(lambda: i.slave.getReal([999999])) > OK, name
        i.close(free=False)


def test_writing_an_output_is_refused(fmu_dir):
    for name, output in (("PcvgPpcVgfeso2", "tau[1]"), ("TwoLinkArm", "q[1]"), ("PcvgElfinReference", "q_ref[1]")):
        i = Instance(fmu_dir / f"{name}.fmu")
        assert _fatal(lambda: i.slave.setReal([i.vr[output]], [1.0])) > OK, name
        i.close(free=False)


def test_the_refusals_are_explained_in_the_log(fmu_dir):
    """Through our master, whose CosimError carries the FMU's log."""
    from pcvg_fmu.fmi.master import CosimError, Cosimulation

    with Cosimulation(1e-3) as sim:
        c = sim.add_fmu("controller", fmu_dir / "PcvgPid2.fmu")
        sim.initialize()
        with pytest.raises(CosimError, match=r"h = inf|must be finite"):
            sim._call(c, "doStep", 0.0, math.inf)
        with pytest.raises(CosimError, match=r"the FMU is at t = 0 s"):
            sim._call(c, "doStep", 0.5, 1e-3)
    with Cosimulation(1e-3) as sim:
        c = sim.add_fmu("controller", fmu_dir / "PcvgPid2.fmu")
        sim.initialize()
        with pytest.raises(CosimError, match=r"tau\[1\] \(valueReference \d+\) is an output"):
            sim._call(c, "setReal", [c.vr["tau[1]"]], [1.0])
    with Cosimulation(1e-3) as sim:
        c = sim.add_fmu("controller", fmu_dir / "PcvgPid2.fmu")
        sim.initialize()
        with pytest.raises(CosimError, match=r"valueReference 999999 is not a variable"):
            sim._call(c, "getReal", [999999])
    with Cosimulation(1e-3) as sim:
        c = sim.add_fmu("controller", fmu_dir / "PcvgPid2.fmu")
        sim.initialize()
        with pytest.raises(CosimError, match=r"kp\[1\] \(valueReference \d+\) is a fixed parameter"):
            sim._call(c, "setReal", [c.vr["kp[1]"]], [1.0])


@pytest.mark.parametrize("name, value", [("q[1]", 1e300), ("q_ref[2]", 1e300), ("ddq_ref[1]", math.inf)])
def test_an_input_out_of_range_is_refused(fmu_dir, name, value):
    i = Instance(fmu_dir / "PcvgPpcVgfeso2.fmu")
    tau = i.slave.getReal([i.vr["tau[1]"]])
    i.slave.setReal([i.vr[name]], [value])
    assert i.try_step(0.0, 1e-3) > OK
    assert i.slave.getReal([i.vr["tau[1]"]]) == tau     # outputs keep their last values
    i.close()
