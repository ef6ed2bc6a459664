#!/usr/bin/env python3
"""Write data/meshes/rotor_hex8.msh: the shaft of the spinning-rotor bench scene
(data/scenes/rotor.toml).

A steel shaft of length 0.6 m along x with a round section of radius 0.05 m centred on the x axis:
a transfinite 12 x 2 x 2 hex8 box x in [0, 0.6], y, z in [-0.05, 0.05] whose section nodes are then
mapped from the square onto the disk, (u, v) -> (u sqrt(1 - v^2/2), v sqrt(1 - u^2/2)) in units of
the half-width (the 2 x 2 section's corner nodes land on the circle, the edge midpoints stay where
they are); 48 hex8, 117 nodes. Physical groups: volume "rotor", surfaces "left" (x = 0) and
"right" (x = 0.6), the bearing seats. The mesh origin (the body frame origin) lies on the axis.

Run from the repository root (deterministic: transfinite, one thread):

    /work/main/.venv/bin/python scripts/make-rotor-mesh.py
"""
import os

import gmsh
import numpy as np

OUT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "data", "meshes", "rotor_hex8.msh")
LENGTH, RADIUS = 0.6, 0.05
NX, NS = 12, 2
EPS = 1e-5


def faces_at_x(value):
    tags = []
    for _, tag in gmsh.model.getEntities(2):
        bb = gmsh.model.getBoundingBox(2, tag)
        if abs(bb[0] - value) < EPS and abs(bb[3] - value) < EPS:
            tags.append(tag)
    if not tags:
        raise SystemExit(f"no face at x = {value}")
    return tags


def main():
    gmsh.initialize()
    gmsh.option.setNumber("General.Terminal", 0)
    gmsh.option.setNumber("General.NumThreads", 1)
    gmsh.model.add("rotor")
    vol = gmsh.model.occ.addBox(0, -RADIUS, -RADIUS, LENGTH, 2 * RADIUS, 2 * RADIUS)
    gmsh.model.occ.synchronize()
    gmsh.model.addPhysicalGroup(3, [vol], 1, "rotor")
    gmsh.model.addPhysicalGroup(2, faces_at_x(0.0), 2, "left")
    gmsh.model.addPhysicalGroup(2, faces_at_x(LENGTH), 3, "right")
    for _, c in gmsh.model.getEntities(1):
        bb = gmsh.model.getBoundingBox(1, c)
        along_x = (bb[3] - bb[0]) > (bb[4] - bb[1]) and (bb[3] - bb[0]) > (bb[5] - bb[2])
        gmsh.model.mesh.setTransfiniteCurve(c, (NX if along_x else NS) + 1)
    for _, s in gmsh.model.getEntities(2):
        gmsh.model.mesh.setTransfiniteSurface(s)
        gmsh.model.mesh.setRecombine(2, s)
    gmsh.model.mesh.setTransfiniteVolume(vol)
    gmsh.model.mesh.generate(3)
    tags, coords, _ = gmsh.model.mesh.getNodes()
    xyz = coords.reshape(-1, 3)
    for tag, (x, y, z) in zip(tags, xyz):
        u, v = y / RADIUS, z / RADIUS
        yy = RADIUS * u * np.sqrt(1.0 - 0.5 * v * v)
        zz = RADIUS * v * np.sqrt(1.0 - 0.5 * u * u)
        gmsh.model.mesh.setNode(int(tag), [x, yy, zz], [])
    gmsh.option.setNumber("Mesh.MshFileVersion", 4.1)
    gmsh.option.setNumber("Mesh.Binary", 0)
    gmsh.option.setNumber("Mesh.SaveAll", 0)
    gmsh.write(OUT)
    n = len(tags)
    gmsh.finalize()
    print(f"wrote {OUT}: {n} nodes, {os.path.getsize(OUT)} bytes")


if __name__ == "__main__":
    main()
