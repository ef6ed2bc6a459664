"""Shared pieces of the Exudyn Craig-Bampton reference (tests/reference/exudyn_cb.py) and peer
benchmark (benches/peers/cb_peers.py): flexbody's exported FE matrices, Exudyn's FEMinterface on
them, the Craig-Bampton call and the orthonormalisation flexbody applies to its own basis.

Import order matters for thread counts: callers that want single-threaded BLAS set
OMP/OPENBLAS/MKL_NUM_THREADS before importing this module (it imports numpy).
"""
import hashlib
import os
import subprocess
import time

import numpy as np
import scipy.io
import scipy.linalg
import scipy.sparse as sp

import exudyn.FEM as FEM

REPO_ROOT = os.path.abspath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))

#: Exudyn's static-mode selection per interface kind name.
MODES = {"rbe2": FEM.HCBstaticModeSelection.RBE2, "rbe3": FEM.HCBstaticModeSelection.RBE3}


def sha256_of(path):
    """SHA-256 (hex) of a file's bytes."""
    with open(path, "rb") as f:
        return hashlib.sha256(f.read()).hexdigest()


def default_fe_dir(sha):
    """Cache directory of the exported matrices of the mesh with SHA-256 `sha`."""
    return f"/tmp/flexbody_fe_{sha[:16]}"


def export_fe(mesh, fe_dir):
    """Run flexbody's exporter (crates/reduce/examples/export_fe.rs, steel) unless `fe_dir` already
    holds its output; the exporter writes M_s, K-bar (MatrixMarket), nodes.txt and set_<name>.txt."""
    if not os.path.exists(os.path.join(fe_dir, "stiffness.mtx")):
        subprocess.run(["cargo", "run", "--release", "-q", "-p", "flexbody-reduce", "--example", "export_fe", "--",
                        os.path.abspath(mesh), fe_dir], check=True, cwd=REPO_ROOT)


def load_fe(fe_dir, names):
    """flexbody's matrices from `fe_dir`: (M_s, K-bar, M-bar = M_s (x) I3 with interleaved DOFs,
    node coordinates (n x 3, m), [node index arrays of the sets `names`])."""
    Ms = sp.csr_matrix(scipy.io.mmread(os.path.join(fe_dir, "mass_scalar.mtx")))
    K = sp.csr_matrix(scipy.io.mmread(os.path.join(fe_dir, "stiffness.mtx")))
    nodes = np.loadtxt(os.path.join(fe_dir, "nodes.txt"))
    M = sp.csr_matrix(sp.kron(Ms, sp.identity(3)))  # interleaved DOFs: M̄ = M_s ⊗ I3
    sets = [np.loadtxt(os.path.join(fe_dir, f"set_{n}.txt"), dtype=int) for n in names]
    return Ms, K, M, nodes, sets


def fem_interface(nodes, M, K):
    """Exudyn FEMinterface holding position nodes and the given mass and stiffness matrices."""
    fem = FEM.FEMinterface()
    fem.nodes = {"Position": nodes}
    fem.massMatrix = M
    fem.stiffnessMatrix = K
    return fem


def equal_weights(sets):
    """Node weights 1/n_B per set (what flexbody's RBE3 comparison uses)."""
    return [np.full(len(s), 1.0 / len(s)) for s in sets]


def hurty_craig_bampton(fem, sets, n_modes, kind, exclude_first):
    """Exudyn's `ComputeHurtyCraigBamptonModes` (sparse scipy path) on the node sets; `kind` is
    "rbe2" or "rbe3" (RBE3 with equal weights passed explicitly). Returns (basis, seconds)."""
    weights = [] if kind == "rbe2" else equal_weights(sets)
    t0 = time.perf_counter()
    fem.ComputeHurtyCraigBamptonModes(boundaryNodesList=[list(s) for s in sets], nEigenModes=n_modes,
                                      useSparseSolver=True, computationMode=MODES[kind],
                                      boundaryNodesWeights=weights,
                                      excludeRigidBodyMotion=exclude_first)
    return fem.modeBasis["matrix"], time.perf_counter() - t0


def orthonormalised_eigenvalues(psi, M, K, dependence_tol=1e-12):
    """flexbody's orthonormalisation (crates/reduce/src/modes/craig_bampton): eigen-decomposition of
    the normalised Gram D G D, directions with eigenvalue <= dependence_tol * max dropped, then the
    small eigenproblem (Psi^T K Psi) V = (Psi^T M Psi) V Lambda. Returns (sorted eigenvalues,
    condition number of the normalised Gram, number of dropped directions)."""
    G = psi.T @ (M @ psi)
    Kr = psi.T @ (K @ psi)
    G = 0.5 * (G + G.T)
    Kr = 0.5 * (Kr + Kr.T)
    d = 1.0 / np.sqrt(np.diag(G))
    Gn = d[:, None] * G * d[None, :]
    s, Q = np.linalg.eigh(Gn)
    keep = s > dependence_tol * s.max()
    B = (d[:, None] * Q[:, keep]) / np.sqrt(s[keep])[None, :]
    Kt = B.T @ Kr @ B
    lam = scipy.linalg.eigh(0.5 * (Kt + Kt.T), eigvals_only=True)
    return np.sort(lam), float(s.max() / s.min()) if s.min() > 0 else float("inf"), int((~keep).sum())


def split_rigid(lam):
    """Six eigenvalues of smallest magnitude (rigid, asserted round-off against the elastic ones)
    and the rest, both sorted."""
    order = np.argsort(np.abs(lam))
    rigid = np.sort(lam[order[:6]])
    elastic = np.sort(lam[order[6:]])
    assert np.abs(rigid).max() < 1e-6 * elastic.min(), (rigid, elastic.min())
    return rigid, elastic


def hz(lam):
    """Frequencies f = sqrt(max(lambda, 0)) / 2 pi (Hz) of eigenvalues lambda (rad^2/s^2)."""
    return [float(np.sqrt(max(l, 0.0)) / (2 * np.pi)) for l in lam]
