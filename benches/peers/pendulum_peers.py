#!/usr/bin/env python3
"""Peer benchmark: Exudyn's native reduced FFRF (ObjectFFRFreducedOrder, C++) on the flexible
pendulum scene of tests/reference/exudyn_pendulum.py (same body file, joint, gravity, solver
settings), for k = 8, 16, 32 modes.

Timed: mbs.SolveDynamic only (1000 generalized-alpha steps, computing the initial accelerations
included); model building (body file, Exudyn invariants, Assemble) is excluded. No file output
(solution and sensor write periods 1e9, no sensors). Single-threaded (OMP/OPENBLAS/MKL = 1,
set before numpy is imported). Best of --repeat runs, each on a freshly built system.

Variants (all the same mechanics):
  * revolute-z/interface: ObjectJointRevoluteZ, MarkerSuperElementRigid on all nodes of the left
    interface (what the reference uses);
  * generic/interface: ObjectJointGeneric (rotation about z free) on the same markers;
  * revolute-z/corners: MarkerSuperElementRigid on 4 left-face corner nodes (equivalent because the
    left nodes have zero modal displacement; Exudyn's marker cost grows with its node count);
  * revolute-z/interface/newton-default: Exudyn's default Newton tolerances (relative 1e-8,
    absolute 1e-10) instead of the reference's 1e-10 / 1e-10.

Prints a JSON dict (or writes it with --out FILE).

Usage (repository root):
  .venv/bin/python benches/peers/pendulum_peers.py [--modes 8,16,32] [--repeat 3] [--out FILE]
"""
import os

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_v] = "1"

import argparse  # noqa: E402
import json  # noqa: E402
import platform  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "tests", "reference"))
import exudyn_pendulum as ep  # noqa: E402

#: (name, joint, marker, Newton relative tolerance or None for the reference's)
VARIANTS = [
    ("revolute-z/interface", "revolute-z", "interface", None),
    ("generic/interface", "generic", "interface", None),
    ("revolute-z/corners", "revolute-z", "corners", None),
    ("revolute-z/interface/newton-default", "revolute-z", "interface", 1e-8),
]


def time_variant(body, k, joint, marker, rel_tol, repeat):
    """Best-of-`repeat` wall time (s) of SolveDynamic and the Newton iterations of that run."""
    best = None
    for _ in range(repeat):
        _, mbs, _ = ep.build(body, k, joint=joint, marker=marker, sensor=False)
        ss, _ = ep.settings(write_sensors=False)
        if rel_tol is not None:
            ss.timeIntegration.newton.relativeTolerance = rel_tol
        t, nit, njac = ep.solve(mbs, ss)
        if best is None or t < best[0]:
            best = (t, nit, njac)
    return best


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--mesh", default=ep.MESH)
    ap.add_argument("--modes", default="8,16,32")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--variants", default=",".join(v[0] for v in VARIANTS),
                    help="comma-separated subset of: " + ", ".join(v[0] for v in VARIANTS))
    ap.add_argument("--out", default=None, help="write the JSON here instead of stdout")
    a = ap.parse_args()
    ks = [int(x) for x in a.modes.split(",")]
    wanted = a.variants.split(",")
    unknown = [w for w in wanted if w not in {v[0] for v in VARIANTS}]
    if unknown:
        raise SystemExit(f"unknown variant(s) {unknown}; known: {[v[0] for v in VARIANTS]}")

    with tempfile.TemporaryDirectory() as tmp:
        path, cmdline = ep.make_body(a.mesh, tmp)
        body = ep.load_body(path)
    _, srec = ep.settings(write_sensors=False)
    n_steps = srec["numberOfSteps"]
    res = {
        "peer": "exudyn ObjectFFRFreducedOrder (native C++)",
        "exudyn_version": ep.exu.__version__,
        "python": platform.python_version(),
        "machine": platform.processor() or platform.machine(),
        "threads": {v: os.environ[v] for v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")},
        "mesh": a.mesh,
        "mesh_sha256": ep.sha256_of(a.mesh),
        "reduce_command": cmdline,
        "left_interface_nodes": int(len(body["left_nodes"])),
        "steps": n_steps,
        "timed": "mbs.SolveDynamic only (incl. initial accelerations), best of %d" % a.repeat,
        "solver_settings": srec,
        "results": {},
    }
    for name, joint, marker, rel_tol in VARIANTS:
        if name not in wanted:
            continue
        rows = {}
        for k in ks:
            t, nit, njac = time_variant(body, k, joint, marker, rel_tol, a.repeat)
            rows[str(k)] = {"coordinates": 7 + k, "solve_seconds": t, "ms_per_step": 1e3 * t / n_steps,
                            "newton_iterations": nit, "jacobians": njac}
            print(f"{name:38s} k={k:2d}: {1e3 * t / n_steps:.3f} ms/step ({nit} Newton its)", file=sys.stderr)
        res["results"][name] = rows
    text = json.dumps(res, indent=1)
    if a.out:
        with open(a.out, "w") as f:
            f.write(text + "\n")
    else:
        print(text)


if __name__ == "__main__":
    main()
