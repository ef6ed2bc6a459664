#!/usr/bin/env python3
"""Peer benchmark: the slider-crank of data/scenes/slider_crank.toml in Exudyn — the conrod as
Exudyn's native reduced FFRF (ObjectFFRFreducedOrder, C++) on the same body file's modes, a rigid
crank and a rigid slider (ObjectRigidBody, Euler parameters), revolute joints ObjectJointRevoluteZ
and the guide ObjectJointPrismaticX.

What Exudyn gets from the body file (h5py): /mesh/nodes, M-bar = M_s (x) I3 from /fe/mass_scalar,
K-bar from /fe/stiffness, the first --modes columns of /modes/basis and their eigenvalues (no
modes recomputed), and the interfaces `left` and `right`: the conrod's joint markers are
MarkerSuperElementRigid over all nodes of each face with the file's weights, offset to the face's
reference point (Exudyn's documentation recommends interface markers over the face nodes). Native
gravity (LoadMassProportional through the objects' `gravity`; it leaves out the modal part of the
conrod's gravity moment, docs/runtime.md "Gravity and the peer").

Solver: generalized-alpha (index 3), rho_inf, h and end time of the scene, Newton relative and
absolute tolerance 1e-10, initial accelerations computed; two runs: Exudyn's default linear solver
(EXUdense in this version) and its sparse one (EigenSparse).
Timed: mbs.SolveDynamic only (model building and Assemble excluded), best of --repeat runs, each
on a freshly built system, single-threaded (OMP/OPENBLAS/MKL = 1 before numpy is imported). No
file output. The slider's final position is returned for a sanity check against flexbody.

Usage (repository root; the body file from the scene's `reduce` line):
  .venv/bin/python benches/peers/slider_crank_peers.py out/conrod_cb.h5 [--modes 10] [--repeat 3]
      [--end-time 0.5] [--step 1e-3] [--rho-inf 0.8] [--out FILE]
"""
import os

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_v] = "1"

import argparse  # noqa: E402
import json  # noqa: E402
import math  # noqa: E402
import platform  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402

import h5py  # noqa: E402
import numpy as np  # noqa: E402
import scipy.sparse as sp  # noqa: E402

import exudyn as exu  # noqa: E402
import exudyn.FEM as FEM  # noqa: E402
import exudyn.itemInterface as eii  # noqa: E402
from exudyn.rigidBodyUtilities import RigidBodyInertia, RotationMatrixZ  # noqa: E402

GRAVITY = [0.0, -9.81, 0.0]
#: The scene's geometry (data/scenes/slider_crank.toml): crank pivot, crank length and angle.
PIVOT = np.array([0.0, 0.0, 0.05])
CRANK = 0.2
CRANK_DEG = 60.0


def _csr(g):
    return sp.csr_matrix((g["data"][:], g["indices"][:], g["indptr"][:]),
                         shape=tuple(int(s) for s in g.attrs["shape"]))


def load_body(path):
    """Nodes, M-bar, K-bar, modes, eigenvalues and the two interfaces of a flexbody body file."""
    with h5py.File(path, "r") as f:
        if "fe" not in f:
            raise SystemExit(f"{path}: no /fe group; reduce it with --for ffrf,ffrf-full")
        body = {
            "nodes": f["mesh/nodes"][:],
            "Mbar": sp.csr_matrix(sp.kron(_csr(f["fe/mass_scalar"]), sp.identity(3))),
            "K": _csr(f["fe/stiffness"]),
            "psi": f["modes/basis"][:],
            "eigenvalues": f["modes/eigenvalues"][:],
        }
        for name in ("left", "right"):
            g = f[f"interfaces/{name}"]
            body[name] = (g["nodes"][:].astype(int), g["weights"][:],
                          np.array(g.attrs["reference_point"], dtype=float))
    return body


def geometry():
    """Crank pin, conrod origin and inclination (rad), slider position: the scene's numbers."""
    a = math.radians(CRANK_DEG)
    pin = np.array([CRANK * math.cos(a), CRANK * math.sin(a)])
    beta = math.asin(pin[1] / 1.0)
    origin = np.array([pin[0] - 0.05 * math.sin(beta), pin[1] - 0.05 * math.cos(beta), 0.0])
    slider = np.array([pin[0] + math.cos(beta), 0.0, 0.05])
    return a, origin, -beta, slider


def build(body, k):
    """The slider-crank in a fresh Exudyn system; returns (SystemContainer, mbs, slider node)."""
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    fem = FEM.FEMinterface()
    fem.nodes = {"Position": body["nodes"]}
    fem.massMatrix = body["Mbar"]
    fem.stiffnessMatrix = body["K"]
    fem.modeBasis = {"matrix": np.ascontiguousarray(body["psi"][:, :k]), "type": "NormalModes"}
    fem.eigenValues = body["eigenvalues"][:k].copy()
    cms = FEM.ObjectFFRFreducedOrderInterface(fem)
    crank_angle, origin, rod_angle, slider_pos = geometry()
    rod = cms.AddObjectFFRFreducedOrder(mbs, positionRef=list(origin),
                                        rotationMatrixRef=RotationMatrixZ(rod_angle), gravity=GRAVITY)
    rod_obj = rod["oFFRFreducedOrder"]

    def face_marker(name):
        nodes, w, ref = body[name]
        offset = ref - w @ body["nodes"][nodes]
        return mbs.AddMarker(eii.MarkerSuperElementRigid(bodyNumber=rod_obj, meshNodeNumbers=[int(i) for i in nodes],
                                                         weightingFactors=list(map(float, w)), offset=list(offset)))

    m_left, m_right = face_marker("left"), face_marker("right")
    crank_inertia = RigidBodyInertia(mass=2.0, inertiaTensor=np.diag([1e-4, 6.7e-3, 6.7e-3]),
                                     com=[0.1, 0.0, 0.0], inertiaTensorAtCOM=True)
    crank = mbs.CreateRigidBody(referencePosition=list(PIVOT), referenceRotationMatrix=RotationMatrixZ(crank_angle),
                                inertia=crank_inertia, gravity=GRAVITY)
    slider_inertia = RigidBodyInertia(mass=5.0, inertiaTensor=np.diag([0.01, 0.01, 0.01]), com=[0.0, 0.0, 0.0],
                                      inertiaTensorAtCOM=True)
    slider = mbs.CreateRigidBody(referencePosition=list(slider_pos), inertia=slider_inertia, gravity=GRAVITY)
    ground = mbs.AddObject(eii.ObjectGround())
    m_pivot_ground = mbs.AddMarker(eii.MarkerBodyRigid(bodyNumber=ground, localPosition=list(PIVOT)))
    m_pivot = mbs.AddMarker(eii.MarkerBodyRigid(bodyNumber=crank, localPosition=[0.0, 0.0, 0.0]))
    m_pin = mbs.AddMarker(eii.MarkerBodyRigid(bodyNumber=crank, localPosition=[CRANK, 0.0, 0.0]))
    m_slider = mbs.AddMarker(eii.MarkerBodyRigid(bodyNumber=slider, localPosition=[0.0, 0.0, 0.0]))
    m_guide = mbs.AddMarker(eii.MarkerBodyRigid(bodyNumber=ground, localPosition=list(slider_pos)))
    mbs.AddObject(eii.ObjectJointRevoluteZ(markerNumbers=[m_pivot_ground, m_pivot]))
    mbs.AddObject(eii.ObjectJointRevoluteZ(markerNumbers=[m_pin, m_left]))
    mbs.AddObject(eii.ObjectJointRevoluteZ(markerNumbers=[m_right, m_slider]))
    mbs.AddObject(eii.ObjectJointPrismaticX(markerNumbers=[m_guide, m_slider]))
    mbs.Assemble()
    node = mbs.GetObject(slider)["nodeNumber"]
    return SC, mbs, node


def settings(end_time, step, rho_inf, solver):
    """Exudyn simulation settings with linear solver `solver` ("dense": EXUdense, Exudyn's default
    here; "sparse": EigenSparse) and the same as a plain dict for the JSON."""
    ss = exu.SimulationSettings()
    ti = ss.timeIntegration
    ti.numberOfSteps = int(round(end_time / step))
    ti.endTime = end_time
    ti.generalizedAlpha.spectralRadius = rho_inf
    ti.generalizedAlpha.computeInitialAccelerations = True
    ti.generalizedAlpha.useIndex2Constraints = False
    ti.generalizedAlpha.useNewmark = False
    ti.newton.relativeTolerance = 1e-10
    ti.newton.absoluteTolerance = 1e-10
    ti.adaptiveStep = False
    ti.verboseMode = 0
    ss.solution.file.write = False
    ss.solution.file.writePeriod = 1e9
    ss.solution.sensors.writePeriod = 1e9
    ss.show.computationTime = False
    ss.show.statistics = False
    ss.linearSolver.solverType = {"dense": exu.LinearSolverType.EXUdense,
                                  "sparse": exu.LinearSolverType.EigenSparse}[solver]
    rec = {
        "solver": "mbs.SolveDynamic(solverType=exu.DynamicSolverType.GeneralizedAlpha)",
        "endTime": end_time, "numberOfSteps": int(ti.numberOfSteps), "stepSize": step,
        "spectralRadius": rho_inf, "newton_relative_and_absolute_tolerance": 1e-10,
        "linearSolverType": str(ss.linearSolver.solverType),
        "index": "index 3 (position-level constraints)",
    }
    return ss, rec


def solve(mbs, ss, node):
    """Integrate; (wall seconds of SolveDynamic, Newton iterations, Jacobians, slider position)."""
    t0 = time.perf_counter()
    ok = mbs.SolveDynamic(ss, solverType=exu.DynamicSolverType.GeneralizedAlpha)
    dt = time.perf_counter() - t0
    if ok is False:
        raise SystemExit("Exudyn: SolveDynamic failed")
    it = mbs.sys["dynamicSolver"].it if "dynamicSolver" in mbs.sys else None
    pos = [float(x) for x in mbs.GetNodeOutput(node, exu.OutputVariableType.Position)]
    return dt, (int(it.newtonStepsCount) if it else None), (int(it.newtonJacobiCount) if it else None), pos


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("body", help="body file of the conrod (reduce ... --for ffrf,ffrf-full)")
    ap.add_argument("--modes", type=int, default=10)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--end-time", type=float, default=0.5)
    ap.add_argument("--step", type=float, default=1e-3)
    ap.add_argument("--rho-inf", type=float, default=0.8)
    ap.add_argument("--out", default=None, help="write the JSON here instead of stdout")
    a = ap.parse_args()
    body = load_body(a.body)
    res = {
        "peer": "exudyn ObjectFFRFreducedOrder conrod + ObjectRigidBody crank and slider (native C++)",
        "exudyn_version": exu.__version__, "python": platform.python_version(),
        "machine": platform.processor() or platform.machine(),
        "body": a.body, "modes": a.modes, "coordinates": 7 + a.modes + 2 * 7,
        "interface_nodes": [int(len(body["left"][0])), int(len(body["right"][0]))],
        "timed": "mbs.SolveDynamic only (incl. initial accelerations), best of %d" % a.repeat,
        "results": {},
    }
    for solver in ("dense", "sparse"):
        best = None
        for _ in range(a.repeat):
            _, mbs, node = build(body, a.modes)
            ss, rec = settings(a.end_time, a.step, a.rho_inf, solver)
            run = solve(mbs, ss, node)
            if best is None or run[0] < best[0]:
                best = run
        t, nit, njac, pos = best
        steps = rec["numberOfSteps"]
        res["steps"] = steps
        res["results"][solver] = {
            "solver_settings": rec, "solve_seconds": t, "us_per_step": 1e6 * t / steps,
            "newton_iterations": nit, "jacobians": njac, "slider_final_position": pos,
        }
        print(f"exudyn slider-crank k={a.modes} {solver}: {1e6 * t / steps:.1f} us/step, {nit} Newton its, "
              f"{njac} jacobians", file=sys.stderr)
    text = json.dumps(res, indent=1)
    if a.out:
        with open(a.out, "w") as f:
            f.write(text + "\n")
    else:
        print(text)


if __name__ == "__main__":
    main()
