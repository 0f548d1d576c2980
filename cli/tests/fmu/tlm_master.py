"""A TLM co-simulation master joining two FMUs through a transmission line, with FMPy.

usage: tlm_master.py PUMP_FMU HAMMER_FMU UNCUT_TIMESERIES_CSV STOP_TIME STEP

The two FMUs are REF-200 cut in the middle of a hose: the pump half ends in the TLM port
`pump_port`, the hammer half begins with `hammer_port` (each with inputs `.c`, `.Zc` and outputs
`.p`, `.q`, q counted out of the model into the line). The master plays the hose, a lossless line
whose delay is one communication step STEP: before each step it sets each side's wave variable
from the other side's last outputs,

    c_pump = p_hammer + Zc*q_hammer,    c_hammer = p_pump + Zc*q_pump,

and the impedance Zc both ports start with (their Zc0), then steps both FMUs independently, with
no iteration and no global solve.

The piston's impacts are found the same way in the master's series and in the uncut model's
timeseries.csv (sampled at the same points): an impact is a sample where the piston, near x = 0,
moving down (v < 0), is moving up at the next sample (the end stop's rebound); the impact
velocity is the last downward velocity, the impact energy m*v^2/2, the frequency the number of
intervals between the impacts after the start-up over their time span.

Prints one JSON object: for "master" and "uncut", the impact count, frequency and mean energy
after the start-up, and the master's wall time.
"""
import csv
import json
import sys
import time

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

PISTON_MASS_KG = 10.0
STARTUP_S = 0.1
NEAR_IMPACT_M = 1e-3


def load(path, name):
    md = read_model_description(path)
    slave = FMU2Slave(
        guid=md.guid,
        unzipDirectory=extract(path),
        modelIdentifier=md.coSimulation.modelIdentifier,
        instanceName=name,
    )
    refs = {v.name: v.valueReference for v in md.modelVariables}
    starts = {v.name: float(v.start) for v in md.modelVariables if v.start is not None}
    slave.instantiate()
    slave.setupExperiment(startTime=0.0)
    slave.enterInitializationMode()
    slave.exitInitializationMode()
    return slave, refs, starts


def impacts(t, x, v):
    """Impact times and velocities after the start-up, found as the module docstring says."""
    hits = []
    for i in range(len(t) - 1):
        if t[i] >= STARTUP_S and v[i] < 0.0 <= v[i + 1] and x[i + 1] < NEAR_IMPACT_M:
            hits.append((t[i], -v[i]))
    return hits


def summary(hits):
    times = np.array([h[0] for h in hits])
    energy = np.array([0.5 * PISTON_MASS_KG * h[1] ** 2 for h in hits])
    n = len(hits)
    return {
        "n_impacts": n,
        "impact_frequency_Hz": (n - 1) / (times[-1] - times[0]) if n > 1 else 0.0,
        "impact_energy_J": float(energy.mean()) if n else 0.0,
    }


def main():
    pump_fmu, hammer_fmu, uncut_csv = sys.argv[1], sys.argv[2], sys.argv[3]
    stop, h = float(sys.argv[4]), float(sys.argv[5])

    pump, pr, ps = load(pump_fmu, "pump")
    hammer, hr, hs = load(hammer_fmu, "hammer")
    zc = ps["pump_port.Zc"]
    assert abs(hs["hammer_port.Zc"] - zc) <= 1e-12 * zc, "the two ports disagree on Zc"
    pump_out = [pr["pump_port.p"], pr["pump_port.q"]]
    hammer_out = [hr["hammer_port.p"], hr["hammer_port.q"]]
    pump_in = [pr["pump_port.c"], pr["pump_port.Zc"]]
    hammer_in = [hr["hammer_port.c"], hr["hammer_port.Zc"]]
    piston = [hr["piston_mass.x"], hr["piston_mass.v"]]

    steps = int(round(stop / h))
    t = np.empty(steps + 1)
    x = np.empty(steps + 1)
    v = np.empty(steps + 1)
    t[0], (x[0], v[0]) = 0.0, hammer.getReal(piston)
    wall = time.perf_counter()
    for k in range(steps):
        p_pump, q_pump = pump.getReal(pump_out)
        p_hammer, q_hammer = hammer.getReal(hammer_out)
        if k == 0:
            # At rest before the first step: both waves are the ports' start values.
            c_pump, c_hammer = ps["pump_port.c"], hs["hammer_port.c"]
        else:
            c_pump, c_hammer = p_hammer + zc * q_hammer, p_pump + zc * q_pump
        pump.setReal(pump_in, [c_pump, zc])
        hammer.setReal(hammer_in, [c_hammer, zc])
        pump.doStep(currentCommunicationPoint=k * h, communicationStepSize=h)
        hammer.doStep(currentCommunicationPoint=k * h, communicationStepSize=h)
        t[k + 1] = (k + 1) * h
        x[k + 1], v[k + 1] = hammer.getReal(piston)
    wall = time.perf_counter() - wall
    for s in (pump, hammer):
        s.terminate()
        s.freeInstance()

    rows = list(csv.DictReader(open(uncut_csv)))
    ut = np.array([float(r["time_s"]) for r in rows])
    ux = np.array([float(r["piston_mass.x"]) for r in rows])
    uv = np.array([float(r["piston_mass.v"]) for r in rows])
    print(
        json.dumps(
            {
                "master": summary(impacts(t, x, v)),
                "uncut": summary(impacts(ut, ux, uv)),
                "master_wall_time_s": wall,
                "communication_steps": steps,
            }
        )
    )


if __name__ == "__main__":
    main()
