#!/usr/bin/env python3
"""Peer benchmark: Exudyn's native reduced FFRF (ObjectFFRFreducedOrder, C++) on the spinning
rotor of data/scenes/rotor.toml (bench-rotor).

The scene: a free-free reduced steel shaft (a flexbody body file of data/meshes/rotor_hex8.msh:
`reduce ... --modes 8 --interface left:rbe3 --interface right:rbe3`; the first 8 modes are used),
body x along global z (rotationMatrixRef = R_y(-90 deg)), spinning at 50 Hz about global z
(initialAngularVelocity, global), on two radial bearings: ObjectConnectorCartesianSpringDamper
between a ground marker at the bearing seat and a MarkerSuperElementPosition over the nodes of the
interface with the body file's weights (flexbody's interface marker point is the same weighted
mean), stiffness [2e8, 2e8, 0] N/m, damping [400, 400, 0] N s/m in global axes; native gravity
(0, -9.81, 0) (free-free modes: M_PhitPsi = 0, so Exudyn's gravity is exact here); generalized-alpha
rho_inf = 0.5, h = 1e-4 s, `--steps` steps.

Everything Exudyn gets is read from the body file with h5py (nodes, M-bar = M_s (x) I3, K-bar, the
first k columns of /modes/basis and their eigenvalues); no modes are recomputed.

Timed: mbs.SolveDynamic only (initial accelerations included), no file output, single-threaded,
the "fast" Exudyn module (sys.exudynFast = True, range checks off, as Exudyn's docs recommend for
speed), dense linear solver (EXUdense: 15 coordinates). Variants, best of --repeat each:
  * modified: Exudyn's default modified Newton, Newton tolerances relative = absolute = 1e-10;
  * modified/default-tolerance: the same with Exudyn's default tolerances (relative 1e-8);
  * full: full Newton (useModifiedNewton = False), tolerances 1e-10.
Recorded per variant: seconds, us/step, Newton iterations, Jacobian evaluations (the refreshes of
Exudyn's iteration matrix), and for the first variant the mid-span node's global position every
step (to compare the motion with flexbody's).

Usage (repository root):
  .venv/bin/python benches/peers/rotor_peers.py --body out/rotor.h5 [--modes 8] [--steps 1000]
      [--repeat 3] [--out FILE]
"""
import os
import sys

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_v] = "1"

import argparse  # noqa: E402
import json  # noqa: E402
import platform  # noqa: E402
import time  # noqa: E402

import h5py  # noqa: E402
import numpy as np  # noqa: E402
import scipy.sparse as sp  # noqa: E402

sys.exudynFast = True
import exudyn as exu  # noqa: E402
import exudyn.FEM as FEM  # noqa: E402
import exudyn.itemInterface as eii  # noqa: E402

STEP = 1e-4
RHO_INF = 0.5
SPIN = 2.0 * np.pi * 50.0  # rad/s about global z
GRAVITY = [0.0, -9.81, 0.0]
STIFFNESS = [2e8, 2e8, 0.0]
DAMPING = [400.0, 400.0, 0.0]
# body x (the shaft axis) along global z: rotation about y by -90 degrees
ROTATION = np.array([[0.0, 0.0, -1.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0]])
CENTRE = (0.3, 0.0, 0.0)  # body-frame point of the mid-span output node

VARIANTS = [
    ("modified", True, 1e-10),
    ("modified/default-tolerance", True, None),
    ("full", False, 1e-10),
]


def _csr(g):
    return sp.csr_matrix((g["data"][:], g["indices"][:], g["indptr"][:]),
                         shape=tuple(int(s) for s in g.attrs["shape"]))


def load_body(path, k):
    with h5py.File(path, "r") as f:
        if f.attrs.get("format") != "flexbody-body":
            raise SystemExit(f"{path}: not a flexbody body file")
        if f["modes/basis"].shape[1] < k:
            raise SystemExit(f"{path}: {f['modes/basis'].shape[1]} modes stored, {k} asked")
        if "fe" not in f:
            raise SystemExit(f"{path}: no /fe group (reduce with --for ffrf,ffrf-full)")
        body = {
            "nodes": f["mesh/nodes"][:],
            "Mbar": sp.csr_matrix(sp.kron(_csr(f["fe/mass_scalar"]), sp.identity(3))),
            "K": _csr(f["fe/stiffness"]),
            "psi": np.ascontiguousarray(f["modes/basis"][:, :k]),
            "eigenvalues": f["modes/eigenvalues"][:k].copy(),
            "interfaces": {n: (f["interfaces"][n]["nodes"][:].astype(int), f["interfaces"][n]["weights"][:],
                               np.array(f["interfaces"][n].attrs["reference_point"], dtype=float))
                           for n in ("left", "right")},
        }
    d = np.linalg.norm(body["nodes"] - np.array(CENTRE), axis=1)
    body["centre"] = int(np.argmin(d))
    if d[body["centre"]] > 1e-9:
        raise SystemExit(f"{path}: no mesh node at the mid-span point {CENTRE}")
    return body


def build(body):
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    fem = FEM.FEMinterface()
    fem.nodes = {"Position": body["nodes"]}
    fem.massMatrix = body["Mbar"]
    fem.stiffnessMatrix = body["K"]
    fem.modeBasis = {"matrix": body["psi"], "type": "NormalModes"}
    fem.eigenValues = body["eigenvalues"]
    cms = FEM.ObjectFFRFreducedOrderInterface(fem)
    obj = cms.AddObjectFFRFreducedOrder(mbs, positionRef=[0.0, 0.0, 0.0], initialVelocity=[0.0, 0.0, 0.0],
                                        rotationMatrixRef=ROTATION, initialAngularVelocity=[0.0, 0.0, SPIN],
                                        gravity=GRAVITY)
    b = obj["oFFRFreducedOrder"]
    ground = mbs.AddObject(eii.ObjectGround())
    for name in ("left", "right"):
        nodes, w, ref = body["interfaces"][name]
        m_body = mbs.AddMarker(eii.MarkerSuperElementPosition(bodyNumber=b, meshNodeNumbers=[int(i) for i in nodes],
                                                              weightingFactors=list(map(float, w))))
        seat = ROTATION @ (w @ body["nodes"][nodes])
        m_ground = mbs.AddMarker(eii.MarkerBodyPosition(bodyNumber=ground, localPosition=list(seat)))
        mbs.AddObject(eii.ObjectConnectorCartesianSpringDamper(markerNumbers=[m_ground, m_body],
                                                               stiffness=STIFFNESS, damping=DAMPING))
    sensor = mbs.AddSensor(eii.SensorSuperElement(bodyNumber=b, meshNodeNumber=body["centre"], storeInternal=True,
                                                  writeToFile=False, outputVariableType=exu.OutputVariableType.Position))
    mbs.Assemble()
    return SC, mbs, sensor


def settings(steps, modified, tol, sensors):
    ss = exu.SimulationSettings()
    ti = ss.timeIntegration
    ti.numberOfSteps = steps
    ti.endTime = steps * STEP
    ti.generalizedAlpha.spectralRadius = RHO_INF
    ti.generalizedAlpha.computeInitialAccelerations = True
    ti.newton.useModifiedNewton = modified
    if tol is not None:
        ti.newton.relativeTolerance = tol
        ti.newton.absoluteTolerance = tol
    ti.adaptiveStep = False
    ti.verboseMode = 0
    ss.linearSolver.solverType = exu.LinearSolverType.EXUdense
    ss.solution.file.write = False
    ss.solution.file.writePeriod = 1e9
    ss.solution.sensors.writePeriod = STEP if sensors else 1e9
    ss.show.computationTime = False
    ss.show.statistics = False
    return ss


def solve(body, steps, modified, tol, sensors):
    _, mbs, sensor = build(body)
    ss = settings(steps, modified, tol, sensors)
    t0 = time.perf_counter()
    ok = mbs.SolveDynamic(ss, solverType=exu.DynamicSolverType.GeneralizedAlpha)
    dt = time.perf_counter() - t0
    if ok is False:
        raise SystemExit("Exudyn: SolveDynamic failed")
    it = mbs.sys["dynamicSolver"].it
    centre = np.asarray(mbs.GetSensorStoredData(sensor)) if sensors else None
    return dt, int(it.newtonStepsCount), int(it.newtonJacobiCount), centre


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--body", required=True)
    ap.add_argument("--modes", type=int, default=8)
    ap.add_argument("--steps", type=int, default=1000)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--out", default=None)
    a = ap.parse_args()
    body = load_body(a.body, a.modes)
    res = {
        "peer": "exudyn ObjectFFRFreducedOrder (native C++, exudynFast)",
        "exudyn_version": exu.__version__,
        "python": platform.python_version(),
        "machine": platform.processor() or platform.machine(),
        "body": a.body,
        "modes": a.modes,
        "coordinates": 7 + a.modes,
        "steps": a.steps,
        "step": STEP,
        "rho_inf": RHO_INF,
        "timed": f"mbs.SolveDynamic only (incl. initial accelerations), best of {a.repeat}",
        "centre_node": body["centre"],
        "results": {},
    }
    for i, (name, modified, tol) in enumerate(VARIANTS):
        best = None
        for _ in range(a.repeat):
            r = solve(body, a.steps, modified, tol, sensors=False)
            if best is None or r[0] < best[0]:
                best = r
        t, nit, njac, _ = best
        res["results"][name] = {"solve_seconds": t, "us_per_step": 1e6 * t / a.steps, "newton_iterations": nit,
                                "jacobians": njac, "modified_newton": modified,
                                "tolerance": tol if tol is not None else "exudyn default (relative 1e-8, absolute 1e-10)"}
        print(f"{name:28s}: {1e6 * t / a.steps:.1f} us/step, {nit} Newton its, {njac} Jacobians", file=sys.stderr)
        if i == 0:
            _, _, _, centre = solve(body, a.steps, modified, tol, sensors=True)
            res["centre"] = centre.tolist()  # rows time, x, y, z (m, global)
    text = json.dumps(res, indent=1)
    if a.out:
        with open(a.out, "w") as f:
            f.write(text + "\n")
    else:
        print(text)


if __name__ == "__main__":
    main()
