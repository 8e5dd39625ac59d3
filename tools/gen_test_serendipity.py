#!/usr/bin/env python3
"""Write the 20-node hexahedron and 15-node wedge reader-test files into tests/data/quadratic/.

gmsh 4.15.2 (Python API, one thread) meshes the box [0,1] x [0,1.2] x [0,0.8] at element
order 2 with incomplete (serendipity) second-order elements (Mesh.SecondOrderIncomplete):

    hex20.msh     a transfinite 2x2x2 grid of 20-node hexahedra (gmsh type 17)
    hex20.vtu     the same, converted to VTK's node order by meshio 5.3.5 (hexahedron20)
    wedge15.msh   a triangulated rectangle extruded in 2 layers: 15-node prisms (gmsh type 18)

meshio 5.3.5 cannot read gmsh's 15-node prisms (KeyError 'wedge15' in its cell table), so
wedge15 has no meshio twin: the test checks its order by geometry (each mid-edge node at the
midpoint of the edge VTK's order gives it). Point array, at every node:

    u = x^2 - y z + 2 x z + y + 1     a quadratic: both cells' functions reproduce it

Run from the repository root:

    python3 tools/gen_test_serendipity.py [--out tests/data/quadratic]
"""

import argparse
import os

import numpy as np

from gmsh_files import write_with_views


def field(p):
    x, y, z = p[:, 0], p[:, 1], p[:, 2]
    return x * x - y * z + 2.0 * x * z + y + 1.0


def mesh(kind, path):
    import gmsh

    gmsh.initialize(["-nt", "1"])
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.model.add(kind)
        if kind == "hex20":
            gmsh.model.occ.addBox(0, 0, 0, 1, 1.2, 0.8)
            gmsh.model.occ.synchronize()
            for _, tag in gmsh.model.getEntities(1):
                gmsh.model.mesh.setTransfiniteCurve(tag, 3)
            for _, tag in gmsh.model.getEntities(2):
                gmsh.model.mesh.setTransfiniteSurface(tag)
                gmsh.model.mesh.setRecombine(2, tag)
            for _, tag in gmsh.model.getEntities(3):
                gmsh.model.mesh.setTransfiniteVolume(tag)
        else:
            s = gmsh.model.occ.addRectangle(0, 0, 0, 1, 1.2)
            gmsh.model.occ.extrude([(2, s)], 0, 0, 0.8, numElements=[2], recombine=True)
            gmsh.model.occ.synchronize()
            gmsh.option.setNumber("Mesh.MeshSizeMax", 0.6)
        volumes = [t for _, t in gmsh.model.getEntities(3)]
        gmsh.model.addPhysicalGroup(3, volumes, name="volume")
        gmsh.option.setNumber("Mesh.SecondOrderIncomplete", 1)
        gmsh.option.setNumber("Mesh.ElementOrder", 2)
        gmsh.model.mesh.generate(3)
        tags, coords, _ = gmsh.model.mesh.getNodes()
        view = gmsh.view.add("u")
        gmsh.view.addModelData(view, 0, kind, "NodeData", tags,
                               field(coords.reshape(-1, 3)).reshape(-1, 1), 0.0, 1)
        write_with_views(gmsh, path, (view,))
        types, elements, _ = gmsh.model.mesh.getElements(3)
        print(f"{path}: gmsh element types {list(types)}, {sum(len(e) for e in elements)} cells")
    finally:
        gmsh.finalize()


def main():
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", default="tests/data/quadratic")
    out = parser.parse_args().out
    os.makedirs(out, exist_ok=True)
    mesh("hex20", os.path.join(out, "hex20.msh"))
    mesh("wedge15", os.path.join(out, "wedge15.msh"))
    import meshio

    m = meshio.read(os.path.join(out, "hex20.msh"))
    cells = [c for c in m.cells if c.type == "hexahedron20"]
    assert cells and len(cells[0].data) == 8, m.cells
    meshio.write(os.path.join(out, "hex20.vtu"),
                 meshio.Mesh(m.points, cells, point_data={"u": field(m.points)}))
    back = meshio.read(os.path.join(out, "hex20.vtu"))
    assert np.array_equal(back.cells[0].data, cells[0].data)
    print(f"{out}/hex20.vtu: {len(m.points)} points, 8 hexahedron20 (meshio)")


if __name__ == "__main__":
    main()
