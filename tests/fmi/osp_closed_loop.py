"""Run a controller FMU against a plant FMU in Open Simulation Platform's libcosim (libcosimpy).

Usage: python osp_closed_loop.py CONTROLLER.fmu PLANT.fmu N_JOINTS STOP_TIME -> prints JSON of the final
plant q[i] and controller tau[i].  Run as its own process (see test_other_master.py).
"""
import json
import sys

from libcosimpy.CosimExecution import CosimExecution
from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
from libcosimpy.CosimObserver import CosimObserver
from libcosimpy.CosimSlave import CosimLocalSlave

NANOSECONDS = 1_000_000_000


def main(controller, plant, n, stop_time, step=1e-3):
    log_output_level(CosimLogLevel.ERROR)
    ex = CosimExecution.from_step_size(step_size=int(round(step * NANOSECONDS)))
    c = ex.add_local_slave(CosimLocalSlave(fmu_path=controller, instance_name="controller"))
    p = ex.add_local_slave(CosimLocalSlave(fmu_path=plant, instance_name="plant"))
    refs = {idx: {v.name.decode(): v.reference for v in ex.slave_variables(idx)} for idx in (c, p)}
    for i in range(1, n + 1):
        ex.connect_real_variables(p, refs[p][f"q[{i}]"], c, refs[c][f"q[{i}]"])
        ex.connect_real_variables(c, refs[c][f"tau[{i}]"], p, refs[p][f"tau[{i}]"])
    obs = CosimObserver.create_last_value()
    ex.add_observer(obs)
    ex.simulate_until(int(round(stop_time * NANOSECONDS)))
    q = obs.last_real_values(p, [refs[p][f"q[{i}]"] for i in range(1, n + 1)])
    tau = obs.last_real_values(c, [refs[c][f"tau[{i}]"] for i in range(1, n + 1)])
    print(json.dumps({"time": ex.status().current_time / NANOSECONDS, "q": list(q), "tau": list(tau)}))


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2], int(sys.argv[3]), float(sys.argv[4]))
