"""FMI calls in and out of order, per-component load inputs, `output_every` and fmpy's own
input handling, checked on the FMU of data/scenes/driven_arm.toml with fmpy
(crates/runtime/tests/fmu_export.rs, docs/embedding-fmu.md).

Arguments: the FMU of driven_arm; the FMU of driven_arm with `output_every = 2`; the `simulate
--csv` folders of (1) driven_arm with `output_every = 2`, (2) driven_arm whose push table has
fx = 3 N in every row, (3) driven_arm whose push table is delayed by one step h.
Prints one JSON object: the messages of the refused calls and the largest differences.
"""

import contextlib
import io
import json
import os
import shutil
import sys

import numpy as np
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi2 import FMU2Slave


def csv_columns(folder):
    """{"<output>.<column>": values} of every CSV file in `folder`."""
    cols = {}
    for name in sorted(os.listdir(folder)):
        if name.endswith(".csv"):
            data = np.genfromtxt(os.path.join(folder, name), delimiter=",", names=True)
            cols["time"] = data["time"]
            for c in data.dtype.names[1:]:
                cols[f"{name[:-4]}.{c}"] = data[c]
    return cols


def difference(res, cols):
    """max |fmpy result − csv| over every output column."""
    names = [n for n in cols if n != "time"]
    assert len(res) == len(cols["time"]), (len(res), len(cols["time"]))
    return max(float(np.max(np.abs(res[n] - cols[n]))) for n in names + ["time"])


def refused(call):
    """"accepted", or the exception and the message the FMU logged (fmpy prints it)."""
    log = io.StringIO()
    with contextlib.redirect_stdout(log):
        try:
            call()
            return "accepted"
        except Exception as e:  # fmpy's FMICallException
            return f"{type(e).__name__}: {e} | {log.getvalue().strip()}"


def slave_of(unzipped, md, name):
    s = FMU2Slave(guid=md.guid, unzipDirectory=unzipped,
                  modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
    s.instantiate()
    return s


def main():
    fmu, fmu2, every2_dir, fx3_dir, delayed_dir = sys.argv[1:6]
    md = read_model_description(fmu)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    h, stop = float(md.defaultExperiment.stepSize), float(md.defaultExperiment.stopTime)
    out = {}

    # the FMI 2.0 state machine
    unzipped = extract(fmu)
    s = slave_of(unzipped, md, "calls")
    out["enter_before_setup"] = refused(lambda: s.enterInitializationMode())
    out["get_before_init"] = refused(lambda: s.getReal([vr["motor.reaction"]]))
    s.setupExperiment(startTime=0.0)
    out["step_before_init"] = refused(lambda: s.doStep(0.0, h))
    s.enterInitializationMode()
    out["step_in_init"] = refused(lambda: s.doStep(0.0, h))
    s.exitInitializationMode()
    out["step"] = refused(lambda: s.doStep(0.0, h))
    out["enter_after_steps"] = refused(lambda: s.enterInitializationMode())
    out["exit_after_steps"] = refused(lambda: s.exitInitializationMode())
    out["setup_after_steps"] = refused(lambda: s.setupExperiment(startTime=0.0))
    out["set_999"] = refused(lambda: s.setReal([999], [1.0]))
    out["get_999"] = refused(lambda: s.getReal([999]))
    first = s.getReal([vr["motor.reaction"]])
    s.terminate()
    out["step_after_terminate"] = refused(lambda: s.doStep(h, h))
    out["set_after_terminate"] = refused(lambda: s.setReal([vr["push.fy"]], [1.0]))
    out["get_after_terminate"] = refused(lambda: s.getReal([vr["motor.reaction"]]))
    s.reset()
    out["step_after_reset"] = refused(lambda: s.doStep(0.0, h))
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    s.exitInitializationMode()
    s.doStep(0.0, h)
    out["after_reset_difference"] = abs(s.getReal([vr["motor.reaction"]])[0] - first[0])
    s.terminate()
    s.freeInstance()

    # per-component load inputs: push.fx set in initialization mode, push.fy left to its table
    s = slave_of(unzipped, md, "component")
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    s.setReal([vr["push.fx"]], [3.0])
    s.exitInitializationMode()
    names = [v.name for v in md.modelVariables if v.causality == "output"]
    refs = [vr[n] for n in names]
    rows = [[0.0] + s.getReal(refs)]
    fy = []
    n = round(stop / h)
    for k in range(n):
        s.doStep(k * h, h)
        rows.append([(k + 1) * h] + s.getReal(refs))
        fy.append(s.getReal([vr["push.fy"]])[0] - 5.0 * min((k + 1) * h / 0.2, 1.0))
    s.terminate()
    s.freeInstance()
    fx3 = csv_columns(fx3_dir)
    rows = np.asarray(rows)
    out["component_difference"] = max(
        float(np.max(np.abs(rows[:, 1 + i] - fx3[c]))) for i, c in enumerate(names))
    out["unset_fy_vs_table"] = float(np.max(np.abs(fy)))

    # fmpy's simulate_fmu(input=…) sets u(t) before doStep(t, H): the table one step late
    sig = np.array([(t, 5.0 * min(t / 0.2, 1.0)) for t in np.arange(n + 1) * h],
                   dtype=[("time", np.float64), ("push.fy", np.float64)])
    res = simulate_fmu(fmu, stop_time=stop, output_interval=h, input=sig, output=names)
    out["fmpy_input_vs_delayed"] = difference(res, csv_columns(delayed_dir))

    # the missing body file of an incomplete FMU
    broken = extract(fmu)
    with open(os.path.join(broken, "resources", "scene.toml"), "a") as f:
        f.write('\n[[body]]\nname = "lost"\nformulation = "ffrf"\nfile = "bodies/1_lost.h5"\n')
    out["missing_body"] = refused(lambda: slave_of(broken, md, "broken"))
    shutil.rmtree(broken, ignore_errors=True)
    shutil.rmtree(unzipped, ignore_errors=True)

    # output_every = 2: the default experiment's step is 2 h, fmpy's default run works
    md2 = read_model_description(fmu2)
    out["every2_step_size"] = float(md2.defaultExperiment.stepSize)
    res = simulate_fmu(fmu2, output=[n for n in names])
    out["every2_difference"] = difference(res, csv_columns(every2_dir))
    print(json.dumps(out))


if __name__ == "__main__":
    main()
