#!/usr/bin/env python3
"""Write the small committed reader-test files into tests/data/.

One irregular tetrahedral mesh of the box [0,1] x [0,2] x [0,1] (gmsh 3D
Delaunay, single thread, so the output is reproducible), with point data

    "lin" = 2x - 3y + 0.5z + 1      scalar, float64   (written first)
    "vec" = (x, y, z)               vector, float64   (written second)

Every 7th tet (0-based tet index i with i % 7 == 0) has its vertices 2 and 3
(0-based) swapped, so it has NEGATIVE orientation det[b-a, c-a, d-a] < 0; all
other tets are positive.  The same connectivity (inverted tets included) goes
into every file below, so all files describe exactly the same mesh.

    small_51_binary.vtk   meshio, VTK legacy 5.1 BINARY  (OFFSETS/CONNECTIVITY)
    small_51_ascii.vtk    meshio, VTK legacy 5.1 ASCII
    small_42_ascii.vtk    meshio, VTK legacy 4.2 ASCII   (classic "CELLS n size")
    small.node/.ele       by hand: TetGen, 1-based, 2 node attributes (lin, vec_x),
                          boundary markers, region attribute, comments, blank lines
    small0.node/.ele      by hand: TetGen, 0-based, 1 node attribute (lin),
                          no markers, no region attribute
    tiny_field_scalars_lut.vtk   hand-written VTK 3.0 ASCII (literal text below)

Run from the repository root:   python3 tools/gen_test_meshes.py [-d tests/data]
"""

import argparse
import os
import sys

import numpy as np

BOX = (1.0, 2.0, 1.0)
INVERT_EVERY = 7
SEED = 20240611
N_INNER = 30
SIZE_EXPR = "0.5+0.1*y"


def lin_field(p):
    return 2.0 * p[:, 0] - 3.0 * p[:, 1] + 0.5 * p[:, 2] + 1.0


def signed_volumes6(points, tets):
    a, b, c, d = (points[tets[:, k]] for k in range(4))
    return np.einsum("ij,ij->i", np.cross(b - a, c - a), d - a)


def make_mesh():
    """gmsh tets of the box, all positively oriented, nodes in gmsh tag order."""
    import gmsh

    gmsh.initialize(readConfigFiles=False)
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.option.setNumber("General.NumThreads", 1)
        gmsh.option.setNumber("Mesh.RandomSeed", 1)
        gmsh.model.add("small_box")
        vol = gmsh.model.occ.addBox(0, 0, 0, *BOX)
        # Seeded random interior points, embedded as mesh nodes, so the coarse
        # mesh has a real interior (otherwise nearly every node is on the box).
        rng = np.random.default_rng(SEED)
        inner = rng.uniform(0.15, 0.85, size=(N_INNER, 3)) * np.array(BOX)
        ptags = [gmsh.model.occ.addPoint(*map(float, q)) for q in inner]
        gmsh.model.occ.synchronize()
        gmsh.model.mesh.embed(0, ptags, 3, vol)
        # Mildly graded size (finer at small y) so the mesh is clearly irregular.
        fld = gmsh.model.mesh.field.add("MathEval")
        gmsh.model.mesh.field.setString(fld, "F", SIZE_EXPR)
        gmsh.model.mesh.field.setAsBackgroundMesh(fld)
        for opt in ("Mesh.MeshSizeFromPoints", "Mesh.MeshSizeFromCurvature",
                    "Mesh.MeshSizeExtendFromBoundary"):
            gmsh.option.setNumber(opt, 0)
        gmsh.option.setNumber("Mesh.Algorithm", 6)
        gmsh.option.setNumber("Mesh.Algorithm3D", 1)
        gmsh.model.mesh.generate(3)
        node_tags, coords, _ = gmsh.model.mesh.getNodes()
        etypes, _, enodes = gmsh.model.mesh.getElements(3)
        tet_tags = [n for t, n in zip(etypes, enodes) if t == 4][0].reshape(-1, 4)
    finally:
        gmsh.finalize()
    coords = coords.reshape(-1, 3)
    order = np.argsort(node_tags)
    node_tags, coords = node_tags[order], coords[order]
    keep = np.isin(node_tags, np.unique(tet_tags))
    node_tags, coords = node_tags[keep], coords[keep]
    tets = np.searchsorted(node_tags, tet_tags).astype(np.int64)
    # Snap boundary coordinates exactly onto the box faces.
    for d, hi in enumerate(BOX):
        coords[np.abs(coords[:, d]) < 1e-12, d] = 0.0
        coords[np.abs(coords[:, d] - hi) < 1e-12, d] = hi
    v = signed_volumes6(coords, tets)
    neg = v < 0
    tets[neg, 2], tets[neg, 3] = tets[neg, 3].copy(), tets[neg, 2].copy()
    assert np.all(signed_volumes6(coords, tets) > 0)
    return np.ascontiguousarray(coords, dtype=np.float64), tets


def invert_some(tets):
    tets = tets.copy()
    idx = np.arange(0, len(tets), INVERT_EVERY)
    tets[idx, 2], tets[idx, 3] = tets[idx, 3].copy(), tets[idx, 2].copy()
    return tets, idx


def boundary_marker(p):
    on = np.zeros(len(p), dtype=bool)
    for d, hi in enumerate(BOX):
        on |= (p[:, d] == 0.0) | (p[:, d] == hi)
    return on.astype(int)


def region_attr(p, tets):
    # 1 where the tet centroid has y < 1, else 2.
    cy = p[tets].mean(axis=1)[:, 1]
    return np.where(cy < 1.0, 1, 2)


def g(x):
    """Shortest float repr that round-trips exactly."""
    return repr(float(x))


def write_tetgen_1based(base, p, tets, lin):
    marker = boundary_marker(p)
    region = region_attr(p, tets)
    n, t = len(p), len(tets)
    half_n, half_t = n // 2, t // 2
    with open(base + ".node", "w", newline="\n") as f:
        f.write("# small.node -- TetGen node file, written by tools/gen_test_meshes.py\n")
        f.write("# header: <#points> <dim> <#attributes> <#boundary markers>\n")
        f.write("\n")
        f.write(f"{n} 3 2 1   # attributes: lin, vec_x; marker 1 = on box boundary\n")
        f.write("\n")
        f.write("# <index> <x> <y> <z> <lin> <vec_x> <boundary marker>\n")
        for i in range(n):
            if i == half_n:
                f.write("\n# comment and blank line in the middle of the node list\n\n")
            x, y, z = p[i]
            f.write(f"{i + 1} {g(x)} {g(y)} {g(z)} {g(lin[i])} {g(x)} {marker[i]}\n")
        f.write("\n# end of small.node\n")
    with open(base + ".ele", "w", newline="\n") as f:
        f.write("# small.ele -- TetGen element file, written by tools/gen_test_meshes.py\n")
        f.write("# header: <#tetrahedra> <nodes per tet> <#region attributes>\n")
        f.write("\n")
        f.write(f"{t} 4 1\n")
        f.write("# <index> <n1> <n2> <n3> <n4> <region>   (1-based node indices)\n")
        for i in range(t):
            if i == half_t:
                f.write("\n# comment and blank line in the middle of the tet list\n\n")
            a, b, c, d = (int(k) + 1 for k in tets[i])
            f.write(f"{i + 1} {a} {b} {c} {d} {region[i]}\n")
        f.write("\n")
    return marker, region


def write_tetgen_0based(base, p, tets, lin):
    with open(base + ".node", "w", newline="\n") as f:
        f.write("# small0.node -- TetGen, 0-based, 1 attribute (lin), no markers\n")
        f.write(f"{len(p)} 3 1 0\n")
        for i, (x, y, z) in enumerate(p):
            f.write(f"{i} {g(x)} {g(y)} {g(z)} {g(lin[i])}\n")
    with open(base + ".ele", "w", newline="\n") as f:
        f.write("# small0.ele -- TetGen, 0-based node indices, no region attribute\n")
        f.write(f"{len(tets)} 4 0\n")
        for i, (a, b, c, d) in enumerate(tets):
            f.write(f"{i} {a} {b} {c} {d}\n")


TINY = """\
# vtk DataFile Version 3.0
tiny: 2 tets, SCALARS temp + LOOKUP_TABLE default, then a FIELD block
ASCII
DATASET UNSTRUCTURED_GRID
POINTS 5 float
0 0 0
1 0 0
0 1 0
0 0 1
1 1 1
CELLS 2 10
4 0 1 2 3
4 1 2 3 4
CELL_TYPES 2
10
10
POINT_DATA 5
SCALARS temp float 1
LOOKUP_TABLE default
10 11.5 12
-3.25 100
FIELD FieldData 2
pressure 1 5 double
0.5 1.5 2.5 3.5 4.5
velocity 3 5 float
1 0 0
0 1 0
0 0 1
-1 -2 -3
0.25 0.5 0.75
"""


def read_tetgen(base):
    """Minimal independent TetGen reader used to verify the hand-written pair."""
    def numbers(path):
        rows = []
        with open(path) as f:
            for line in f:
                tok = line.split("#", 1)[0].split()
                if tok:
                    rows.append(tok)
        return rows

    nrows = numbers(base + ".node")
    n, dim, na, nb = map(int, nrows[0])
    nodes = np.array(nrows[1:1 + n], dtype=float)
    assert dim == 3 and nodes.shape == (n, 4 + na + nb) and len(nrows) == n + 1
    first = int(nodes[0, 0])
    erows = numbers(base + ".ele")
    t, npt, ra = map(int, erows[0])
    ele = np.array(erows[1:1 + t], dtype=np.int64)
    assert npt == 4 and ele.shape == (t, 5 + ra) and len(erows) == t + 1
    return first, nodes[:, 1:4], nodes[:, 4:4 + na], nodes[:, 4 + na:], \
        ele[:, 1:5] - first, ele[:, 5:]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("-d", "--dir", default="tests/data")
    args = ap.parse_args(argv)

    import meshio

    os.makedirs(args.dir, exist_ok=True)
    pj = lambda name: os.path.join(args.dir, name)  # noqa: E731

    p, tets_pos = make_mesh()
    tets, inv_idx = invert_some(tets_pos)
    lin = lin_field(p)
    vec = p.copy()
    vol6 = signed_volumes6(p, tets)
    assert np.all((vol6 < 0) == np.isin(np.arange(len(tets)), inv_idx))

    def mk():
        return meshio.Mesh(points=p.copy(), cells=[("tetra", tets.copy())],
                           point_data={"lin": lin.copy(), "vec": vec.copy()})

    meshio.write(pj("small_51_binary.vtk"), mk(), file_format="vtk", binary=True)
    meshio.write(pj("small_51_ascii.vtk"), mk(), file_format="vtk", binary=False)
    # meshio 5.3.5: file_format="vtk42" -> 4.2 writer; note that its "vtk51" key
    # is mis-registered to the 4.2 writer too, so plain "vtk" is used for 5.1.
    meshio.write(pj("small_42_ascii.vtk"), mk(), file_format="vtk42", binary=False)
    marker, region = write_tetgen_1based(pj("small"), p, tets, lin)
    write_tetgen_0based(pj("small0"), p, tets, lin)
    with open(pj("tiny_field_scalars_lut.vtk"), "w", newline="\n") as f:
        f.write(TINY)

    # ------------------------------------------------------------------ verify
    print(f"mesh: {len(p)} nodes, {len(tets)} tets, {len(inv_idx)} inverted "
          f"(indices 0,7,14,..,{inv_idx[-1]}), volume {np.abs(vol6).sum() / 6:.12f}")
    print(f"  boundary-marked nodes {marker.sum()}, region 1/2 tets "
          f"{(region == 1).sum()}/{(region == 2).sum()}")
    print(f"  lin range [{lin.min():.6g}, {lin.max():.6g}]")
    for name in ("small_51_binary.vtk", "small_51_ascii.vtk", "small_42_ascii.vtk"):
        m = meshio.read(pj(name))
        with open(pj(name), "rb") as f:
            head = f.readline().decode().strip()
        ok = (np.array_equal(m.points, p) and np.array_equal(m.cells[0].data, tets)
              and np.array_equal(m.point_data["lin"], lin)
              and np.array_equal(m.point_data["vec"], vec)
              and list(m.point_data) == ["lin", "vec"])
        print(f"  {name:22s} {os.path.getsize(pj(name)):6d} B  '{head}'  "
              f"{len(m.points)} pts {len(m.cells[0].data)} tets "
              f"arrays {list(m.point_data)}  exact={ok}")
        assert ok, name
    for base, attrs, nmark, nreg in (("small", 2, 1, 1), ("small0", 1, 0, 0)):
        first, q, at, mk_, el, rg = read_tetgen(pj(base))
        ok = (np.array_equal(q, p) and np.array_equal(el, tets)
              and at.shape[1] == attrs and np.array_equal(at[:, 0], lin)
              and (attrs < 2 or np.array_equal(at[:, 1], p[:, 0]))
              and mk_.shape[1] == nmark and rg.shape[1] == nreg
              and (nmark == 0 or np.array_equal(mk_[:, 0], marker))
              and (nreg == 0 or np.array_equal(rg[:, 0], region)))
        sz = os.path.getsize(pj(base + ".node")) + os.path.getsize(pj(base + ".ele"))
        print(f"  {base}.node/.ele {sz:6d} B  base {first}  {len(q)} pts "
              f"{len(el)} tets  exact={ok}")
        assert ok, base
    m0 = meshio.read(pj("small0.node"), file_format="tetgen")
    assert np.array_equal(m0.points, p) and np.array_equal(m0.cells[0].data, tets)
    print("  small0 also reads back exactly with meshio's tetgen reader")
    mt = meshio.read(pj("tiny_field_scalars_lut.vtk"))
    print(f"  tiny_field_scalars_lut.vtk {os.path.getsize(pj('tiny_field_scalars_lut.vtk'))} B"
          f"  {len(mt.points)} pts {len(mt.cells[0].data)} tets  point_data "
          + ", ".join(f"{k}{v.shape}{v.dtype}" for k, v in mt.point_data.items()))
    vt = signed_volumes6(mt.points.astype(float), mt.cells[0].data)
    assert np.all(vt > 0), vt
    return 0


if __name__ == "__main__":
    sys.exit(main())
