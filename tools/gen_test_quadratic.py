#!/usr/bin/env python3
"""Write the quadratic (10-node) tetra reader-test files into tests/data/quadratic/.

gmsh 4.15.2 (Python API) meshes the box [0,1] x [0,1.2] x [0,0.8] (OCC box, mesh size
0.45, single thread, fixed seed) at element order 2: straight 10-node tets whose mid-edge
nodes sit at their edges' midpoints. gmsh writes it as MSH 4.1 ASCII (its own node order
for type 11: nodes 8 and 9 on edges (2,3) and (1,3)); meshio 5.3.5 converts the same mesh
to VTK's order (8 on (1,3), 9 on (2,3)) and writes a VTU (binary, zlib) and a legacy VTK
(ASCII) file. Point arrays, at all nodes (corners and mid-edge nodes):

    quad  = x^2 + 2 y z - z + 0.5 x y     a quadratic: the 10 shape functions reproduce it
    lin   = x - 2 y + 3 z                 a linear field

    box2.msh        MSH 4.1 ASCII (gmsh)
    box2.vtu        VTU, tetra10 (meshio)
    box2.vtk        legacy VTK 5.1 ASCII, tetra10 (meshio)
    ball2.vtu       the unit ball (mesh size 0.7, order 2), tetra10 (meshio): the mid-edge
                    nodes of boundary edges lie on the sphere, so those tets are curved;
                    point array "quad" only

Every file is read back with meshio and compared (points, tetra10 connectivity in VTK
order, arrays). Run from the repository root:

    python3 tools/gen_test_quadratic.py [--out tests/data/quadratic]
"""

import argparse
import os
import sys

import numpy as np

from gmsh_files import write_with_views

BOX = (1.0, 1.2, 0.8)
MESH_SIZE = 0.45
SEED = 20261215


def quad_field(p):
    x, y, z = p[:, 0], p[:, 1], p[:, 2]
    return x * x + 2.0 * y * z - z + 0.5 * x * y


def lin_field(p):
    return p[:, 0] - 2.0 * p[:, 1] + 3.0 * p[:, 2]


def mesh_box(path):
    import gmsh

    gmsh.initialize(["-nt", "1"])
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.option.setNumber("General.NumThreads", 1)
        gmsh.option.setNumber("Mesh.RandomSeed", SEED)
        gmsh.option.setNumber("Mesh.MeshSizeMin", MESH_SIZE)
        gmsh.option.setNumber("Mesh.MeshSizeMax", MESH_SIZE)
        gmsh.option.setNumber("Mesh.ElementOrder", 2)
        gmsh.option.setNumber("Mesh.SaveAll", 0)
        gmsh.model.add("box2")
        gmsh.model.occ.addBox(0, 0, 0, *BOX)
        gmsh.model.occ.synchronize()
        volumes = [tag for _, tag in gmsh.model.getEntities(3)]
        gmsh.model.addPhysicalGroup(3, volumes, name="volume")
        gmsh.model.mesh.generate(3)
        gmsh.model.mesh.setOrder(2)
        tags, coords, _ = gmsh.model.mesh.getNodes()
        points = coords.reshape(-1, 3)
        view_quad = gmsh.view.add("quad")
        view_lin = gmsh.view.add("lin")
        gmsh.view.addModelData(view_quad, 0, "box2", "NodeData", tags,
                               quad_field(points).reshape(-1, 1), 0.0, 1)
        gmsh.view.addModelData(view_lin, 0, "box2", "NodeData", tags,
                               lin_field(points).reshape(-1, 1), 0.0, 1)
        write_with_views(gmsh, path, (view_quad, view_lin))
    finally:
        gmsh.finalize()


def mesh_ball():
    """Points and tetra10 cells (meshio/VTK order) of the unit ball at order 2."""
    import gmsh

    gmsh.initialize(["-nt", "1"])
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.option.setNumber("General.NumThreads", 1)
        gmsh.option.setNumber("Mesh.RandomSeed", SEED)
        gmsh.option.setNumber("Mesh.MeshSizeMin", 0.7)
        gmsh.option.setNumber("Mesh.MeshSizeMax", 0.7)
        gmsh.option.setNumber("Mesh.ElementOrder", 2)
        gmsh.model.add("ball2")
        gmsh.model.occ.addSphere(0, 0, 0, 1.0)
        gmsh.model.occ.synchronize()
        gmsh.model.mesh.generate(3)
        gmsh.model.mesh.setOrder(2)
        tags, coords, _ = gmsh.model.mesh.getNodes()
        index = {int(t): i for i, t in enumerate(tags)}
        types, _, nodes = gmsh.model.mesh.getElements(3)
        (cells,) = [n for t, n in zip(types, nodes) if t == 11]
        cells = np.vectorize(index.get)(cells.reshape(-1, 10))
        # gmsh's type 11 has nodes 8 and 9 on edges (2,3) and (1,3); VTK the other way round.
        cells[:, [8, 9]] = cells[:, [9, 8]]
        return coords.reshape(-1, 3), cells
    finally:
        gmsh.finalize()


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default="tests/data/quadratic")
    args = ap.parse_args()
    os.makedirs(args.out, exist_ok=True)
    import meshio

    msh = os.path.join(args.out, "box2.msh")
    mesh_box(msh)
    m = meshio.read(msh)
    tetra10 = np.concatenate([c.data for c in m.cells if c.type == "tetra10"])
    points = m.points
    fields = {"quad": quad_field(points), "lin": lin_field(points)}
    out = meshio.Mesh(points, [("tetra10", tetra10)], point_data=fields)
    vtu = os.path.join(args.out, "box2.vtu")
    vtk = os.path.join(args.out, "box2.vtk")
    meshio.write(vtu, out, binary=True, compression="zlib")
    meshio.write(vtk, out, file_format="vtk", binary=False)

    # Read back and compare.
    for path in (vtu, vtk):
        back = meshio.read(path)
        cells = np.concatenate([c.data for c in back.cells if c.type == "tetra10"])
        assert np.array_equal(back.points, points), path
        assert np.array_equal(cells, tetra10), path
        for name, values in fields.items():
            assert np.allclose(back.point_data[name], values, rtol=0, atol=1e-12), (path, name)
    ball_points, ball_cells = mesh_ball()
    ball = os.path.join(args.out, "ball2.vtu")
    meshio.write(ball, meshio.Mesh(ball_points, [("tetra10", ball_cells)],
                                   point_data={"quad": quad_field(ball_points)}),
                 binary=True, compression="zlib")
    back = meshio.read(ball)
    assert np.array_equal(back.cells_dict["tetra10"], ball_cells)
    radius = np.linalg.norm(ball_points[ball_cells[:, 4:]], axis=2)
    curved = int(np.sum(np.any(np.abs(radius - 1.0) < 1e-9, axis=1)))
    print(f"ball: {len(ball_points)} nodes, {len(ball_cells)} tetra10, {curved} with a "
          "mid-edge node on the sphere", file=sys.stderr)

    # The mid-edge nodes are midpoints (straight tets), in meshio's (VTK) order.
    edges = [(0, 1), (1, 2), (0, 2), (0, 3), (1, 3), (2, 3)]
    for k, (i, j) in enumerate(edges):
        mid = 0.5 * (points[tetra10[:, i]] + points[tetra10[:, j]])
        assert np.allclose(points[tetra10[:, 4 + k]], mid, atol=1e-12), k
    print(f"{len(points)} nodes, {len(tetra10)} tetra10 -> {args.out}", file=sys.stderr)


if __name__ == "__main__":
    main()
