"""Runs an FMI 2.0 FMU in libcosim (libcosimpy, an importer independent of FMPy) for STOP_TIME
seconds at communication steps of 10 us, and compares its outputs' last values with the last row
of a percussim run's timeseries.csv.

usage: libcosim.py FMU TIMESERIES_CSV STOP_TIME

Prints one line of JSON: whether the run succeeded, the time reached and, per output, the
difference from the percussim run (0.0 when the same number).
"""
import csv
import json
import sys

from libcosimpy.CosimExecution import CosimExecution
from libcosimpy.CosimObserver import CosimObserver
from libcosimpy.CosimSlave import CosimLocalSlave

fmu, series, stop = sys.argv[1], sys.argv[2], float(sys.argv[3])
execution = CosimExecution.from_step_size(step_size=int(round(1e-5 * 1e9)))
slave = CosimLocalSlave(fmu_path=fmu, instance_name="ref200")
index = execution.add_local_slave(local_slave=slave)
observer = CosimObserver.create_last_value()
execution.add_observer(observer=observer)
ok = execution.simulate_until(target_time=int(round(stop * 1e9)))
refs = {}
for v in execution.slave_variables(slave_index=index):
    name = v.name.decode() if isinstance(v.name, bytes) else v.name
    refs[name] = v.reference
outputs = [n for n in refs if n != "supply.p"]
values = observer.last_real_values(
    slave_index=index, variable_references=[refs[n] for n in outputs]
)
last = list(csv.DictReader(open(series)))[-1]
print(
    json.dumps(
        {
            "ok": bool(ok),
            "time": execution.status().current_time / 1e9,
            "diff": {n: v - float(last[n]) for n, v in zip(outputs, values)},
        }
    )
)
