"""The FMU of a scene checked with a real importer, fmpy (crates/runtime/tests/fmu_export.rs).

Arguments: the FMU, the folder of `simulate --csv` of the same scene, the folder of
`simulate --csv` of the scene whose drive is the `steps` table of the co-simulation below, the
index k1 of the communication step before which `hinge.velocity` is set, and the value set.
Prints one JSON object: validate_fmu's problems; the largest difference of `simulate_fmu`
against the CSV files; the largest difference of a FMU2Slave co-simulation loop that sets the
input mid-run against the steps scene; and what the FMU answered to bad calls.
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
from fmpy.validation import validate_fmu, validate_model_description


def csv_columns(folder):
    """{"<output>.<column>": values} and the times of every CSV file in `folder`."""
    cols, times = {}, None
    for name in sorted(os.listdir(folder)):
        if not name.endswith(".csv"):
            continue
        data = np.genfromtxt(os.path.join(folder, name), delimiter=",", names=True)
        times = data["time"]
        for c in data.dtype.names[1:]:
            cols[f"{name[:-4]}.{c}"] = data[c]
    return cols, times


def largest_difference(rows, names, cols):
    """max |fmu − csv| over all columns, rows = [[t, v...]]."""
    rows = np.asarray(rows)
    return max(float(np.max(np.abs(rows[:, 1 + i] - cols[n]))) for i, n in enumerate(names))


def main():
    fmu, ref_dir, steps_dir, k1, u1 = sys.argv[1:6]
    k1, u1 = int(k1), float(u1)
    md = read_model_description(fmu)
    # the archive and schema, then the variable names and the model structure as well
    out = {"problems": validate_fmu(fmu) + validate_model_description(
        md, validate_variable_names=True, validate_model_structure=True)}
    vr = {v.name: v.valueReference for v in md.modelVariables}
    out["units"] = {v.name: v.unit for v in md.modelVariables}
    out["causality"] = {v.name: v.causality for v in md.modelVariables}
    h, stop = float(md.defaultExperiment.stepSize), float(md.defaultExperiment.stopTime)
    ref, ref_t = csv_columns(ref_dir)
    names = sorted(ref)

    # fmpy's own co-simulation driver, one communication step per scene step
    res = simulate_fmu(fmu, stop_time=stop, output_interval=h, output=names)
    out["simulate_rows"] = [len(res), len(ref_t)]
    out["simulate_time_difference"] = float(np.max(np.abs(res["time"] - ref_t)))
    out["simulate_difference"] = max(float(np.max(np.abs(res[n] - ref[n]))) for n in names)

    # a co-simulation loop on the low-level API, hinge.velocity set before step k1
    unzipped = extract(fmu)
    slave = FMU2Slave(guid=md.guid, unzipDirectory=unzipped,
                      modelIdentifier=md.coSimulation.modelIdentifier, instanceName="arm")
    slave.instantiate()
    slave.setupExperiment(startTime=0.0)
    slave.enterInitializationMode()
    slave.exitInitializationMode()
    refs = [vr[n] for n in names]
    rows = [[0.0] + slave.getReal(refs)]
    n = round(stop / h)
    for k in range(n):
        if k == k1:
            slave.setReal([vr["hinge.velocity"]], [u1])
        slave.doStep(currentCommunicationPoint=k * h, communicationStepSize=h)
        rows.append([(k + 1) * h] + slave.getReal(refs))
    steps, _ = csv_columns(steps_dir)
    out["cosim_difference"] = largest_difference(rows, names, steps)
    out["cosim_vs_plain"] = largest_difference(rows, names, ref)

    # bad calls: a status (fmpy raises on fmi2Error) and the logged message, never a crash
    def refused(call):
        log = io.StringIO()
        with contextlib.redirect_stdout(log):
            try:
                call()
                return "accepted"
            except Exception as e:  # fmpy's FMICallException
                return f"{type(e).__name__}: {e} | {log.getvalue().strip()}"

    out["nan_input"] = refused(lambda: slave.setReal([vr["hinge.velocity"]], [float("nan")]))
    out["bad_reference"] = refused(lambda: slave.getReal([99999]))
    out["bad_step"] = refused(lambda: slave.doStep(currentCommunicationPoint=n * h,
                                                   communicationStepSize=0.3 * h))
    out["after_error"] = refused(lambda: slave.doStep(currentCommunicationPoint=n * h,
                                                      communicationStepSize=h))
    slave.terminate()
    slave.freeInstance()

    # a missing scene file in the resources: fmi2Instantiate returns null
    os.remove(os.path.join(unzipped, "resources", "scene.toml"))
    broken = FMU2Slave(guid=md.guid, unzipDirectory=unzipped,
                       modelIdentifier=md.coSimulation.modelIdentifier, instanceName="broken")
    out["missing_scene"] = refused(lambda: broken.instantiate())
    shutil.rmtree(unzipped, ignore_errors=True)
    print(json.dumps(out))


if __name__ == "__main__":
    main()
