#!/usr/bin/env python3
"""Independent reference nodal stresses of a clamped, tip-loaded steel block with NGSolve.

The same discrete problem as flexbody's, solved and post-processed by NGSolve:

  * mesh: a Gmsh MSH 4.1 tet4 or tet10 file, read with the gmsh Python API; NGSolve works on
    the straight corner mesh with VectorH1 of order 1 (tet4) or 2 (tet10) — on straight-edged
    tet10 meshes the quadratic Lagrange space equals NGSolve's hierarchical order-2 space
    (checked by tests/reference/ngsolve_block.py);
  * linear isotropic elasticity, steel E = 2.1e11 Pa, nu = 0.3; every DOF of the physical surface
    "left" fixed (Dirichlet);
  * load: the force (0, -P/k, 0) N at each of the k corner (vertex) nodes of the physical surface
    "right" — a point force at a vertex is the same load functional in any basis;
  * solved with NGSolve's sparse Cholesky;
  * nodal stress: for each element and each of its nodes, sigma = lambda tr(eps) I + 2 mu eps of
    the element's own field evaluated at that node (the corners and edge midpoints of the
    reference tetrahedron, mapped by NGSolve), averaged over the elements around the node with
    their volumes as weights (one material region: no region splitting).

Writes JSON: node tags of the file, the displacement (m) and the six stress components
(Pa, order xx yy zz yz xz xy) at each node, and the peak |sigma|.

Usage (from the repository root):
    .venv/bin/python tests/reference/stress_ngsolve.py data/meshes/block_coarse_tet10_gmsh_41_ascii.msh \
        --load 1000 -o out/stress_ngsolve.json
"""
import argparse
import json
import os
import sys

import numpy as np
from scipy.spatial import cKDTree

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from ngsolve_block import MATERIAL, MeshError, build_ngsolve_mesh, lame, read_block_mesh  # noqa: E402


def file_nodes(path, surface):
    """All node tags and coordinates of the file and the tags of physical surface `surface`."""
    import gmsh

    gmsh.initialize(["-noenv"])
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.open(path)
        tags, coords, _ = gmsh.model.mesh.getNodes()
        on = None
        for dim, ptag in gmsh.model.getPhysicalGroups(2):
            if gmsh.model.getPhysicalName(dim, ptag) == surface:
                on = {int(t) for t in gmsh.model.mesh.getNodesForPhysicalGroup(dim, ptag)[0]}
        if on is None:
            raise MeshError(f"{path}: no physical surface named '{surface}'")
    finally:
        gmsh.finalize()
    return np.asarray(tags, dtype=np.int64), coords.reshape(-1, 3), on


def solve(path, load):
    """The static solution and its averaged nodal stresses (see the module docstring)."""
    import ngsolve as ng

    data = read_block_mesh(path, boundary="left")
    order = 2 if data["gmsh_type"] == 11 else 1
    mesh = build_ngsolve_mesh(data)
    tags, coords, right = file_nodes(path, "right")
    lam, mu = lame(MATERIAL)
    fes = ng.VectorH1(mesh, order=order, dirichlet="left")
    u, v = fes.TnT()
    eps = lambda w: ng.Sym(ng.Grad(w))  # noqa: E731
    sig = lambda w: 2 * mu * eps(w) + lam * ng.Trace(eps(w)) * ng.Id(3)  # noqa: E731
    k = ng.BilinearForm(fes, symmetric=True)
    k += ng.InnerProduct(sig(u), eps(v)) * ng.dx
    k.Assemble()

    f = ng.GridFunction(fes)
    f.vec[:] = 0.0
    loaded = [i for i, t in enumerate(data["corner_tags"]) if int(t) in right]
    if not loaded:
        raise MeshError(f"{path}: no corner node on the surface 'right'")
    probe = ng.GridFunction(fes)
    for vtx in loaded:
        dofs = [d for d in fes.GetDofNrs(ng.NodeId(ng.VERTEX, vtx)) if d >= 0]
        # find the y DOF of this vertex: the one whose unit value moves the vertex in y
        p = data["points"][vtx]
        ydof = None
        for d in dofs:
            probe.vec[:] = 0.0
            probe.vec[d] = 1.0
            val = np.array(probe(mesh(*p)))
            if abs(val[1] - 1.0) < 1e-12 and abs(val[0]) < 1e-12 and abs(val[2]) < 1e-12:
                ydof = d
        if ydof is None:
            raise RuntimeError(f"no y DOF found at vertex {vtx}")
        f.vec[ydof] += -load / len(loaded)

    gfu = ng.GridFunction(fes)
    gfu.vec.data = k.mat.Inverse(fes.FreeDofs(), inverse="sparsecholesky") * f.vec
    s = sig(gfu)
    stress_cf = ng.CF((s[0, 0], s[1, 1], s[2, 2], s[1, 2], s[0, 2], s[0, 1]))

    # the element's own field at its nodes: corners and edge midpoints of the reference tet
    ref = [(1, 0, 0), (0, 1, 0), (0, 0, 1), (0, 0, 0)]
    pts = list(ref)
    if order == 2:
        pts += [tuple((np.array(ref[a]) + np.array(ref[b])) / 2) for a in range(4) for b in range(a + 1, 4)]
    ir = ng.IntegrationRule(points=pts, weights=[0.0] * len(pts))
    mips = mesh.MapToAllElements(ir, ng.VOL)
    xyz = np.asarray(ng.CF((ng.x, ng.y, ng.z))(mips)).reshape(-1, 3)
    sigma = np.asarray(stress_cf(mips)).reshape(-1, 6)
    disp = np.asarray(gfu(mips)).reshape(-1, 3)
    ne = mesh.ne
    vols = np.asarray(ng.Integrate(ng.CF(1.0), mesh, ng.VOL, element_wise=True))
    npts = len(pts)
    if xyz.shape[0] != ne * npts:
        raise RuntimeError(f"mapped {xyz.shape[0]} points, expected {ne * npts}")

    tree = cKDTree(coords)
    dist, node = tree.query(xyz)
    size = np.linalg.norm(coords.max(axis=0) - coords.min(axis=0))
    if dist.max() > 1e-9 * size:
        raise MeshError(f"{path}: an element node lies {dist.max():.3e} m from every file node")
    w = np.repeat(vols, npts)
    acc = np.zeros((len(tags), 6))
    wsum = np.zeros(len(tags))
    np.add.at(acc, node, w[:, None] * sigma)
    np.add.at(wsum, node, w)
    u_nodes = np.zeros((len(tags), 3))
    u_nodes[node] = disp
    used = wsum > 0
    if not used.all():
        raise MeshError(f"{path}: {int((~used).sum())} nodes belong to no element")
    nodal = acc / wsum[:, None]
    return {
        "mesh": os.path.basename(path),
        "order": order,
        "load_n": load,
        "material": MATERIAL,
        "loaded_corner_nodes": len(loaded),
        "node_tags": tags.tolist(),
        "displacement_m": u_nodes.tolist(),
        "stress_pa": nodal.tolist(),
        "components": "xx yy zz yz xz xy",
        "peak_abs_stress_pa": float(np.abs(nodal).max()),
    }


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("mesh")
    ap.add_argument("--load", type=float, default=1000.0, help="total tip load P, N (default 1000)")
    ap.add_argument("-o", "--output", required=True, help="JSON file to write")
    a = ap.parse_args(argv)
    try:
        out = solve(a.mesh, a.load)
    except MeshError as e:
        print(f"stress_ngsolve.py: {e}", file=sys.stderr)
        return 2
    with open(a.output, "w") as fh:
        json.dump(out, fh)
    print(f"{a.mesh}: peak |sigma| {out['peak_abs_stress_pa']:.6e} Pa at {len(out['node_tags'])} nodes")
    return 0


if __name__ == "__main__":
    sys.exit(main())
