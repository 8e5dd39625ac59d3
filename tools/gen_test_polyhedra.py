#!/usr/bin/env python3
"""Write the polyhedron (VTK_POLYHEDRON, type 42) reader-test files into tests/data/polyhedra/.

The mesh "mixed" (the same in every file): the box [0,2] x [0,1] x [0,1] cut by the planes
x in {0, 0.7, 1.3, 2}, y in {0, 0.5, 1}, z in {0, 0.6, 1} into a 3 x 2 x 2 grid of cuboids
(i, j, k), cell index = i + 3 (j + 2 k).  Checkerboard: (i + j + k) even -> VTK_HEXAHEDRON
(12, VTK's corner order), odd -> VTK_POLYHEDRON (42) with explicit faces.  Every face
neighbour of a polyhedron is a hexahedron, so a polyhedron's faces are of two kinds:

* faces shared with a hexahedron stay quads, on the same 4 nodes as the hexahedron's face
  (a conformity test);
* boundary faces (on the box surface) get, on each of their 4 edges that is NOT an edge of
  any hexahedron, the edge's midpoint as an extra vertex, in order around the face.  With
  this grid those edges are exactly the cuboid edges lying on an edge of the box (only one
  cell has them), so both faces at such an edge list its midpoint: the mesh stays
  conforming, no hexahedron sees a midpoint.  The i = 1 polyhedra get 1 midpoint (2 pentagon
  faces, 9 vertices), the i = 0, 2 ones 3 (3 hexagon faces at a box corner, 11 vertices).

All faces are planar (the midpoints lie on straight edges, so those vertices have a 180
degree angle), the cells are convex cuboids, and every face is listed with its vertices in
order around it, oriented outward (right-hand normal points out of the cell).  Points: the
36 grid nodes (x fastest, then y, then z), then the midpoints in the order the cells create
them.  Point array `u` = 2x - y + 0.5z + 1 (Float64, linear: any interpolation must
reproduce it), cell array `c` = cell index (Float64).

    mixed_vtk97.vtu         vtkXMLUnstructuredGridWriter of vtk 9.7.2, SetDataModeToAscii
                            (VTKFile version 2.3, Cells arrays connectivity, offsets, types,
                            face_connectivity, face_offsets, polyhedron_to_faces,
                            polyhedron_offsets; header_type UInt32)
    mixed_vtk97_binary.vtu  the same writer, SetDataModeToAppended, SetEncodeAppendedData(0)
                            (raw), zlib compressor (VTK's default), SetHeaderTypeToUInt64
    mixed_meshio.vtu        the OLD polyhedron layout of VTK 9.0 - 9.3, hand-written by this
                            script in ASCII (meshio 5.3.5 refuses to write polyhedra mixed with
                            other cells to VTU): VTKFile version="1.0" header_type="UInt64",
                            Int64 connectivity (a polyhedron lists its unique point ids,
                            ascending, as VTK stores them), offsets, `faces` (per polyhedron
                            nFaces, nPts, ids..., nPts, ids..., concatenated) and `faceoffsets`
                            (per cell the end offset into `faces`, -1 for other cells), UInt8
                            types.  Checked to read back in vtk 9.7.2 to the same cells and
                            faces.
    mixed_42.vtk            vtkUnstructuredGridWriter, SetFileVersion(42), ASCII
    mixed_51.vtk            vtkUnstructuredGridWriter, default version (5.1), ASCII
                            (in both legacy files a polyhedron's CELLS record is its face
                            stream nFaces, nPts, ids..., ...; in 4.2 each record starts with
                            its length, 5.1 has OFFSETS / CONNECTIVITY; the legacy ASCII writer
                            prints doubles with "%.11g", so e.g. u = 0.30000000000000004 is
                            stored as 0.3)
    polyhedra_expected.json counts, faces per polyhedron, vertices of each of its faces
                            (face_vertices_per_polyhedron), unique vertices per polyhedron, the
                            volume (exact cuboid volumes, as fractions; checked against the
                            divergence theorem over the listed faces and vtkCellSizeFilter) and
                            the number of boundary polygons (faces used by one cell only)

Every VTK file is read back with VTK 9.7.2 and compared (points, cell types, face streams,
arrays; legacy values against their "%.11g" rounding).  Output is deterministic (no time
stamps, zlib bundled in the vtk wheel).  For information only, the script also probes `u` at
5 seeded random points inside 5 different polyhedra of mixed_vtk97.vtu (vtkProbeFilter; VTK
interpolates polyhedra with mean value coordinates, exact for a linear u) and prints the worst
error.

Run from the repository root (vtk 9.7.2, numpy 2.4.6; no meshio needed):

    python3 tools/gen_test_polyhedra.py [--out tests/data/polyhedra]
"""

import argparse
import json
import os
import sys
from fractions import Fraction

import numpy as np
from vtkmodules.util.numpy_support import numpy_to_vtk, vtk_to_numpy
from vtkmodules.vtkCommonCore import (
    vtkIdList,
    vtkOutputWindow,
    vtkPoints,
    vtkStringOutputWindow,
    vtkVersion,
)
from vtkmodules.vtkCommonDataModel import (
    vtkPolyData,
    vtkStaticCellLocator,
    vtkUnstructuredGrid,
)
from vtkmodules.vtkFiltersCore import vtkProbeFilter
from vtkmodules.vtkFiltersVerdict import vtkCellSizeFilter
from vtkmodules.vtkIOLegacy import vtkUnstructuredGridReader, vtkUnstructuredGridWriter
from vtkmodules.vtkIOXML import vtkXMLUnstructuredGridReader, vtkXMLUnstructuredGridWriter

PLANES = (["0", "0.7", "1.3", "2"], ["0", "0.5", "1"], ["0", "0.6", "1"])
X, Y, Z = ([float(v) for v in axis] for axis in PLANES)
NI, NJ, NK = len(X) - 1, len(Y) - 1, len(Z) - 1
VTK_HEXAHEDRON, VTK_POLYHEDRON = 12, 42
# VTK's hexahedron corners (dx, dy, dz) and its outward faces (local corner numbers).
CORNERS = [(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0), (0, 0, 1), (1, 0, 1), (1, 1, 1), (0, 1, 1)]
HEX_FACES = [(0, 4, 7, 3), (1, 2, 6, 5), (0, 1, 5, 4), (3, 7, 6, 2), (0, 3, 2, 1), (4, 5, 6, 7)]
# The face's neighbour offset (di, dj, dk), in the order of HEX_FACES.
FACE_DIR = [(-1, 0, 0), (1, 0, 0), (0, -1, 0), (0, 1, 0), (0, 0, -1), (0, 0, 1)]
MAX_SIZE = 50 * 1024

LOG = vtkStringOutputWindow()
vtkOutputWindow.SetInstance(LOG)


def check_vtk_quiet(what):
    text = LOG.GetOutput()
    if text.strip():
        sys.exit(f"VTK reported while {what}:\n{text}")


def field(p):
    return 2.0 * p[:, 0] - p[:, 1] + 0.5 * p[:, 2] + 1.0


def is_hex(i, j, k):
    return (i + j + k) % 2 == 0


def node(a, b, c):
    return a + len(X) * (b + len(Y) * c)


def build():
    """The mesh as numpy points and a list of (type, ids) with ids = corners or face list."""
    pts = [(x, y, z) for z in Z for y in Y for x in X]
    cuboids = [(i, j, k) for k in range(NK) for j in range(NJ) for i in range(NI)]

    def corners(i, j, k):
        return [node(i + dx, j + dy, k + dz) for dx, dy, dz in CORNERS]

    hex_edges = set()
    for i, j, k in cuboids:
        if is_hex(i, j, k):
            c = corners(i, j, k)
            for f in HEX_FACES:
                for a, b in zip(f, f[1:] + f[:1]):
                    hex_edges.add(frozenset((c[a], c[b])))
    midpoint = {}
    cells = []
    for i, j, k in cuboids:
        c = corners(i, j, k)
        if is_hex(i, j, k):
            cells.append((VTK_HEXAHEDRON, c))
            continue
        faces = []
        for f, (di, dj, dk) in zip(HEX_FACES, FACE_DIR):
            quad = [c[a] for a in f]
            n = (i + di, j + dj, k + dk)
            inside = 0 <= n[0] < NI and 0 <= n[1] < NJ and 0 <= n[2] < NK
            if inside:
                assert is_hex(*n), "checkerboard: a polyhedron's neighbours are hexahedra"
                faces.append(quad)
                continue
            face = []
            for a, b in zip(quad, quad[1:] + quad[:1]):
                face.append(a)
                edge = frozenset((a, b))
                if edge not in hex_edges:
                    if edge not in midpoint:
                        midpoint[edge] = len(pts)
                        pts.append(tuple(0.5 * (np.array(pts[a]) + np.array(pts[b]))))
                    face.append(midpoint[edge])
            faces.append(face)
        cells.append((VTK_POLYHEDRON, faces))
    return np.array(pts, dtype=np.float64), cells


def cell_faces(kind, ids):
    return [[ids[a] for a in f] for f in HEX_FACES] if kind == VTK_HEXAHEDRON else ids


def face_stream(faces):
    s = [len(faces)]
    for f in faces:
        s += [len(f)] + list(f)
    return s


def check_geometry(pts, cells):
    """Planar, outward faces; returns the divergence-theorem volume of every cell."""
    vols = []
    for kind, ids in cells:
        faces = cell_faces(kind, ids)
        centre = pts[sorted({v for f in faces for v in f})].mean(axis=0)
        vol = 0.0
        for f in faces:
            p = pts[f]
            n = np.zeros(3)  # Newell normal (twice the area vector)
            for a, b in zip(p, np.roll(p, -1, axis=0)):
                n += np.cross(a, b)
            assert np.allclose((p - p[0]) @ n, 0.0, atol=1e-14), f"face {f} not planar"
            assert n @ (p.mean(axis=0) - centre) > 0.0, f"face {f} not outward"
            vol += (p[0] @ n) / 6.0
        vols.append(vol)
    return np.array(vols)


def make_grid(pts, cells):
    ug = vtkUnstructuredGrid()
    p = vtkPoints()
    p.SetData(numpy_to_vtk(pts, deep=1))
    ug.SetPoints(p)
    for kind, ids in cells:
        lst = vtkIdList()
        for v in (ids if kind == VTK_HEXAHEDRON else face_stream(ids)):
            lst.InsertNextId(v)
        ug.InsertNextCell(kind, lst)
    u = numpy_to_vtk(field(pts), deep=1)
    u.SetName("u")
    ug.GetPointData().AddArray(u)
    c = numpy_to_vtk(np.arange(len(cells), dtype=np.float64), deep=1)
    c.SetName("c")
    ug.GetCellData().AddArray(c)
    return ug


def ids_of(get, n):
    lst = vtkIdList()
    get(n, lst)
    return [lst.GetId(i) for i in range(lst.GetNumberOfIds())]


def g11(a):
    """What VTK's legacy ASCII writer keeps of a double: printf "%.11g"."""
    return np.vectorize(lambda v: float("%.11g" % v))(a)


def compare(path, ug, pts, cells, legacy=False):
    """The VTK grid ug (read from path) against the source mesh (legacy: "%.11g" values)."""
    want = g11 if legacy else (lambda a: a)
    assert ug.GetNumberOfPoints() == len(pts) and ug.GetNumberOfCells() == len(cells), path
    assert np.array_equal(vtk_to_numpy(ug.GetPoints().GetData()), want(pts)), path
    for n, (kind, ids) in enumerate(cells):
        assert ug.GetCellType(n) == kind, (path, n)
        if kind == VTK_HEXAHEDRON:
            assert ids_of(ug.GetCellPoints, n) == ids, (path, n)
        else:
            assert ids_of(ug.GetFaceStream, n) == face_stream(ids), (path, n)
            assert ids_of(ug.GetCellPoints, n) == sorted({v for f in ids for v in f}), (path, n)
    u = vtk_to_numpy(ug.GetPointData().GetArray("u"))
    c = vtk_to_numpy(ug.GetCellData().GetArray("c"))
    assert np.array_equal(u, want(field(pts))), path
    assert np.array_equal(c, np.arange(len(cells))), path


def read_back(path, legacy=False):
    r = vtkUnstructuredGridReader() if legacy else vtkXMLUnstructuredGridReader()
    r.SetFileName(path)
    r.Update()
    check_vtk_quiet(f"reading {path}")
    return r.GetOutput()


def write_xml(path, ug, appended):
    w = vtkXMLUnstructuredGridWriter()
    w.SetFileName(path)
    w.SetInputData(ug)
    if appended:
        w.SetDataModeToAppended()
        w.SetEncodeAppendedData(0)
        w.SetHeaderTypeToUInt64()
    else:
        w.SetDataModeToAscii()
    if not w.Write():
        sys.exit(f"vtkXMLUnstructuredGridWriter failed for {path}")
    check_vtk_quiet(f"writing {path}")


def write_legacy(path, ug, version):
    w = vtkUnstructuredGridWriter()
    w.SetFileName(path)
    w.SetInputData(ug)
    if version is not None:
        w.SetFileVersion(version)
    if not w.Write():
        sys.exit(f"vtkUnstructuredGridWriter failed for {path}")
    check_vtk_quiet(f"writing {path}")


def fmt(v):
    v = float(v) if isinstance(v, (float, np.floating)) else int(v)
    if isinstance(v, float) and v.is_integer():
        return str(int(v))
    return repr(v)


def data_array(lines, dtype, name, values, ncomp=1, indent=8, norm_range=False):
    values = list(values)
    rng = ""
    if values:
        if ncomp == 1:
            lo, hi = min(values), max(values)
        else:
            norms = np.linalg.norm(np.array(values, dtype=float).reshape(-1, ncomp), axis=1)
            lo, hi = norms.min(), norms.max()
        rng = f' RangeMin="{fmt(lo)}" RangeMax="{fmt(hi)}"'
    comp = f' NumberOfComponents="{ncomp}"' if ncomp > 1 else ""
    pad = " " * indent
    lines.append(f'{pad}<DataArray type="{dtype}" Name="{name}"{comp} format="ascii"{rng}>')
    for s in range(0, len(values), 6):
        lines.append(pad + "  " + " ".join(fmt(v) for v in values[s:s + 6]))
    if norm_range:  # the information key VTK attaches to Points (L2 norm range, "%.11g")
        lines.append(f'{pad}  <InformationKey name="L2_NORM_RANGE" location="vtkDataArray"'
                     ' length="2">')
        for n, v in enumerate((lo, hi)):
            lines += [f'{pad}    <Value index="{n}">', f"{pad}      {float('%.11g' % v):.11g}",
                      f"{pad}    </Value>"]
        lines.append(f"{pad}  </InformationKey>")
    lines.append(f"{pad}</DataArray>")


def write_old_layout(path, pts, cells):
    """VTK 9.0 - 9.3's polyhedron layout (`faces` / `faceoffsets`), ASCII, by hand."""
    conn, offsets, types, faces, faceoffsets = [], [], [], [], []
    for kind, ids in cells:
        if kind == VTK_HEXAHEDRON:
            conn += ids
            faceoffsets.append(-1)
        else:
            conn += sorted({v for f in ids for v in f})
            faces += face_stream(ids)
            faceoffsets.append(len(faces))
        offsets.append(len(conn))
        types.append(kind)
    lines = [
        '<?xml version="1.0"?>',
        '<VTKFile type="UnstructuredGrid" version="1.0" byte_order="LittleEndian"'
        ' header_type="UInt64">',
        "  <UnstructuredGrid>",
        f'    <Piece NumberOfPoints="{len(pts)}" NumberOfCells="{len(cells)}">',
        "      <PointData>",
    ]
    data_array(lines, "Float64", "u", field(pts))
    lines += ["      </PointData>", "      <CellData>"]
    data_array(lines, "Float64", "c", np.arange(len(cells), dtype=np.float64))
    lines += ["      </CellData>", "      <Points>"]
    data_array(lines, "Float64", "Points", pts.ravel(), ncomp=3, norm_range=True)
    lines += ["      </Points>", "      <Cells>"]
    data_array(lines, "Int64", "connectivity", conn)
    data_array(lines, "Int64", "offsets", offsets)
    data_array(lines, "UInt8", "types", types)
    data_array(lines, "Int64", "faces", faces)
    data_array(lines, "Int64", "faceoffsets", faceoffsets)
    lines += ["      </Cells>", "    </Piece>", "  </UnstructuredGrid>", "</VTKFile>", ""]
    with open(path, "w", newline="\n") as fh:
        fh.write("\n".join(lines))


def probe(path, cells, seed=20250611, count=5):
    """For information: VTK's u at random points inside polyhedra against the exact u."""
    ug = read_back(path)
    rng = np.random.default_rng(seed)
    poly = [n for n, (kind, _) in enumerate(cells) if kind == VTK_POLYHEDRON]
    q = []
    picked = rng.choice(poly, size=count, replace=False)
    for n in picked:
        i, j, k = n % NI, (n // NI) % NJ, n // (NI * NJ)
        lo = np.array([X[i], Y[j], Z[k]])
        hi = np.array([X[i + 1], Y[j + 1], Z[k + 1]])
        q.append(lo + (hi - lo) * rng.uniform(0.05, 0.95, size=3))
    q = np.array(q)
    loc = vtkStaticCellLocator()
    loc.SetDataSet(ug)
    loc.BuildLocator()
    found = [loc.FindCell(x) for x in q]
    assert found == [int(n) for n in picked], (found, picked)  # VTK finds the polyhedron
    pd = vtkPolyData()
    p = vtkPoints()
    p.SetData(numpy_to_vtk(q, deep=1))
    pd.SetPoints(p)
    f = vtkProbeFilter()
    f.SetInputData(pd)
    f.SetSourceData(ug)
    f.Update()
    check_vtk_quiet("probing")
    out = f.GetOutput().GetPointData()
    valid = vtk_to_numpy(out.GetArray(f.GetValidPointMaskArrayName()))
    got = vtk_to_numpy(out.GetArray("u"))
    err = np.abs(got - field(q))
    for n, x, v, g, e in zip(picked, q, valid, got, err):
        print(f"  probe cell {n} ({x[0]:.4f}, {x[1]:.4f}, {x[2]:.4f}) valid={v} "
              f"u_vtk={float(g)!r} u_exact={float(field(x[None])[0])!r} |err|={e:.3g}")
    print(f"  probe worst |error| in polyhedra: {err.max():.3g} (all valid: {bool(valid.all())})")


def main():
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", default="tests/data/polyhedra")
    out = parser.parse_args().out
    os.makedirs(out, exist_ok=True)
    print(f"vtk {vtkVersion.GetVTKVersion()}, numpy {np.__version__}")

    pts, cells = build()
    vols = check_geometry(pts, cells)
    fx, fy, fz = ([Fraction(v) for v in axis] for axis in PLANES)
    exact_q = [(fx[i + 1] - fx[i]) * (fy[j + 1] - fy[j]) * (fz[k + 1] - fz[k])
               for k in range(NK) for j in range(NJ) for i in range(NI)]
    exact = np.array([float(v) for v in exact_q])
    assert np.allclose(vols, exact, rtol=1e-13), (vols, exact)
    ug = make_grid(pts, cells)
    check_vtk_quiet("building the grid")
    size = vtkCellSizeFilter()
    size.SetInputData(ug)
    size.ComputeVertexCountOff()
    size.ComputeLengthOff()
    size.ComputeAreaOff()
    size.Update()
    check_vtk_quiet("computing cell volumes")
    vtk_vols = vtk_to_numpy(size.GetOutput().GetCellData().GetArray("Volume"))
    assert np.allclose(vtk_vols, exact, rtol=1e-12), (vtk_vols, exact)

    # Faces used by one cell only (a face's key: its vertex set).
    uses = {}
    for kind, ids in cells:
        for f in cell_faces(kind, ids):
            uses[frozenset(f)] = uses.get(frozenset(f), 0) + 1
    assert max(uses.values()) == 2
    boundary = sum(1 for n in uses.values() if n == 1)

    files = {
        "mixed_vtk97.vtu": lambda p: write_xml(p, ug, appended=False),
        "mixed_vtk97_binary.vtu": lambda p: write_xml(p, ug, appended=True),
        "mixed_meshio.vtu": lambda p: write_old_layout(p, pts, cells),
        "mixed_42.vtk": lambda p: write_legacy(p, ug, 42),
        "mixed_51.vtk": lambda p: write_legacy(p, ug, None),
    }
    for name, write in files.items():
        path = os.path.join(out, name)
        write(path)
        legacy = name.endswith(".vtk")
        back = read_back(path, legacy)
        compare(path, back, pts, cells, legacy)
        nbytes = os.path.getsize(path)
        assert nbytes < MAX_SIZE, (path, nbytes)
        with open(path, "rb") as fh:
            head = [ln for ln in fh.read(300).split(b"\n")
                    if ln.startswith(b"<VTKFile") or ln.startswith(b"# vtk")][0]
        print(f"{path}: {nbytes} B, {head.decode()}")
        if name == "mixed_meshio.vtu":
            nfaces = [ids_of(back.GetFaceStream, n)[0] for n, (k, _) in enumerate(cells)
                      if k == VTK_POLYHEDRON]
            print(f"  read back by vtk {vtkVersion.GetVTKVersion()} vtkXMLUnstructuredGridReader:"
                  f" {back.GetNumberOfCells()} cells (expected {len(cells)}), faces per"
                  f" polyhedron {nfaces}, face streams equal: yes")
            err = np.abs(vtk_to_numpy(back.GetPointData().GetArray("u")) - field(pts))
            print(f"  max |u - u_exact| at the points: {err.max():.3g}")

    poly = [ids for kind, ids in cells if kind == VTK_POLYHEDRON]
    expected = {
        "points": len(pts),
        "cells": len(cells),
        "hexahedra": sum(1 for kind, _ in cells if kind == VTK_HEXAHEDRON),
        "polyhedra": len(poly),
        "faces_per_polyhedron": [len(f) for f in poly],
        "face_vertices_per_polyhedron": [[len(face) for face in f] for f in poly],
        "vertices_per_polyhedron": [len({v for face in f for v in face}) for f in poly],
        "volume": float(sum(exact_q)),
        "boundary_faces_polygons": boundary,
    }
    path = os.path.join(out, "polyhedra_expected.json")
    with open(path, "w", newline="\n") as fh:
        fh.write("{\n" + ",\n".join(f"  {json.dumps(k)}: {json.dumps(v)}"
                                    for k, v in expected.items()) + "\n}\n")
    print(f"{path}: {json.dumps(expected)}")
    print(f"  volume: exact {float(sum(exact_q))!r}, divergence theorem {float(vols.sum())!r},"
          f" vtkCellSizeFilter {float(vtk_vols.sum())!r}")
    probe(os.path.join(out, "mixed_vtk97.vtu"), cells)


if __name__ == "__main__":
    main()
