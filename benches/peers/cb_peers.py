#!/usr/bin/env python3
"""Peer timing for the Craig-Bampton benchmark: Exudyn's `FEMinterface.ComputeHurtyCraigBamptonModes`
on flexbody's own FE matrices of one mesh, one interface kind per process.

The mass and stiffness matrices are those flexbody assembles (steel), exported by
crates/reduce/examples/export_fe.rs exactly as tests/reference/exudyn_cb.py does (shared code in
exudyn_common.py; the export is cached in /tmp/flexbody_fe_<sha> and not timed). Exudyn gets the node
coordinates, M-bar = M_s (x) I3 and K-bar, the node sets of the interfaces (default left,right), and
computes the Hurty/Craig-Bampton basis with `nEigenModes` fixed-interface modes, interface 0's
static modes excluded (`excludeRigidBodyMotion=True`, the frame attached to interface 0, as
flexbody's default). Its sparse scipy path: RBE2 - `eigsh(K_ii, M_ii, sigma=0)` and
`factorized(K_ii)` (two SuperLU factorisations); RBE3 - SuperLU of the saddle-point matrix and
`eigsh` on the constraint null space, equal weights 1/n_B passed explicitly.

Threads: OMP/OpenBLAS/MKL thread counts are set to --threads (default 1) before numpy is imported;
SuperLU and ARPACK are single-threaded anyway, so Exudyn runs single-threaded here.

The basis is then orthonormalised the way flexbody does (exudyn_common.orthonormalised_eigenvalues,
timed separately) and its frequencies written, so the benchmark compares them with flexbody's.

Written JSON: times (load, FEMinterface set-up, Exudyn CB, orthonormalisation), frequencies (Hz),
fixed-interface eigenvalues, columns, peak RSS of this process (ru_maxrss; includes the loaded
matrices) and the RSS just before the Craig-Bampton call.

Usage (repository root):
    .venv/bin/python benches/peers/cb_peers.py bench-out/block_tet10_h0.048.msh --kind rbe2 --modes 16 \
        --json bench-out/cb_peer_h0.048_rbe2.json
"""
import argparse
import os
import sys


def parse(argv):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("mesh", help="Gmsh mesh with the interface node sets (physical surface groups)")
    p.add_argument("--modes", type=int, default=16, help="fixed-interface normal modes (default 16)")
    p.add_argument("--kind", choices=("rbe2", "rbe3"), default="rbe2", help="interface coupling (default rbe2)")
    p.add_argument("--interfaces", default="left,right", help="comma-separated node sets (default left,right)")
    p.add_argument("--fe-dir", default=None, help="exported matrices (default /tmp/flexbody_fe_<sha>)")
    p.add_argument("--threads", type=int, default=1, help="BLAS threads (default 1)")
    p.add_argument("--json", required=True, help="output JSON path")
    a = p.parse_args(argv)
    if a.modes < 0 or a.threads < 1:
        p.error("--modes must be >= 0 and --threads >= 1")
    return a


ARGS = parse(sys.argv[1:]) if __name__ == "__main__" else None
if ARGS is not None:
    for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ[var] = str(ARGS.threads)

import json  # noqa: E402
import platform  # noqa: E402
import resource  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402
import scipy  # noqa: E402

import exudyn  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import exudyn_common as ec  # noqa: E402


def peak_rss_mb():
    """Peak resident set size of this process in MiB (Linux ru_maxrss is in KiB)."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def current_rss_mb():
    """Current resident set size of this process in MiB (VmRSS)."""
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return float(line.split()[1]) / 1024.0
    return float("nan")


def main(a):
    names = a.interfaces.split(",")
    sha = ec.sha256_of(a.mesh)
    fe_dir = a.fe_dir or ec.default_fe_dir(sha)
    t = time.perf_counter()
    ec.export_fe(a.mesh, fe_dir)
    export_s = time.perf_counter() - t

    t = time.perf_counter()
    _, K, M, nodes, sets = ec.load_fe(fe_dir, names)
    load_s = time.perf_counter() - t

    t = time.perf_counter()
    fem = ec.fem_interface(nodes, M, K)
    setup_s = time.perf_counter() - t

    rss_before = current_rss_mb()
    psi, cb_s = ec.hurty_craig_bampton(fem, sets, a.modes, a.kind, exclude_first=True)

    t = time.perf_counter()
    lam, cond, removed = ec.orthonormalised_eigenvalues(psi, M, K)
    ortho_s = time.perf_counter() - t

    res = {
        "mesh": a.mesh, "mesh_sha256": sha, "kind": a.kind, "interfaces": names,
        "interface_nodes": [int(len(s)) for s in sets],
        "weights": "none (RBE2)" if a.kind == "rbe2" else "equal 1/n_B",
        "n_normal": a.modes, "dofs": int(K.shape[0]), "threads": a.threads,
        "fe_dir": fe_dir, "export_s_untimed_setup": export_s,
        "load_s": load_s, "fem_setup_s": setup_s, "exudyn_cb_s": cb_s, "orthonormalise_s": ortho_s,
        "columns": int(psi.shape[1]), "cond_normalised_gram": cond, "removed_dependent": removed,
        "eigenvalues": [float(x) for x in lam], "freqs_hz": ec.hz(lam),
        "fixed_interface_eigenvalues": [float(x) for x in np.sort(np.asarray(fem.eigenValues))],
        "rss_before_cb_mb": rss_before, "peak_rss_mb": peak_rss_mb(),
        "exudyn_version": exudyn.__version__, "scipy_version": scipy.__version__,
        "numpy_version": np.__version__, "python": platform.python_version(),
    }
    with open(a.json, "w") as f:
        json.dump(res, f, indent=1)
    print(f"Exudyn {a.kind} CB: {cb_s:.2f} s, {psi.shape[1]} columns, {K.shape[0]} DOFs, "
          f"peak RSS {res['peak_rss_mb']:.0f} MiB", file=sys.stderr)


if __name__ == "__main__":
    main(ARGS)
