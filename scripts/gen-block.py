#!/usr/bin/env python3
"""Generate the canonical steel-block test mesh at any mesh size (Gmsh, MSH 4.1).

Geometry: box x in [0, 1], y in [0, 0.1], z in [0, 0.1] (metres).
Physical groups (tags 1..4, as scripts/make-meshes.py): volume "block"; surfaces "left" (x=0),
"right" (x=1), "top" (y=0.1).
Order 2 is the order-1 mesh elevated with midside nodes at edge midpoints (straight tets).

Determinism: single-threaded Gmsh, fixed algorithm, fixed random seed; the same --size
gives the same file on the same Gmsh version. The options are those of scripts/make-meshes.py, so
--size 0.025 reproduces data/meshes/block_tet4.msh / block_tet10.msh.

Usage:
    .venv/bin/python scripts/gen-block.py --size 0.025 --order 2 -o data/meshes/block_tet10.msh
Prints node count, element count and DOF count (3 x nodes).
"""
import argparse
import sys

import gmsh

LX, LY, LZ = 1.0, 0.1, 0.1


def surface_at(axis, value, tol=1e-5):
    """Tags of the box surfaces lying on the plane coordinate[axis] == value."""
    tags = []
    for dim, tag in gmsh.model.getEntities(2):
        xmin, ymin, zmin, xmax, ymax, zmax = gmsh.model.getBoundingBox(dim, tag)
        lo = (xmin, ymin, zmin)[axis]
        hi = (xmax, ymax, zmax)[axis]
        if abs(lo - value) < tol and abs(hi - value) < tol:
            tags.append(tag)
    return tags


def generate(size, order, out, binary):
    gmsh.initialize(["-noenv"])
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.option.setNumber("General.NumThreads", 1)
        gmsh.option.setNumber("Mesh.RandomSeed", 1)
        gmsh.option.setNumber("Mesh.Algorithm", 6)  # Frontal-Delaunay 2D
        gmsh.option.setNumber("Mesh.Algorithm3D", 1)  # Delaunay 3D
        gmsh.option.setNumber("Mesh.Optimize", 1)
        gmsh.option.setNumber("Mesh.MeshSizeMin", size)
        gmsh.option.setNumber("Mesh.MeshSizeMax", size)
        gmsh.option.setNumber("Mesh.MshFileVersion", 4.1)
        gmsh.option.setNumber("Mesh.Binary", 1 if binary else 0)
        gmsh.option.setNumber("Mesh.SaveAll", 0)
        gmsh.option.setNumber("Mesh.SecondOrderLinear", 1)  # midside nodes at straight-edge midpoints
        gmsh.model.add("block")
        vol = gmsh.model.occ.addBox(0, 0, 0, LX, LY, LZ)
        gmsh.model.occ.synchronize()
        left = surface_at(0, 0.0)
        right = surface_at(0, LX)
        top = surface_at(1, LY)
        if len(left) != 1 or len(right) != 1 or len(top) != 1:
            raise RuntimeError(f"box faces not found: left={left} right={right} top={top}")
        gmsh.model.addPhysicalGroup(3, [vol], 1, "block")
        gmsh.model.addPhysicalGroup(2, left, 2, "left")
        gmsh.model.addPhysicalGroup(2, right, 3, "right")
        gmsh.model.addPhysicalGroup(2, top, 4, "top")
        gmsh.model.mesh.generate(3)
        if order == 2:
            gmsh.model.mesh.setOrder(2)
        node_tags, _, _ = gmsh.model.mesh.getNodes()
        etypes, etags, _ = gmsh.model.mesh.getElements(3)
        n_el = sum(len(t) for t in etags)
        gmsh.write(out)
        n = len(node_tags)
        print(f"size={size} order={order} nodes={n} tets={n_el} dofs={3 * n} -> {out}")
        return n, n_el
    finally:
        gmsh.finalize()


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--size", type=float, required=True, help="target mesh size H in metres")
    p.add_argument("--order", type=int, choices=(1, 2), default=2, help="1 = tet4, 2 = tet10 (default)")
    p.add_argument("--binary", action="store_true", help="write binary MSH 4.1 (for big meshes)")
    p.add_argument("-o", "--output", required=True, help="output .msh path")
    a = p.parse_args(argv)
    if not (a.size > 0):
        p.error("--size must be > 0")
    generate(a.size, a.order, a.output, a.binary)
    return 0


if __name__ == "__main__":
    sys.exit(main())
