"""Property-based fuzz of every parameter and input of every Python FMU, through fmpy (issue 13).

Whatever values are set, each FMU either refuses them (a non-OK status) or runs: no crash, no hang
(every call returns within a second), and never a non-finite output with status OK.
"""
import math
import shutil
import tempfile
import time

import pytest
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave

hypothesis = pytest.importorskip("hypothesis")
from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

FMUS = ["PcvgPpcVgfeso2", "PcvgAdrc2", "PcvgPid2", "PcvgPpcVgfeso6", "TwoLinkArm", "Elfin3Arm",
        "PcvgElfinReference"]
HANG = 1.0          # s: a call that takes longer counts as a hang

#: Values a hostile user types: extremes, specials, signs, and ordinary numbers.
VALUES = st.one_of(st.sampled_from([0.0, -0.0, 1.0, -1.0, 1e300, -1e300, math.inf, -math.inf, math.nan,
                                    1e-300, 1e-3, 0.5, 2.0, 100.0]),
                   st.floats(allow_nan=True, allow_infinity=True, width=64))

_MD = {}


def _description(path):
    if path not in _MD:
        md = read_model_description(str(path))
        _MD[path] = (md, {v.name: v for v in md.modelVariables})
    return _MD[path]


def _timed(call, *args):
    t0 = time.perf_counter()
    try:
        return call(*args), None
    except FMICallException as exc:
        return None, exc.status
    finally:
        assert time.perf_counter() - t0 < HANG, f"{call.__name__} took longer than {HANG} s"


@pytest.mark.parametrize("name", FMUS)
def test_fuzzed_parameters_and_inputs_never_give_non_finite_outputs_with_ok(fmu_dir, name):
    path = fmu_dir / f"{name}.fmu"
    md, variables = _description(path)
    params = sorted(n for n, v in variables.items() if v.causality == "parameter" and v.type == "Real")
    inputs = sorted(n for n, v in variables.items() if v.causality == "input" and v.type == "Real")
    outputs = [v.valueReference for v in md.modelVariables if v.causality == "output" and v.type == "Real"]

    @settings(max_examples=25, deadline=None, derandomize=True,
              suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
    @given(st.dictionaries(st.sampled_from(params), VALUES, max_size=3),
           st.lists(st.dictionaries(st.sampled_from(inputs), VALUES, max_size=3) if inputs else st.just({}),
                    min_size=1, max_size=4))
    def run(param_values, input_steps):
        folder = extract(str(path), unzipdir=tempfile.mkdtemp(prefix="pcvg_fuzz_"))
        slave = FMU2Slave(guid=md.guid, unzipDirectory=folder, modelIdentifier=md.coSimulation.modelIdentifier,
                          instanceName="fuzz")
        slave.instantiate(loggingOn=False)
        alive = True
        try:
            slave.setupExperiment(startTime=0.0)
            slave.enterInitializationMode()
            if param_values:
                _timed(slave.setReal, [variables[k].valueReference for k in param_values], list(param_values.values()))
            _, status = _timed(slave.exitInitializationMode)
            if status is not None:
                alive = status < 4
                return                                   # refused: fine
            t = 0.0
            for step_inputs in input_steps:
                if step_inputs:
                    _timed(slave.setReal, [variables[k].valueReference for k in step_inputs],
                           list(step_inputs.values()))
                _, status = _timed(slave.doStep, t, 1e-3)
                values, _ = _timed(slave.getReal, outputs)
                if status is None:                       # OK: every output is finite
                    assert all(math.isfinite(v) for v in values), (name, param_values, step_inputs, values)
                    t += 1e-3
        finally:
            if alive:
                slave.terminate()
                slave.freeInstance()
            shutil.rmtree(folder, ignore_errors=True)

    run()
