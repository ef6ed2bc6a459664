#!/usr/bin/env python3
"""Peer benchmark: Exudyn's native reduced FFRF (ObjectFFRFreducedOrder, C++) on the chain of N
flexible links of src/chain.rs (bench-chain): N copies of one Craig-Bampton body file (the bundled
hex8 block, interfaces `left` at x = 0 and `right` at x = 1, first k columns), laid out along x,
link 0's left face hinged to the ground and each link's left face hinged to the previous link's
right face (ObjectJointRevoluteZ, global z), gravity (0, -9.81, 0), from rest.

Markers as Exudyn's FFRF examples recommend for interfaces: MarkerSuperElementRigid on the four
corner nodes of each end face with equal weights (their mean is the face centre, so no offset).
Solver: generalized-alpha rho_inf = 0.8, index 3, h and step count as given, Newton relative and
absolute tolerance 1e-10, EigenSparse linear solver.

Timed: mbs.SolveDynamic only (initial accelerations included), best of --repeat, each on a freshly
built system; model building is excluded. `us_per_step` is the process CPU time (time.process_time:
all threads, not the time spent waiting for a core on a shared machine), `wall_us_per_step` the
wall clock. Single-threaded (OMP/OPENBLAS/MKL = 1). One sensor
(storeInternal) records the last link's node 53 (1, 0.05, 0.05) position every step; its
history is written as time,x,y,z rows to --tip-dir/chain_<N>.csv when given.

Everything Exudyn gets is read from the body file with h5py (mesh nodes, M-bar = M_s (x) I3 from
/fe/mass_scalar, K-bar from /fe/stiffness, the first k columns of /modes/basis and their
/modes/eigenvalues, /interfaces/{left,right}/nodes); nothing is recomputed.

Usage (repository root):
  .venv/bin/python benches/peers/chain_peers.py --body link.h5 --links 1,4,16,64 [--modes 16]
      [--steps 200] [--step 1e-3] [--repeat 1] [--tip-dir DIR] [--out FILE]
"""
import os

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_v] = "1"

import argparse  # noqa: E402
import json  # noqa: E402
import platform  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402

import h5py  # noqa: E402
import numpy as np  # noqa: E402
import scipy.sparse as sp  # noqa: E402

import exudyn as exu  # noqa: E402
import exudyn.FEM as FEM  # noqa: E402
import exudyn.itemInterface as eii  # noqa: E402

GRAVITY = [0.0, -9.81, 0.0]
RHO_INF = 0.8
NEWTON_TOL = 1e-10
#: 0-based mesh node at (1, 0.05, 0.05): the centre of `right` (src/chain.rs's tip_deflection node)
TIP_NODE = 53


def _csr(g):
    return sp.csr_matrix((g["data"][:], g["indices"][:], g["indptr"][:]),
                         shape=tuple(int(s) for s in g.attrs["shape"]))


def load_body(path):
    """Nodes, M-bar, K-bar, basis, eigenvalues and the two interfaces' nodes of a body file."""
    with h5py.File(path, "r") as f:
        if f.attrs.get("format") != "flexbody-body":
            raise SystemExit(f"{path}: not a flexbody body file")
        if "fe" not in f:
            raise SystemExit(f"{path}: no /fe group (reduce it with --for ffrf,ffrf-full)")
        origin = np.array(f["invariants/ffrf"].attrs["frame_origin"], dtype=float)
        if np.abs(origin).max() != 0.0:
            raise SystemExit(f"{path}: FFRF frame origin {origin} is not the mesh origin")
        return {
            "nodes": f["mesh/nodes"][:],
            "Mbar": sp.csr_matrix(sp.kron(_csr(f["fe/mass_scalar"]), sp.identity(3))),
            "K": _csr(f["fe/stiffness"]),
            "psi": f["modes/basis"][:],
            "eigenvalues": f["modes/eigenvalues"][:],
            "left": f["interfaces/left/nodes"][:].astype(int),
            "right": f["interfaces/right/nodes"][:].astype(int),
        }


def corners(body, face):
    """The four nodes of interface `face` nearest its corners (y, z in {0, 0.1})."""
    ids = body[face]
    pts = body["nodes"][ids]
    picks = [int(ids[np.argmin(np.linalg.norm(pts[:, 1:] - [y, z], axis=1))]) for y in (0.0, 0.1) for z in (0.0, 0.1)]
    if len(set(picks)) != 4:
        raise SystemExit(f"interface {face}: corner nodes {picks} are not distinct")
    return picks


def cms_interface(body, k):
    """ObjectFFRFreducedOrderInterface on the file's matrices and its first k columns."""
    fem = FEM.FEMinterface()
    fem.nodes = {"Position": body["nodes"]}
    fem.massMatrix = body["Mbar"]
    fem.stiffnessMatrix = body["K"]
    fem.modeBasis = {"matrix": np.ascontiguousarray(body["psi"][:, :k]), "type": "NormalModes"}
    fem.eigenValues = body["eigenvalues"][:k].copy()
    return FEM.ObjectFFRFreducedOrderInterface(fem)


def build(body, cms, links):
    """The chain in a fresh Exudyn system; returns (SystemContainer, mbs, tip sensor)."""
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    left, right = corners(body, "left"), corners(body, "right")
    w = [0.25] * 4
    ground = mbs.AddObject(eii.ObjectGround())
    prev = mbs.AddMarker(eii.MarkerBodyRigid(bodyNumber=ground, localPosition=[0.0, 0.05, 0.05]))
    last = None
    for i in range(links):
        obj = cms.AddObjectFFRFreducedOrder(mbs, positionRef=[float(i), 0.0, 0.0], gravity=GRAVITY)
        b = obj["oFFRFreducedOrder"]
        m_left = mbs.AddMarker(eii.MarkerSuperElementRigid(bodyNumber=b, meshNodeNumbers=left, weightingFactors=w))
        mbs.AddObject(eii.ObjectJointRevoluteZ(markerNumbers=[prev, m_left]))
        prev = mbs.AddMarker(eii.MarkerSuperElementRigid(bodyNumber=b, meshNodeNumbers=right, weightingFactors=w))
        last = b
    sensor = mbs.AddSensor(eii.SensorSuperElement(bodyNumber=last, meshNodeNumber=TIP_NODE, storeInternal=True,
                                                  writeToFile=False,
                                                  outputVariableType=exu.OutputVariableType.Position))
    mbs.Assemble()
    return SC, mbs, sensor


def settings(steps, h):
    """Exudyn simulation settings (EigenSparse, index 3, rho_inf 0.8, Newton 1e-10) and their record."""
    ss = exu.SimulationSettings()
    ti = ss.timeIntegration
    ti.numberOfSteps = steps
    ti.endTime = steps * h
    ti.generalizedAlpha.spectralRadius = RHO_INF
    ti.generalizedAlpha.computeInitialAccelerations = True
    ti.generalizedAlpha.useIndex2Constraints = False
    ti.generalizedAlpha.useNewmark = False
    ti.newton.relativeTolerance = NEWTON_TOL
    ti.newton.absoluteTolerance = NEWTON_TOL
    ti.adaptiveStep = False
    ti.verboseMode = 0
    ss.linearSolver.solverType = exu.LinearSolverType.EigenSparse
    ss.solution.file.write = False
    ss.solution.file.writePeriod = 1e9
    ss.solution.sensors.writePeriod = h
    ss.show.computationTime = False
    ss.show.statistics = False
    rec = {
        "solver": "mbs.SolveDynamic(solverType=exu.DynamicSolverType.GeneralizedAlpha)",
        "endTime": ti.endTime, "numberOfSteps": steps, "stepSize": h, "spectralRadius": RHO_INF,
        "newton_tolerance": NEWTON_TOL, "linearSolverType": str(ss.linearSolver.solverType),
        "index": "index 3 (position-level constraints)",
    }
    return ss, rec


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--body", required=True)
    ap.add_argument("--links", default="1,4,16,64")
    ap.add_argument("--modes", type=int, default=16)
    ap.add_argument("--steps", type=int, default=200)
    ap.add_argument("--step", type=float, default=1e-3)
    ap.add_argument("--repeat", type=int, default=1)
    ap.add_argument("--tip-dir", default=None)
    ap.add_argument("--out", default=None)
    a = ap.parse_args()
    body = load_body(a.body)
    if a.modes > body["psi"].shape[1]:
        raise SystemExit(f"{a.body}: {body['psi'].shape[1]} columns, --modes {a.modes}")
    cms = cms_interface(body, a.modes)
    _, rec = settings(a.steps, a.step)
    res = {
        "peer": "exudyn ObjectFFRFreducedOrder (native C++), MarkerSuperElementRigid on 4 corner nodes per face",
        "exudyn_version": exu.__version__, "python": platform.python_version(),
        "machine": platform.processor() or platform.machine(),
        "body": os.path.abspath(a.body), "modes": a.modes, "steps": a.steps,
        "timed": "mbs.SolveDynamic only (incl. initial accelerations), process CPU time, best of %d" % a.repeat,
        "solver_settings": rec, "results": {},
    }
    for n in [int(x) for x in a.links.split(",")]:
        best = None
        for _ in range(a.repeat):
            _, mbs, sensor = build(body, cms, n)
            ss, _ = settings(a.steps, a.step)
            t0, c0 = time.perf_counter(), time.process_time()
            ok = mbs.SolveDynamic(ss, solverType=exu.DynamicSolverType.GeneralizedAlpha)
            wall, dt = time.perf_counter() - t0, time.process_time() - c0
            if ok is False:
                raise SystemExit(f"Exudyn: SolveDynamic failed for {n} links")
            it = mbs.sys["dynamicSolver"].it if "dynamicSolver" in mbs.sys else None
            if best is None or dt < best[0]:
                best = (dt, wall, int(it.newtonStepsCount) if it else None,
                        np.asarray(mbs.GetSensorStoredData(sensor)))
        dt, wall, nit, tip = best
        res["results"][str(n)] = {"coordinates": n * (7 + a.modes), "cpu_seconds": dt, "wall_seconds": wall,
                                  "us_per_step": 1e6 * dt / a.steps, "wall_us_per_step": 1e6 * wall / a.steps,
                                  "newton_iterations": nit}
        if a.tip_dir:
            os.makedirs(a.tip_dir, exist_ok=True)
            with open(os.path.join(a.tip_dir, f"chain_{n}.csv"), "w") as f:
                f.write("time,x,y,z\n")
                for row in tip:
                    f.write(",".join(repr(float(v)) for v in row) + "\n")
        print(f"exudyn chain N={n:3d}: {1e6 * dt / a.steps:.0f} us/step ({nit} Newton its)", file=sys.stderr)
    text = json.dumps(res, indent=1)
    if a.out:
        with open(a.out, "w") as f:
            f.write(text + "\n")
    else:
        print(text)


if __name__ == "__main__":
    main()
