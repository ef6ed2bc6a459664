#!/usr/bin/env python3
"""Craig-Bampton (Hurty) reference frequencies from Exudyn's FEMinterface on flexbody's own matrices.

Exudyn (pip package `exudyn`) computes the RBE2 Craig-Bampton basis with
`FEMinterface.ComputeHurtyCraigBamptonModes` (scipy sparse path: `factorized(K_ii)` for the static
modes, `eigsh(K_ii, M_ii, sigma=0)` for the fixed-interface modes). It is fed the mass and stiffness
matrices that flexbody assembles (exported by `cargo run --release -p flexbody-reduce --example
export_fe -- MESH DIR`, run by this script when DIR does not exist), so both codes reduce the same
FE model. Exudyn does not orthonormalise its basis; here it is orthonormalised the way flexbody does
(crates/reduce/src/modes/craig_bampton.rs): eigen-decomposition of the normalised Gram D G D,
directions with eigenvalue <= 1e-12 max dropped, then the small eigenproblem
(Psi^T K Psi) V = (Psi^T M Psi) V Lambda. With all static modes kept, the six eigenvalues of
smallest magnitude are the rigid modes and are dropped (checked to be round-off).

Written: frequencies (Hz) of the orthonormalised basis for
  * "attached": interfaces left, right; interface 0 (left) static modes excluded (Exudyn default);
  * "keep_all": both interfaces' static modes kept, six rigid modes dropped;
plus Exudyn's fixed-interface eigenvalues and the SHA-256 of the mesh file. The same two records for
Exudyn's RBE3 variant (computationMode=RBE3, both interfaces averaging, equal node weights 1/n_B passed
explicitly; flexbody's test builds its interfaces with the same weights) go under "rbe3"; Exudyn's RBE3
prescribes unit weighted mean displacement and *moment* w_j (x_j - p) x u_j, flexbody unit mean rotation
(moment rows scaled by J^-1): the static-mode spans and the constrained eigenproblem are the same.

Usage (repository root):
  .venv/bin/python tests/reference/exudyn_cb.py data/meshes/block_tet10.msh --modes 16 \
      -o tests/reference/exudyn_cb_block.json
"""
import argparse
import json
import os
import sys

import numpy as np
import scipy

import exudyn

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "benches", "peers"))
import exudyn_common as ec  # noqa: E402


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("mesh")
    ap.add_argument("--modes", type=int, default=16)
    ap.add_argument("--fe-dir", default=None, help="directory with the exported matrices (default /tmp/flexbody_fe_<sha>)")
    ap.add_argument("--interfaces", default="left,right")
    ap.add_argument("-o", "--output", required=True)
    a = ap.parse_args()

    sha = ec.sha256_of(a.mesh)
    fe_dir = a.fe_dir or ec.default_fe_dir(sha)
    ec.export_fe(a.mesh, fe_dir)
    names = a.interfaces.split(",")
    _, K, M, nodes, sets = ec.load_fe(fe_dir, names)

    out = {
        "mesh": os.path.basename(a.mesh),
        "mesh_sha256": sha,
        "interfaces": names,
        "n_normal": a.modes,
        "material": {"E": 2.1e11, "nu": 0.3, "rho": 7850.0},
        "dofs": int(K.shape[0]),
        "exudyn_version": exudyn.__version__,
        "scipy_version": scipy.__version__,
        "numpy_version": np.__version__,
        "matrices": "flexbody's M_s (⊗ I3) and K̄ from examples/export_fe.rs",
    }
    # RBE2 records at the top level (as before), RBE3 records under "rbe3"
    for label, target in (("rbe2", out), ("rbe3", out.setdefault("rbe3", {}))):
        if label == "rbe3":
            target["weights"] = "equal"
            target["note"] = ("Exudyn RBE3: rows w_j [I; Skew(x_j - p)] (unit weighted mean displacement / moment "
                              "prescribed), equal weights 1/n_B passed explicitly; eigenmodes on the null space of "
                              "every interface's rows")
        for key, exclude in (("attached", True), ("keep_all", False)):
            fem = ec.fem_interface(nodes, M, K)
            psi, t_cb = ec.hurty_craig_bampton(fem, sets, a.modes, label, exclude)
            lam, cond, removed = ec.orthonormalised_eigenvalues(psi, M, K)
            rec = {"exudyn_seconds": t_cb, "columns": int(psi.shape[1]), "cond_normalised_gram": cond,
                   "removed_dependent": removed}
            if not exclude:
                rigid, lam = ec.split_rigid(lam)
                rec["rigid_eigenvalues"] = [float(x) for x in rigid]
            rec["eigenvalues"] = [float(x) for x in lam]
            rec["frequencies_hz"] = ec.hz(lam)
            rec["fixed_interface_eigenvalues"] = [float(x) for x in np.sort(np.asarray(fem.eigenValues))]
            target[key] = rec
            print(label, key, "Exudyn CB %.2f s," % t_cb, psi.shape[1], "columns; f/Hz:",
                  " ".join("%.6g" % f for f in rec["frequencies_hz"]))
    with open(a.output, "w") as f:
        json.dump(out, f, indent=1)
    print("wrote", a.output)


if __name__ == "__main__":
    main()
