#!/usr/bin/env python3
"""Independent reference eigenfrequencies of the steel block with NGSolve.

Reads a Gmsh MSH 4.1 tet4 or tet10 mesh (ASCII or binary) with the gmsh Python API, keeps the
tetrahedra's 4 corner nodes, builds an NGSolve mesh directly (no Netgen meshing), assembles linear
isotropic elasticity K (sigma(u):eps(v)) and consistent mass M (rho u.v) in VectorH1 of order p, and
solves

  * free-free: the first 10 elastic modes (exactly six rigid modes are checked and dropped),
  * clamped:   the first 10 modes with every DOF of the nodes of physical surface "left" fixed,

with scipy's eigsh in shift-invert mode (sigma < 0, tol=1e-14). Every eigenpair is checked by its
residual; the eigenvalues are cross-checked with a second shift.

Why order p on the corner mesh is the tet10 space: the block's tet10 mesh has straight edges with
midside nodes at the edge midpoints, so its isoparametric map is affine and the quadratic
Lagrange space on it equals NGSolve's (hierarchical) order-2 H1 space on the straight tet4 mesh.
The script verifies the midside-node positions and that NGSolve's vertex+edge count equals the
file's node count. NGSolve's default integration order (2p for the mass, 2p-2 for the stiffness) is
exact on affine elements; the script verifies this by reassembling with bonus_intorder=2.

Usage (from the repository root):
    .venv/bin/python tests/reference/ngsolve_block.py data/meshes/block_tet10.msh --order 2 \
        -o tests/reference/ngsolve_block_tet10.json
"""
import argparse
import hashlib
import json
import os
import sys
import time

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

# Steel, SI units.
MATERIAL = {"E_pa": 2.1e11, "nu": 0.3, "rho_kg_m3": 7850.0}
N_RIGID = 6
GMSH_TET4, GMSH_TET10, GMSH_TRI3, GMSH_TRI6 = 4, 11, 2, 9
# Outward faces of a positively oriented tet (a, b, c, d): opposite a, b, c, d.
TET_FACES = np.array([[1, 2, 3], [0, 3, 2], [0, 1, 3], [0, 2, 1]])


class MeshError(RuntimeError):
    """Bad or unsupported mesh file; the message names the file and what to fix."""


def sha256_of(path):
    """Hex SHA-256 of a file's bytes."""
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def read_block_mesh(path, boundary="left"):
    """Read a Gmsh tet4/tet10 mesh.

    Returns a dict with: corner coordinates `points` (nc x 3, m), tets `tets` (ne x 4, indices into
    points, Gmsh orientation), `boundary_nodes` (set of file node tags of the physical surface
    `boundary`), `n_file_nodes`, `gmsh_type` (4 or 11), `midside_max_dev` (m, tet10 only).
    """
    import gmsh

    if not os.path.isfile(path):
        raise MeshError(f"{path}: no such mesh file")
    gmsh.initialize(["-noenv"])
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.open(path)
        tags, coords, _ = gmsh.model.mesh.getNodes()
        coords = coords.reshape(-1, 3)
        tag_to_row = {int(t): i for i, t in enumerate(tags)}
        types = set(gmsh.model.mesh.getElementTypes(3))
        if not types:
            raise MeshError(f"{path}: no 3D elements")
        if len(types) != 1 or next(iter(types)) not in (GMSH_TET4, GMSH_TET10):
            raise MeshError(f"{path}: expected only tet4 (type 4) or tet10 (type 11) volume elements, got types {sorted(types)}")
        etype = next(iter(types))
        _, enodes = gmsh.model.mesh.getElementsByType(etype)
        nper = 4 if etype == GMSH_TET4 else 10
        enodes = np.asarray(enodes, dtype=np.int64).reshape(-1, nper)
        bnodes = None
        for dim, ptag in gmsh.model.getPhysicalGroups(2):
            if gmsh.model.getPhysicalName(dim, ptag) == boundary:
                ntags, _ = gmsh.model.mesh.getNodesForPhysicalGroup(dim, ptag)
                bnodes = {int(t) for t in ntags}
        if bnodes is None:
            raise MeshError(f"{path}: no physical surface named '{boundary}' (add it in the .geo / gmsh script)")
    finally:
        gmsh.finalize()

    rows = np.vectorize(tag_to_row.__getitem__)(enodes)
    x = coords[rows]  # ne x nper x 3
    midside_dev = None
    if nper == 10:
        # Every midside node must sit at the midpoint of a distinct corner pair (straight edges).
        pairs = [(0, 1), (1, 2), (2, 0), (0, 3), (1, 3), (2, 3)]
        mids = np.stack([(x[:, i] + x[:, j]) / 2 for i, j in pairs], axis=1)  # ne x 6 x 3
        d = np.linalg.norm(x[:, 4:, None, :] - mids[:, None, :, :], axis=3)  # ne x 6 x 6
        midside_dev = float(d.min(axis=2).max())
        if not np.all(np.sort(d.argmin(axis=2), axis=1) == np.arange(6)):
            raise MeshError(f"{path}: tet10 midside nodes do not map one-to-one onto the edges")
    corner_rows = np.unique(rows[:, :4])
    remap = -np.ones(len(tags), dtype=np.int64)
    remap[corner_rows] = np.arange(len(corner_rows))
    tets = remap[rows[:, :4]]
    pts = coords[corner_rows]
    a, b, c, d = (pts[tets[:, k]] for k in range(4))
    vol6 = np.einsum("ij,ij->i", np.cross(b - a, c - a), d - a)
    if np.any(vol6 <= 0):
        raise MeshError(f"{path}: {int((vol6 <= 0).sum())} tetrahedra have non-positive orientation (Gmsh order expected)")
    return {
        "points": pts,
        "tets": tets,
        "corner_tags": tags[corner_rows].astype(np.int64),
        "boundary_nodes": bnodes,
        "n_file_nodes": len(tags),
        "gmsh_type": etype,
        "midside_max_dev": midside_dev,
        "boundary_name": boundary,
    }


def build_ngsolve_mesh(data):
    """NGSolve mesh from `read_block_mesh` data; boundary faces named `boundary_name` or "outer"."""
    from netgen.meshing import FaceDescriptor
    from netgen.meshing import Mesh as NGMesh
    import ngsolve as ng

    pts, tets = data["points"], data["tets"]
    faces = tets[:, TET_FACES].reshape(-1, 3)
    key = np.sort(faces, axis=1)
    _, inv, cnt = np.unique(key, axis=0, return_inverse=True, return_counts=True)
    outer = faces[cnt[inv.ravel()] == 1]
    on_b = np.isin(data["corner_tags"], np.fromiter(data["boundary_nodes"], dtype=np.int64))
    is_b = on_b[outer].all(axis=1)

    m = NGMesh(dim=3)
    m.AddPoints(np.ascontiguousarray(pts, dtype=np.float64))
    m.SetMaterial(1, "block")
    # Netgen's tets are negatively oriented: swap two vertices of the (positive) Gmsh tets.
    ng_tets = np.ascontiguousarray(tets[:, [1, 0, 2, 3]], dtype=np.int32)
    m.AddElements(dim=3, index=1, data=ng_tets, base=0)
    fd_b = m.Add(FaceDescriptor(surfnr=1, domin=1, domout=0, bc=1))
    fd_o = m.Add(FaceDescriptor(surfnr=2, domin=1, domout=0, bc=2))
    m.SetBCName(fd_b - 1, data["boundary_name"])
    m.SetBCName(fd_o - 1, "outer")
    if is_b.any():
        m.AddElements(dim=2, index=fd_b, data=np.ascontiguousarray(outer[is_b], dtype=np.int32), base=0)
    m.AddElements(dim=2, index=fd_o, data=np.ascontiguousarray(outer[~is_b], dtype=np.int32), base=0)
    return ng.Mesh(m)


def lame(material):
    """Lamé parameters (lambda, mu) in Pa."""
    E, nu = material["E_pa"], material["nu"]
    return E * nu / ((1 + nu) * (1 - 2 * nu)), E / (2 * (1 + nu))


def assemble(mesh, order, material, dirichlet="left", bonus_intorder=0):
    """Assemble K and M (NGSolve BilinearForms) on VectorH1(order) with `dirichlet` marked."""
    import ngsolve as ng

    lam, mu = lame(material)
    fes = ng.VectorH1(mesh, order=order, dirichlet=dirichlet)
    u, v = fes.TnT()
    eps = lambda w: ng.Sym(ng.Grad(w))  # noqa: E731
    sig = lambda w: 2 * mu * eps(w) + lam * ng.Trace(eps(w)) * ng.Id(3)  # noqa: E731
    k = ng.BilinearForm(fes, symmetric=True)
    k += ng.InnerProduct(sig(u), eps(v)) * ng.dx(bonus_intorder=bonus_intorder)
    m = ng.BilinearForm(fes, symmetric=True)
    m += material["rho_kg_m3"] * u * v * ng.dx(bonus_intorder=bonus_intorder)
    k.Assemble()
    m.Assemble()
    return fes, k, m


def to_csr(mat):
    """scipy CSR copy of an assembled NGSolve sparse matrix (full, both triangles)."""
    r, c, v = mat.COO()
    n = mat.height
    a = sp.csr_matrix((np.asarray(v), (np.asarray(r), np.asarray(c))), shape=(n, n))
    a.sum_duplicates()
    return a


def to_hz(lams):
    """Frequencies in Hz from eigenvalues omega^2 ((rad/s)^2); negative round-off maps to -f."""
    lams = np.asarray(lams)
    return np.sign(lams) * np.sqrt(np.abs(lams)) / (2 * np.pi)


def shift_invert(K, M, k, sigma, tol=1e-14):
    """k eigenpairs of K x = lam M x nearest sigma (ARPACK shift-invert, SuperLU), ascending."""
    v0 = np.random.default_rng(12345).standard_normal(K.shape[0])  # reproducible start vector
    lam, vec = spla.eigsh(K, k=k, M=M, sigma=sigma, which="LM", tol=tol, ncv=max(2 * k + 1, 40), v0=v0)
    order = np.argsort(lam)
    return lam[order], vec[:, order]


def residuals(K, M, lam, vec, Mlu, n):
    """For the first n eigenpairs: relative 2-norm residual ||Kx - lam Mx|| / ||Kx||, the rigorous
    linear bound |lam - lam_true| / lam <= ||r||_{M^-1} / (||x||_M lam), and the quadratic
    (Kato-Temple type) bound ||r||^2_{M^-1} / (||x||^2_M gap lam), gap = distance to the nearest
    computed eigenvalue outside its cluster (one more eigenpair than n is passed so the last one has a
    neighbour)."""
    rel2, bound, quad = [], [], []
    for i in range(n):
        x = vec[:, i]
        Kx, Mx = K @ x, M @ x
        r = Kx - lam[i] * Mx
        xm = np.sqrt(x @ Mx)
        rel2.append(float(np.linalg.norm(r) / max(np.linalg.norm(Kx), np.abs(lam[i]) * np.linalg.norm(Mx))))
        eps = np.sqrt(abs(r @ Mlu.solve(r))) / xm
        # Gap to the eigenvalues outside i's cluster (relative separation < 1e-3, e.g. the y/z bending
        # pairs): Rayleigh-Ritz values of a cluster are accurate to ||r||^2 / gap_outside.
        others = np.delete(lam, i)
        outside = others[np.abs(others - lam[i]) > 1e-3 * abs(lam[i])]
        gap = np.min(np.abs(outside - lam[i]))
        bound.append(float(eps / abs(lam[i])))
        quad.append(float(eps**2 / gap / abs(lam[i])))
    return rel2, bound, quad


def solve_case(K, M, n_modes, n_skip, sigmas):
    """Lowest n_modes eigenvalues after n_skip rigid modes, checked with two shifts; returns dict."""
    k = n_modes + n_skip + 1
    runs = []
    for s in sigmas:
        t = time.perf_counter()
        lam, vec = shift_invert(K, M, k, s)
        runs.append((lam, vec, time.perf_counter() - t))
    lam, vec, dt = runs[0]
    if n_skip:
        gap = lam[n_skip]
        n_small = int(np.sum(np.abs(lam) < 1e-6 * gap))
        if n_small != n_skip:
            raise RuntimeError(f"expected exactly {n_skip} rigid modes, found {n_small} with |lam| < 1e-6 lam_7 (lams={lam[:n_skip + 1]})")
    Mlu = spla.splu(M.tocsc())
    rel2, bound, quad = residuals(K, M, lam[n_skip:], vec[:, n_skip:], Mlu, n_modes)
    lam_b = runs[1][0][n_skip:-1]
    lam = lam[:-1]
    shift_diff = float(np.max(np.abs(lam_b - lam[n_skip:]) / lam[n_skip:]))
    return {
        "vecs": vec[:, n_skip:-1],
        "lams": lam[n_skip:],
        "rel_eig_error_bound_quadratic": quad,
        "rigid_lams": lam[:n_skip].tolist(),
        "rel_residual_2norm": rel2,
        "rel_eig_error_bound": bound,
        "rel_diff_between_shifts": shift_diff,
        "sigmas": list(sigmas),
        "solve_s": dt,
    }


def classify_modes(mesh, fes, vecs, free=None, section=(0.05, 0.05), half=0.04, xs=(0.25, 0.5, 0.75, 1.0)):
    """Kind of each mode from point samples along the block: "axial" (u_x of the section centre),
    "bending_y" / "bending_z" (u_y / u_z of the centre), "torsion" (rotation about x times the
    half-width), "mixed" if no kind carries > 80 % of the squared amplitude. Sample points are
    nudged 1e-9 m inside the box."""
    import ngsolve as ng

    gf = ng.GridFunction(fes)
    yc, zc = section
    kinds, fractions = [], []
    for i in range(vecs.shape[1]):
        full = np.zeros(fes.ndof)
        if free is None:
            full[:] = vecs[:, i]
        else:
            full[free] = vecs[:, i]
        gf.vec.FV().NumPy()[:] = full
        amp = np.zeros(4)
        for x in xs:
            x = min(x, 1.0 - 1e-9)
            c = np.array(gf(mesh(x, yc, zc)))
            up = np.array(gf(mesh(x, yc + half, zc)))
            dn = np.array(gf(mesh(x, yc - half, zc)))
            theta = (up[2] - dn[2]) / (2 * half)
            amp = np.maximum(amp, np.abs([c[0], c[1], c[2], theta * half]))
        frac = amp**2 / np.sum(amp**2)
        names = ["axial", "bending_y", "bending_z", "torsion"]
        j = int(np.argmax(frac))
        kind = names[j] if frac[j] > 0.8 else ("bending_yz" if frac[1] + frac[2] > 0.8 else "mixed")
        kinds.append(kind)
        fractions.append([round(float(f), 4) for f in frac])
    return kinds, fractions


def check_intorder(mesh, order, material, K, M):
    """Max relative entrywise difference of K, M when reassembled with bonus_intorder=2."""
    _, k2, m2 = assemble(mesh, order, material, bonus_intorder=2)
    K2, M2 = to_csr(k2.mat), to_csr(m2.mat)
    return float(abs(K2 - K).max() / abs(K).max()), float(abs(M2 - M).max() / abs(M).max())


def run(mesh_path, order, n_modes=10, boundary="left", dense_check_max=6000):
    """Compute the reference data for one mesh; returns (JSON-ready dict, elapsed seconds)."""
    import ngsolve as ng

    t0 = time.perf_counter()
    data = read_block_mesh(mesh_path, boundary)
    file_order = 1 if data["gmsh_type"] == GMSH_TET4 else 2
    if order is None:
        order = file_order
    mesh = build_ngsolve_mesh(data)
    fes, k, m = assemble(mesh, order, MATERIAL, dirichlet=boundary)
    K, M = to_csr(k.mat), to_csr(m.mat)
    free = np.array(list(fes.FreeDofs()), dtype=bool)
    n_fixed = int((~free).sum())
    n_space_nodes = mesh.nv + (mesh.nedge if order == 2 else 0)
    if order == file_order and n_space_nodes != data["n_file_nodes"]:
        raise MeshError(f"{mesh_path}: NGSolve order-{order} nodes {n_space_nodes} != file nodes {data['n_file_nodes']}")
    if order == file_order and n_fixed != 3 * len(data["boundary_nodes"]):
        raise MeshError(f"{mesh_path}: {n_fixed} fixed DOFs but 3 x {len(data['boundary_nodes'])} nodes in '{boundary}'")

    rho = MATERIAL["rho_kg_m3"]
    volume = float(ng.Integrate(ng.CF(1.0), mesh))
    gf = ng.GridFunction(fes)
    gf.Set(ng.CF((1.0, 0.0, 0.0)))
    ux = gf.vec.FV().NumPy().copy()
    mass_from_M = float(ux @ (M @ ux))
    dK, dM = check_intorder(mesh, order, MATERIAL, K, M)

    # Shifts below the spectrum of interest (K - sigma M is SPD). Round-off in the Lanczos process is
    # relative to the largest eigenvalue 1/(lam_min - sigma) of the shift-inverted operator, so a shift
    # of the order of the first elastic eigenvalue is most accurate; the second shift is a cross-check.
    hz2 = lambda f: -((2 * np.pi * f) ** 2)  # noqa: E731
    ff = solve_case(K, M, n_modes, N_RIGID, [hz2(300.0), hz2(100.0)])
    Kc, Mc = K[free][:, free], M[free][:, free]
    cl = solve_case(Kc, Mc, n_modes, 0, [hz2(50.0), hz2(10.0)])

    ff_kind, ff_frac = classify_modes(mesh, fes, ff["vecs"])
    cl_kind, cl_frac = classify_modes(mesh, fes, cl["vecs"], free=free)

    dense = None
    if K.shape[0] <= dense_check_max:
        import scipy.linalg as sla

        w = sla.eigh(K.toarray(), M.toarray(), eigvals_only=True, subset_by_index=[0, n_modes + N_RIGID - 1])
        wc = sla.eigh(Kc.toarray(), Mc.toarray(), eigvals_only=True, subset_by_index=[0, n_modes - 1])
        dense = {
            "free_free_max_rel_diff": float(np.max(np.abs(w[N_RIGID:] - ff["lams"]) / ff["lams"])),
            "clamped_max_rel_diff": float(np.max(np.abs(wc - cl["lams"]) / cl["lams"])),
        }

    def res_block(c):
        return {
            "max_rel_residual_2norm": max(c["rel_residual_2norm"]),
            "max_rel_eig_error_bound": max(c["rel_eig_error_bound"]),
            "max_rel_eig_error_bound_quadratic": max(c["rel_eig_error_bound_quadratic"]),
            "rel_residual_2norm": c["rel_residual_2norm"],
            "rel_eig_error_bound_Minv_norm": c["rel_eig_error_bound"],
            "rel_eig_error_bound_quadratic": c["rel_eig_error_bound_quadratic"],
            "max_rel_diff_between_shifts": c["rel_diff_between_shifts"],
            "sigmas_rad2_s2": c["sigmas"],
        }

    rel_path = os.path.relpath(os.path.abspath(mesh_path), os.getcwd())
    out_name = {1: "tet4", 2: "tet10"}[order]
    return {
        "mesh": rel_path,
        "mesh_sha256": sha256_of(mesh_path),
        "mesh_element": {GMSH_TET4: "tet4", GMSH_TET10: "tet10"}[data["gmsh_type"]],
        "order": order,
        "ndof": int(K.shape[0]),
        "ndof_clamped": int(free.sum()),
        "n_nodes": int(data["n_file_nodes"]),
        "n_tets": int(len(data["tets"])),
        "clamped_boundary": boundary,
        "n_fixed_dofs": n_fixed,
        "material": MATERIAL,
        "free_free_hz": to_hz(ff["lams"]).tolist(),
        "clamped_hz": to_hz(cl["lams"]).tolist(),
        "free_free_eigenvalues_rad2_s2": ff["lams"].tolist(),
        "clamped_eigenvalues_rad2_s2": cl["lams"].tolist(),
        "rigid_eigenvalues_rad2_s2": ff["rigid_lams"],
        "free_free_kind": ff_kind,
        "clamped_kind": cl_kind,
        "kind_amplitude_fractions": {
            "order": ["axial", "bending_y", "bending_z", "torsion"],
            "free_free": ff_frac,
            "clamped": cl_frac,
        },
        "mass_kg": rho * volume,
        "mass_from_M_kg": mass_from_M,
        "volume_m3": volume,
        "residuals": {"free_free": res_block(ff), "clamped": res_block(cl), "dense_eigh_check": dense},
        "integration": {
            "rule": "NGSolve default (2p for mass, 2p-2 for stiffness): exact on affine tets",
            "max_rel_change_K_bonus_intorder_2": dK,
            "max_rel_change_M_bonus_intorder_2": dM,
        },
        "tet10_midside_max_deviation_m": data["midside_max_dev"],
        "method": "NGSolve VectorH1 order p on the corner-node mesh; scipy eigsh shift-invert (SuperLU), tol=1e-14, "
        "second shift as cross-check; f = sqrt(lambda)/(2 pi)",
        "ngsolve_version": ng.__version__,
        "scipy_version": __import__("scipy").__version__,
        "command": f".venv/bin/python tests/reference/ngsolve_block.py {rel_path} --order {order} "
        f"-o tests/reference/ngsolve_block_{out_name}.json",
    }, time.perf_counter() - t0


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("mesh", help="Gmsh MSH 4.1 tet4 or tet10 block mesh")
    p.add_argument("--order", type=int, choices=(1, 2), default=None, help="FE order (default: from the file)")
    p.add_argument("--modes", type=int, default=10, help="modes per case (default 10)")
    p.add_argument("--boundary", default="left", help="physical surface clamped in the clamped case")
    p.add_argument("-o", "--output", required=True, help="output JSON path")
    a = p.parse_args(argv)
    try:
        res, elapsed = run(a.mesh, a.order, a.modes, a.boundary)
    except MeshError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    with open(a.output, "w") as f:
        json.dump(res, f, indent=2)
        f.write("\n")
    print(f"{res['mesh']} order {res['order']}: ndof {res['ndof']}, mass {res['mass_kg']:.9g} kg "
          f"(from M {res['mass_from_M_kg']:.9g}), volume {res['volume_m3']:.9g} m^3")
    print("free-free Hz:", " ".join(f"{f:.6f}" for f in res["free_free_hz"]))
    print("clamped   Hz:", " ".join(f"{f:.6f}" for f in res["clamped_hz"]))
    for case in ("free_free", "clamped"):
        r = res["residuals"][case]
        print(f"{case}: max rel residual {r['max_rel_residual_2norm']:.2e}, max rel eig error bound linear "
              f"{r['max_rel_eig_error_bound']:.2e} quadratic {r['max_rel_eig_error_bound_quadratic']:.2e}, "
              f"shift cross-check {r['max_rel_diff_between_shifts']:.2e}")
    print("dense check:", res["residuals"]["dense_eigh_check"], " intorder check:", res["integration"])
    print("free-free kinds:", res["free_free_kind"])
    print("clamped kinds:  ", res["clamped_kind"])
    print(f"-> {a.output} ({elapsed:.1f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
