#!/usr/bin/env python3
"""Write the 13-node (quadratic) pyramid reader-test files into tests/data/quadratic/.

The mesh is built here node by node (no mesher): the box [0,1] x [0,1.2] x [0,0.8] is cut
into a 2x2x2 grid of cuboids and every cuboid into 6 straight-sided 13-node pyramids, one
per face of the cuboid, apex at the cuboid's centre: 48 pyramids. Nodes are deduplicated
by position, so a base shared by two neighbouring cuboids, and every mid-edge node, is one
node for all cells that touch it (every mid-edge node sits at its edge's midpoint).

Orientation: base corners 0-3 run so that the apex 4 lies on the side of the base's
right-handed normal (x1-x0) x (x2-x0), i.e. det[x1-x0, x3-x0, x4-x0] > 0. This is what
VTK expects (vtkCellValidator reports the cells valid; vtkQuadraticPyramid's base face is
listed 0,3,2,1 = outward) and what gmsh's reference pyramid has (apex at z=+1 over the base
(-1,-1,0) (1,-1,0) (1,1,0) (-1,1,0)); gmsh's Jacobian is positive in every cell.

Node orders (checked below against gmsh's reference coordinates, VTK's cell edges and
meshio's permutation table):

    VTK 27 (VTK_QUADRATIC_PYRAMID)  0-3 base, 4 apex, 5:(0,1) 6:(1,2) 7:(2,3) 8:(3,0)
                                    9:(0,4) 10:(1,4) 11:(2,4) 12:(3,4)
    gmsh 19 (Pyramid 13)            0-4 the same corners, 5:(0,1) 6:(0,3) 7:(0,4) 8:(1,2)
                                    9:(1,4) 10:(2,3) 11:(2,4) 12:(3,4)
    gmsh node j = VTK node [0,1,2,3,4,5,8,9,6,10,7,11,12][j]
    VTK node i  = gmsh node [0,1,2,3,4,5,8,10,6,7,9,11,12][i]  (meshio 5.3.5's table)

Point array, at every node (not a polynomial; nothing reproduces it exactly):

    u = sin(12.9898 x + 78.233 y + 37.719 z) + 0.3 cos(5 x y)

rounded to 16 significant digits (gmsh writes view values and coordinates with "%.16g";
coordinates are the doubles nearest the exact decimals k/4 of a cuboid step), so both
files hold bit-identical coordinates and values.

Files:

    pyramid13.msh               MSH 4.1 ASCII by gmsh 4.15.2's Python API (addDiscreteEntity,
                                addNodes, addElements; physical volume "volume"): type 19 in
                                gmsh's order; 153 node tags shuffled and sparse (odd numbers
                                101..405), element tags 1001..1048; `u` as a NodeData view "u"
    pyramid13.vtu               the same mesh in VTK's order, written by VTK 9.7.2's
                                vtkXMLUnstructuredGridWriter (appended raw, no compressor,
                                UInt32 headers, Float64 points and u, Int64 connectivity)
    pyramid13_vtk_samples.json  the oracle: 4 points per cell at seeded random parametric
                                coordinates r, s in [0.1, 0.9], t in [0.05, 0.85] of VTK's
                                pyramid (a collapsed cube: pcoords [0,1]^3 is the whole cell,
                                t = 1 the apex); x from cell.EvaluateLocation, value =
                                sum_k weights[k] u[node k] with vtkQuadraticPyramid's weights;
                                {"description", "points", "values", "cells", "pcoords"}

meshio 5.3.5 has the gmsh<->VTK permutation for pyramid13 (checked above) but cannot read
the .msh (KeyError 'pyramid13': its CellBlock dimension table lacks the type), so the .vtu
is VTK's own and the .msh has no meshio twin.

Checks printed (VTK 9.7.2): every sample lies strictly inside its (convex) pyramid; Newton
on VTK's InterpolationFunctions recovers the pcoords to ~5e-15. VTK's own inversion
(cell.EvaluatePosition, vtkProbeFilter) is only good to ~1e-3 in pcoords (3.3e-3 in u): its
Newton stops at a 1e-3 step and vtkQuadraticPyramid.InterpolationDerivs are not the
derivatives of its InterpolationFunctions (up to 0.63 off at the samples). The Lebesgue
figure max sum_k |N_k| of the 13 weights on a 61^3 grid is 3.5 over pcoords [0,1]^3 (the
cell; at (0.5, 0.5, 0.25)) and 16.05859375 over [-0.25,1.25]^3 (at (-0.25, -0.25, -0.25));
a bounded local maximisation gives the same two numbers.

Run from the repository root:

    python3 tools/gen_test_pyramid13.py [--out tests/data/quadratic]
"""

import argparse
import contextlib
import io
import json
import os
import sys
from fractions import Fraction

import numpy as np

from gmsh_files import write_with_views

BOX = ("1", "1.2", "0.8")  # decimal strings: node coordinates are rounded once from them
N = 2  # cuboids per axis
SEED = 20261216
SAMPLES_PER_CELL = 4
VTK_QUADRATIC_PYRAMID = 27
GMSH_PYRAMID13 = 19

# VTK edge of each mid-edge node 5..12 (the brief's table; checked against VTK below).
VTK_EDGES = [(0, 1), (1, 2), (2, 3), (3, 0), (0, 4), (1, 4), (2, 4), (3, 4)]
# gmsh's mid-edge nodes 5..12 (checked against gmsh's reference coordinates below).
GMSH_EDGES = [(0, 1), (0, 3), (0, 4), (1, 2), (1, 4), (2, 3), (2, 4), (3, 4)]
# gmsh node j is VTK node GMSH_FROM_VTK[j]; VTK node i is gmsh node VTK_FROM_GMSH[i].
GMSH_FROM_VTK = [0, 1, 2, 3, 4, 5, 8, 9, 6, 10, 7, 11, 12]
VTK_FROM_GMSH = [0, 1, 2, 3, 4, 5, 8, 10, 6, 7, 9, 11, 12]


def field(p):
    """u at the points, rounded to 16 significant digits: gmsh writes view values with
    "%.16g", so this makes the .msh and .vtu values bit-identical."""
    x, y, z = p[:, 0], p[:, 1], p[:, 2]
    u = np.sin(12.9898 * x + 78.233 * y + 37.719 * z) + 0.3 * np.cos(5.0 * x * y)
    return np.array([float("%.16g" % v) for v in u])


def same_edge(a, b):
    return tuple(sorted(a)) == tuple(sorted(b))


def check_orders():
    """Check the node tables against gmsh, VTK and meshio themselves."""
    import gmsh
    import vtk
    from meshio.gmsh.common import _gmsh_to_meshio_order, _meshio_to_gmsh_order

    assert [GMSH_FROM_VTK[i] for i in VTK_FROM_GMSH] == list(range(13))
    for j in range(5, 13):  # gmsh node j = VTK node GMSH_FROM_VTK[j]: same edge
        assert same_edge(GMSH_EDGES[j - 5], VTK_EDGES[GMSH_FROM_VTK[j] - 5]), j

    gmsh.initialize(["-nt", "1"])
    try:
        name, dim, order, nnodes, ref, ncorner = gmsh.model.mesh.getElementProperties(
            GMSH_PYRAMID13)
    finally:
        gmsh.finalize()
    ref = np.array(ref).reshape(-1, 3)
    assert (name, dim, order, nnodes, ncorner) == ("Pyramid 13", 3, 2, 13, 5), name
    for j, (a, b) in enumerate(GMSH_EDGES, start=5):
        assert np.allclose(ref[j], 0.5 * (ref[a] + ref[b])), (j, ref[j])
    n = np.cross(ref[1] - ref[0], ref[2] - ref[0])
    assert np.dot(n, ref[4] - ref[0]) > 0  # gmsh's apex is on the base normal's side
    print(f"gmsh type 19 '{name}' reference nodes:", ref.tolist())

    cell = vtk.vtkQuadraticPyramid()
    cell.GetPointIds().SetNumberOfIds(13)
    cell.GetPoints().SetNumberOfPoints(13)
    for i in range(13):
        cell.GetPointIds().SetId(i, i)
        cell.GetPoints().SetPoint(i, 0.0, 0.0, 0.0)
    edges = []
    for e in range(cell.GetNumberOfEdges()):
        ids = cell.GetEdge(e).GetPointIds()
        edges.append(tuple(ids.GetId(k) for k in range(3)))
    assert edges == [(a, b, m) for m, (a, b) in enumerate(VTK_EDGES, start=5)], edges
    base = cell.GetFace(0).GetPointIds()
    assert [base.GetId(k) for k in range(4)] == [0, 3, 2, 1]  # outward = away from apex
    print("VTK type 27 edges (a, b, mid):", edges)

    row = np.arange(13)[None, :]
    m2v = _gmsh_to_meshio_order("pyramid13", row)[0].tolist()
    v2m = _meshio_to_gmsh_order("pyramid13", row)[0].tolist()
    assert m2v == VTK_FROM_GMSH and v2m == GMSH_FROM_VTK, (m2v, v2m)
    print("meshio 5.3.5 pyramid13: vtk[i] = gmsh[%s], gmsh[j] = vtk[%s]" % (m2v, v2m))


def build_mesh():
    """Return points[n,3] and cells[48,13] (VTK order, 0-based point indices)."""
    h = np.array([float(b) for b in BOX]) / N
    quarter = [Fraction(b) / (4 * N) for b in BOX]
    key_of = {}
    points = []

    def node(x):
        # every node is on the lattice of quarter cuboid steps
        q = x * 4.0 / h
        k = tuple(int(v) for v in np.rint(q))
        assert np.allclose(q, k, atol=1e-9), x
        if k not in key_of:
            key_of[k] = len(points)
            # the double nearest to the exact decimal coordinate: gmsh's "%.16g" keeps it
            points.append(np.array([float(q * c) for q, c in zip(quarter, k)]))
        return key_of[k]

    cells = []
    for i in range(N):
        for j in range(N):
            for k in range(N):
                lo = np.array([i, j, k], dtype=np.float64) * h  # only for the keys
                centre = lo + 0.5 * h
                for axis in range(3):
                    for side in (0, 1):
                        a, b = [d for d in range(3) if d != axis]
                        quad = []
                        for (da, db) in ((0, 0), (1, 0), (1, 1), (0, 1)):
                            off = np.zeros(3)
                            off[axis] = side
                            off[a], off[b] = da, db
                            quad.append(lo + off * h)
                        nrm = np.cross(quad[1] - quad[0], quad[2] - quad[0])
                        if np.dot(nrm, centre - quad[0]) < 0:
                            quad = [quad[0], quad[3], quad[2], quad[1]]
                        corners = quad + [centre]
                        pos = corners + [0.5 * (corners[p] + corners[q]) for p, q in VTK_EDGES]
                        cells.append([node(x) for x in pos])
    points = np.array(points)
    cells = np.array(cells, dtype=np.int64)
    # orientation: det[x1-x0, x3-x0, x4-x0] > 0 in every cell
    x = points[cells]
    det = np.linalg.det(np.stack([x[:, 1] - x[:, 0], x[:, 3] - x[:, 0],
                                  x[:, 4] - x[:, 0]], axis=1))
    assert np.all(det > 0), det
    assert len(np.unique(cells)) == len(points)
    return points, cells


def write_msh(path, points, cells, tags):
    import gmsh

    gmsh.initialize(["-nt", "1"])
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.model.add("pyramid13")
        gmsh.model.addDiscreteEntity(3, 1)
        gmsh.model.mesh.addNodes(3, 1, tags.tolist(), points.ravel().tolist())
        etags = 1001 + np.arange(len(cells))
        conn = tags[cells[:, GMSH_FROM_VTK]]
        gmsh.model.mesh.addElements(3, 1, [GMSH_PYRAMID13], [etags.tolist()],
                                    [conn.ravel().tolist()])
        gmsh.model.addPhysicalGroup(3, [1], name="volume")
        view = gmsh.view.add("u")
        gmsh.view.addModelData(view, 0, "pyramid13", "NodeData", tags.tolist(),
                               field(points).reshape(-1, 1).tolist(), 0.0, 1)
        write_with_views(gmsh, path, (view,))
    finally:
        gmsh.finalize()

    # read back with gmsh: tags, coordinates, connectivity, positive Jacobians
    gmsh.initialize(["-nt", "1"])
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.open(path)
        ntags, coords, _ = gmsh.model.mesh.getNodes()
        back = dict(zip(ntags.tolist(), coords.reshape(-1, 3)))
        assert sorted(back) == sorted(tags.tolist())
        for t, p in zip(tags.tolist(), points):
            assert np.array_equal(back[t], p), t
        types, etags, enodes = gmsh.model.mesh.getElements(3)
        assert list(types) == [GMSH_PYRAMID13], types
        assert np.array_equal(np.array(enodes[0]).reshape(-1, 13),
                              tags[cells[:, GMSH_FROM_VTK]])
        views = gmsh.view.getTags()
        assert len(views) == 1, views
        assert gmsh.option.getString(f"View[{gmsh.view.getIndex(views[0])}].Name") == "u"
        kind, vtags, vdata, _, ncomp = gmsh.view.getModelData(views[0], 0)
        assert kind == "NodeData" and ncomp == 1, (kind, ncomp)
        vback = dict(zip(np.asarray(vtags).tolist(), np.asarray(vdata).ravel().tolist()))
        assert [vback[t] for t in tags.tolist()] == field(points).tolist()  # bit-exact
        local = [0.0, 0.0, 0.3, 0.5, -0.2, 0.1, -0.6, 0.6, 0.2, 0.9, 0.9, 0.05]
        dets = gmsh.model.mesh.getJacobians(GMSH_PYRAMID13, local)[1]
        assert np.all(np.array(dets) > 0), min(dets)
        print(f"{path}: {len(ntags)} nodes (tags {min(ntags)}..{max(ntags)}, shuffled), "
              f"{len(etags[0])} gmsh type-19 cells; gmsh Jacobian det min {min(dets):.4g} > 0")
    finally:
        gmsh.finalize()


def vtk_grid(points, cells):
    from vtkmodules.util.numpy_support import numpy_to_vtk
    from vtkmodules.vtkCommonCore import VTK_TYPE_INT64, VTK_UNSIGNED_CHAR, vtkPoints
    from vtkmodules.vtkCommonDataModel import vtkCellArray, vtkUnstructuredGrid

    ug = vtkUnstructuredGrid()
    p = vtkPoints()
    p.SetData(numpy_to_vtk(np.ascontiguousarray(points, dtype=np.float64), deep=1))
    ug.SetPoints(p)
    offsets = np.arange(len(cells) + 1, dtype=np.int64) * 13
    ca = vtkCellArray()
    ca.SetData(numpy_to_vtk(offsets, deep=1, array_type=VTK_TYPE_INT64),
               numpy_to_vtk(cells.ravel().copy(), deep=1, array_type=VTK_TYPE_INT64))
    types = np.full(len(cells), VTK_QUADRATIC_PYRAMID, dtype=np.uint8)
    ug.SetCells(numpy_to_vtk(types, deep=1, array_type=VTK_UNSIGNED_CHAR), ca)
    u = numpy_to_vtk(field(points), deep=1)
    u.SetName("u")
    ug.GetPointData().AddArray(u)
    return ug


def write_vtu(path, points, cells):
    from vtkmodules.util.numpy_support import vtk_to_numpy
    from vtkmodules.vtkFiltersGeneral import vtkCellValidator
    from vtkmodules.vtkIOXML import vtkXMLUnstructuredGridWriter

    ug = vtk_grid(points, cells)
    cv = vtkCellValidator()
    cv.SetInputData(ug)
    cv.Update()
    state = vtk_to_numpy(cv.GetOutput().GetCellData().GetArray("ValidityState"))
    assert np.all(state == 0), state  # 0 = Valid (32 would be WrongFaceOrientation)
    w = vtkXMLUnstructuredGridWriter()
    w.SetFileName(path)
    w.SetInputData(ug)
    w.SetDataModeToAppended()
    w.EncodeAppendedDataOff()
    w.SetCompressorTypeToNone()
    if w.Write() != 1:
        sys.exit(f"vtkXMLUnstructuredGridWriter failed for {path}")
    print(f"{path}: {len(points)} points, {len(cells)} VTK type-27 cells "
          f"(vtkXMLUnstructuredGridWriter, appended raw; vtkCellValidator: all valid)")


def check_meshio(msh, points, cells, tags):
    import meshio

    try:
        with contextlib.redirect_stdout(io.StringIO()):  # meshio prints a blank line
            m = meshio.read(msh)
    except KeyError as e:  # meshio 5.3.5: its topological_dimension table lacks pyramid13
        assert e.args == ("pyramid13",), e.args
        print(f"meshio {meshio.__version__} cannot read {msh}: KeyError 'pyramid13' "
              "(CellBlock's dimension table), although its gmsh permutation has it")
        return
    blocks = [c for c in m.cells if c.type == "pyramid13"]
    assert len(blocks) == 1 and len(blocks[0].data) == len(cells), m.cells
    # meshio numbers points by its own order; compare by coordinates, cell by cell
    got = m.points[blocks[0].data]
    assert np.array_equal(got, points[cells]), "meshio's VTK order differs"
    uu = m.point_data.get("u")
    if uu is not None:
        uu = np.asarray(uu).ravel()
        ok = np.array_equal(uu[blocks[0].data], field(points)[cells])
        print(f"meshio 5.3.5 reads {msh}: pyramid13 cells equal (by coordinates) to the VTU's;"
              f" NodeData u {'matches' if ok else 'DOES NOT match'} by node")
    else:
        print(f"meshio 5.3.5 reads {msh}: pyramid13 cells equal to the VTU's; no u "
              f"(point_data keys {list(m.point_data)})")


def weights_of(pc):
    import vtk

    w = [0.0] * 13
    vtk.vtkQuadraticPyramid.InterpolationFunctions(pc, w)
    return w


def lebesgue(lo, hi, n=61):
    grid = np.linspace(lo, hi, n)
    best, where = -1.0, None
    for r in grid:
        for s in grid:
            for t in grid:
                v = sum(abs(w) for w in weights_of((r, s, t)))
                if v > best:
                    best, where = v, (float(r), float(s), float(t))
    return best, where


def derivs_mismatch(pcs):
    import vtk

    worst = 0.0
    for pc in pcs:
        d = [0.0] * 39
        vtk.vtkQuadraticPyramid.InterpolationDerivs(pc, d)
        for a in range(3):
            e = np.zeros(3)
            e[a] = 1e-6
            fd = (np.array(weights_of(list(pc + e))) - np.array(weights_of(list(pc - e)))) / 2e-6
            worst = max(worst, float(np.max(np.abs(fd - np.array(d[13 * a:13 * a + 13])))))
    return worst


def invert(cell, x, steps=50):
    """pcoords of x in cell by Newton on cell.EvaluateLocation (central-difference Jacobian)."""
    import vtk

    def loc(pc):
        y = [0.0, 0.0, 0.0]
        cell.EvaluateLocation(vtk.reference(0), list(pc), y, [0.0] * 13)
        return np.array(y)

    pc = np.array([0.5, 0.5, 0.3])
    for _ in range(steps):
        jac = np.stack([(loc(pc + e) - loc(pc - e)) / 2e-7 for e in np.eye(3) * 1e-7], axis=1)
        step = np.linalg.solve(jac, np.array(x) - loc(pc))
        pc = pc + step
        if np.max(np.abs(step)) < 1e-15:
            break
    return pc


def samples(vtu, out_json):
    import vtk
    from vtkmodules.util.numpy_support import vtk_to_numpy

    rd = vtk.vtkXMLUnstructuredGridReader()
    rd.SetFileName(vtu)
    rd.Update()
    ug = rd.GetOutput()
    u = vtk_to_numpy(ug.GetPointData().GetArray("u"))
    rng = np.random.default_rng(SEED)
    pts, vals, cid, pcs = [], [], [], []
    worst_pc = worst_cell = 0.0
    for c in range(ug.GetNumberOfCells()):
        cell = ug.GetCell(c)
        assert cell.GetCellType() == VTK_QUADRATIC_PYRAMID
        ids = [cell.GetPointId(k) for k in range(13)]
        corners = np.array([ug.GetPoint(i) for i in ids[:5]])
        for _ in range(SAMPLES_PER_CELL):
            pc = [float(rng.uniform(0.1, 0.9)), float(rng.uniform(0.1, 0.9)),
                  float(rng.uniform(0.05, 0.85))]
            x = [0.0, 0.0, 0.0]
            w = [0.0] * 13
            cell.EvaluateLocation(vtk.reference(0), pc, x, w)
            value = float(sum(w[k] * u[ids[k]] for k in range(13)))
            # the point is strictly inside the (convex, straight-sided) pyramid
            faces = [(0, 3, 2), (0, 1, 4), (1, 2, 4), (2, 3, 4), (3, 0, 4)]
            for a, b, d in faces:
                nrm = np.cross(corners[b] - corners[a], corners[d] - corners[a])
                assert np.dot(nrm, np.array(x) - corners[a]) < -1e-9, (c, pc)
            # VTK maps x back: EvaluatePosition on the same cell
            closest, pc2, w2 = [0.0] * 3, [0.0] * 3, [0.0] * 13
            sub, dist2 = vtk.reference(0), vtk.reference(0.0)
            inside = cell.EvaluatePosition(x, closest, sub, pc2, dist2, w2)
            assert inside == 1, (c, pc, inside)
            v2 = sum(w2[k] * u[ids[k]] for k in range(13))
            worst_pc = max(worst_pc, float(np.max(np.abs(np.array(pc2) - pc))))
            worst_cell = max(worst_cell, abs(v2 - value))
            pts.append([float(v) for v in x])
            vals.append(value)
            cid.append(c)
            pcs.append(pc)

    # vtkProbeFilter: VTK locates the cell itself and interpolates u
    probe_pts = vtk.vtkPoints()
    for p in pts:
        probe_pts.InsertNextPoint(*p)
    pd = vtk.vtkPolyData()
    pd.SetPoints(probe_pts)
    pf = vtk.vtkProbeFilter()
    pf.SetInputData(pd)
    pf.SetSourceData(ug)
    pf.Update()
    mask = vtk_to_numpy(pf.GetOutput().GetPointData().GetArray("vtkValidPointMask"))
    pu = vtk_to_numpy(pf.GetOutput().GetPointData().GetArray("u"))
    assert np.all(mask == 1), np.flatnonzero(mask != 1)
    worst_probe = float(np.max(np.abs(pu - np.array(vals))))
    print(f"VTK's inversion of the {len(pts)} samples: cell.EvaluatePosition on the sample's "
          f"cell: max |pcoords diff| {worst_pc:.3g}, max |u diff| {worst_cell:.3g}; "
          f"vtkProbeFilter: max |u diff| {worst_probe:.3g}")
    # VTK's Newton stops at a 1e-3 pcoords step and uses InterpolationDerivs, which are not
    # the derivatives of InterpolationFunctions: it is only ~1e-3 accurate. Bound it loosely.
    assert worst_pc < 2e-3 and worst_cell < 1e-2 and worst_probe < 1e-2
    print(f"  vtkQuadraticPyramid.InterpolationDerivs vs central differences of "
          f"InterpolationFunctions at the samples: max |diff| {derivs_mismatch(pcs):.3g}")
    worst_own = max(float(np.max(np.abs(invert(ug.GetCell(c), x) - pc)))
                    for c, x, pc in zip(cid, pts, pcs))
    print(f"  Newton on VTK's own InterpolationFunctions (finite-difference Jacobian): "
          f"max |pcoords diff| {worst_own:.3g}")
    assert worst_own < 1e-10

    doc = {
        "description": (
            "Oracle for tests/data/quadratic/pyramid13.vtu (and pyramid13.msh, the same mesh "
            "in gmsh's order): 48 straight 13-node pyramids filling [0,1]x[0,1.2]x[0,0.8], "
            "point array u = sin(12.9898 x + 78.233 y + 37.719 z) + 0.3 cos(5 x y). Per "
            f"cell, {SAMPLES_PER_CELL} points at random (numpy default_rng({SEED})) "
            "parametric coordinates r, s in [0.1, 0.9], t in [0.05, 0.85] of VTK 9.7.2's "
            "vtkQuadraticPyramid (collapsed cube, apex at t = 1); points from "
            "cell.EvaluateLocation, values = sum_k weights[k] * u[node k] with VTK's own "
            "13 weights (not u at the point). cells = 0-based VTU cell index per sample; "
            "pcoords = the parametric coordinates used. Written by "
            "tools/gen_test_pyramid13.py."),
        "points": pts,
        "values": vals,
        "cells": cid,
        "pcoords": pcs,
    }
    with open(out_json, "w") as f:
        json.dump(doc, f, indent=None)
        f.write("\n")
    print(f"{out_json}: {len(pts)} samples")


def main():
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", default="tests/data/quadratic")
    out = parser.parse_args().out
    os.makedirs(out, exist_ok=True)
    check_orders()
    points, cells = build_mesh()
    # sparse, shuffled gmsh node tags: odd numbers from 101, in a seeded random order
    tags = 101 + 2 * np.random.default_rng(SEED).permutation(len(points))
    msh = os.path.join(out, "pyramid13.msh")
    vtu = os.path.join(out, "pyramid13.vtu")
    write_msh(msh, points, cells, tags)
    write_vtu(vtu, points, cells)
    check_meshio(msh, points, cells, tags)
    samples(vtu, os.path.join(out, "pyramid13_vtk_samples.json"))
    for lo, hi in ((0.0, 1.0), (-0.25, 1.25)):
        best, where = lebesgue(lo, hi)
        print(f"Lebesgue: max sum_k |N_k| of vtkQuadraticPyramid's weights, 61^3 grid over "
              f"pcoords [{lo},{hi}]^3: {best!r} at (r,s,t) = {where}")
    for name in ("pyramid13.msh", "pyramid13.vtu", "pyramid13_vtk_samples.json"):
        print(f"{name}: {os.path.getsize(os.path.join(out, name))} bytes")


if __name__ == "__main__":
    main()
