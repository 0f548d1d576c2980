"""Simulates an FMU with FMPy (an independent FMI importer) and compares its outputs with a
percussim run's timeseries.csv at every communication point.

usage: simulate.py FMU TIMESERIES_CSV STOP_TIME OUTPUT_INTERVAL [NAME=VALUE ...]

Prints one JSON object: the number of points compared, and per output the largest absolute
difference (0.0 when the two are the same numbers).
"""
import csv
import json
import sys

import numpy as np
from fmpy import simulate_fmu
from fmpy.validation import validate_fmu

fmu, series, stop, interval = sys.argv[1], sys.argv[2], float(sys.argv[3]), float(sys.argv[4])
start = {k: float(v) for k, v in (a.split("=", 1) for a in sys.argv[5:])}

problems = validate_fmu(fmu)
rows = list(csv.DictReader(open(series)))
t = np.array([float(r["time_s"]) for r in rows])
names = [n for n in rows[0].keys() if n != "time_s"]
result = simulate_fmu(fmu, stop_time=stop, output_interval=interval, start_values=start)
outputs = [n for n in result.dtype.names if n != "time"]
compared = {}
points = 0
for name in outputs:
    if name not in names:
        continue
    ref = np.array([float(r[name]) for r in rows])
    idx = np.searchsorted(t, result["time"] - 1e-12)
    idx = np.minimum(idx, len(t) - 1)
    same_time = np.abs(t[idx] - result["time"]) < 1e-12
    points = int(same_time.sum())
    compared[name] = float(np.max(np.abs(result[name][same_time] - ref[idx[same_time]])))
print(json.dumps({"problems": problems, "points": points, "rows": len(result), "max_abs_diff": compared}))
