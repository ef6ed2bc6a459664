#!/usr/bin/env python3
"""Independent large-deflection static solution of a clamped, tip-loaded block with NGSolve:
a Saint Venant-Kirchhoff hyperelastic solve on the same tet4 mesh as flexbody's `nonlinear`
formulation (tests/nonlinear_static.rs).

  * mesh: a Gmsh MSH 4.1 tet4 file, read with the gmsh Python API and handed to NGSolve as it
    is (tests/reference/ngsolve_block.py: same corners, no remeshing); VectorH1 of order 1;
  * material: steel E = 2.1e11 Pa, nu = 0.3 as Lame constants; strain energy density
    W = lambda/2 tr(E)^2 + mu E:E with E = (F^T F - I)/2, F = I + Grad(u) (total Lagrangian);
    on tet4 F is constant per element, so any quadrature rule integrates W exactly;
  * every DOF of the physical surface "left" fixed (Dirichlet);
  * load: a dead force (0, -P/k, 0) N at each of the k nodes of the physical surface "right";
  * solved by Newton's method on NGSolve's own linearisation of the energy (AssembleLinearization,
    sparse Cholesky), in `--steps` equal load increments, each iterated until the update is
    below 1e-14 of the displacement.

Writes JSON: node tags, displacements (m), the load, and the Newton history.

Usage (from the repository root):
    .venv/bin/python tests/reference/svk_cantilever_ngsolve.py data/meshes/block_tet4.msh \
        --load 5e6 -o out/svk_ngsolve.json
"""
import argparse
import json
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from ngsolve_block import MATERIAL, MeshError, build_ngsolve_mesh, lame, read_block_mesh  # noqa: E402
from stress_ngsolve import file_nodes  # noqa: E402


def vertex_dofs(fes, mesh, points, vertices):
    """For every vertex, its (x, y, z) DOF numbers, found by probing unit values."""
    import ngsolve as ng

    probe = ng.GridFunction(fes)
    out = []
    for vtx in vertices:
        dofs = [d for d in fes.GetDofNrs(ng.NodeId(ng.VERTEX, vtx)) if d >= 0]
        found = [None, None, None]
        for d in dofs:
            probe.vec[:] = 0.0
            probe.vec[d] = 1.0
            val = np.array(probe(mesh(*points[vtx])))
            for c in range(3):
                if abs(val[c] - 1.0) < 1e-12 and np.all(np.abs(np.delete(val, c)) < 1e-12):
                    found[c] = d
        if None in found:
            raise RuntimeError(f"no x/y/z DOF found at vertex {vtx}")
        out.append(found)
    return out


def solve(path, load, steps):
    import ngsolve as ng

    data = read_block_mesh(path, boundary="left")
    if data["gmsh_type"] != 4:
        raise MeshError(f"{path}: expected a tet4 mesh (on tet10 the quadrature rules differ)")
    mesh = build_ngsolve_mesh(data)
    tags, _, right = file_nodes(path, "right")
    lam, mu = lame(MATERIAL)
    fes = ng.VectorH1(mesh, order=1, dirichlet="left")
    u, _ = fes.TnT()
    F = ng.Id(3) + ng.Grad(u)
    E = 0.5 * (F.trans * F - ng.Id(3))
    W = 0.5 * lam * ng.Trace(E) ** 2 + mu * ng.InnerProduct(E, E)
    a = ng.BilinearForm(fes, symmetric=True)
    a += ng.Variation(W * ng.dx)

    corner_tags = [int(t) for t in data["corner_tags"]]
    loaded = [i for i, t in enumerate(corner_tags) if t in right]
    if not loaded:
        raise MeshError(f"{path}: no node on the surface 'right'")
    f = ng.GridFunction(fes)
    f.vec[:] = 0.0
    for vtx, d in zip(loaded, vertex_dofs(fes, mesh, data["points"], loaded)):
        f.vec[d[1]] += -load / len(loaded)

    gfu = ng.GridFunction(fes)
    gfu.vec[:] = 0.0
    res = gfu.vec.CreateVector()
    du = gfu.vec.CreateVector()
    free = fes.FreeDofs()
    history = []
    for s in range(1, steps + 1):
        its = 0
        while True:
            its += 1
            a.AssembleLinearization(gfu.vec)
            a.Apply(gfu.vec, res)
            res.data -= (s / steps) * f.vec
            du.data = a.mat.Inverse(free, inverse="sparsecholesky") * res
            gfu.vec.data -= du
            rel = du.Norm() / max(gfu.vec.Norm(), 1e-300)
            if rel < 1e-14 or its >= 30:
                break
        if rel >= 1e-14:
            raise RuntimeError(f"load step {s}: Newton stalled at {rel:.3e}")
        history.append({"step": s, "iterations": its, "last_update": rel})

    # the field at the vertices (order 1: the nodal values)
    disp = np.array([gfu(mesh(*p)) for p in data["points"]])
    row = {int(t): i for i, t in enumerate(corner_tags)}
    if set(row) != {int(t) for t in tags}:
        raise MeshError(f"{path}: the file has nodes that are no tet corner")
    return {
        "mesh": os.path.basename(path),
        "load_n": load,
        "steps": steps,
        "material": MATERIAL,
        "loaded_nodes": len(loaded),
        "node_tags": corner_tags,
        "displacement_m": disp.tolist(),
        "newton": history,
        "max_abs_displacement_m": float(np.abs(disp).max()),
    }


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("mesh")
    ap.add_argument("--load", type=float, required=True, help="total tip load P, N")
    ap.add_argument("--steps", type=int, default=10, help="load increments (default 10)")
    ap.add_argument("-o", "--output", required=True, help="JSON file to write")
    a = ap.parse_args(argv)
    try:
        out = solve(a.mesh, a.load, a.steps)
    except MeshError as e:
        print(f"svk_cantilever_ngsolve.py: {e}", file=sys.stderr)
        return 2
    with open(a.output, "w") as fh:
        json.dump(out, fh)
    print(f"{a.mesh}: P = {a.load:.3e} N, max |u| {out['max_abs_displacement_m']:.6e} m")
    return 0


if __name__ == "__main__":
    sys.exit(main())
