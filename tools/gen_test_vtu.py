#!/usr/bin/env python3
"""Write the VTK XML UnstructuredGrid (.vtu) reader-test files in tests/data/vtu/.

Why: meshhaze reads `.vtu` files.  Its reader is tested against files from two
independent writers, meshio (pure Python, its own XML/base64 code) and VTK itself
(`vtkXMLUnstructuredGridWriter` from the PyPI `vtk` wheel), in every encoding they
offer: ASCII, inline base64 binary (plain and zlib), appended raw (plain, zlib, UInt64
header), appended base64 (plain and zlib), Float32 points, and a file that mixes cell
types.

The mesh (the same in every file) is tests/data/small_51_binary.vtk, read with meshio:
85 points (Float64), 303 tetrahedra (0-based, every 7th one inverted), point arrays
`lin` (Float64 scalar, 2x - 3y + 0.5z + 1) and `vec` (Float64 x3, = the point).  See
tests/data/README.md.

* vtk_ascii_float32_points.vtu stores the points as Float32 (numpy float64 -> float32,
  round to nearest, what a C cast does); `lin`/`vec` stay Float64.
* vtk_mixed_cells.vtu appends two cells after the 303 tets: a triangle (VTK type 5)
  on points 0 1 2 and a hexahedron (VTK type 12) on points 0..7 (degenerate geometry;
  the file tests that a reader counts / reports / skips non-tet cells).
* meshio_ascii.vtu is NOT bit-exact: meshio 5.3.5 prints floats with "{:.11e}"
  (12 significant digits).  It is checked against float("%.11e" % v) of the source
  values, exactly; against the source itself only to |error| <= 5e-12 * |v|.

Every file is read back with VTK's vtkXMLUnstructuredGridReader (points, connectivity,
offsets, cell types and arrays must be equal, dtype included) and decoded a second time
by the small stdlib+numpy decoder below, which also records the layout actually found
in the file (header_type, compressor, DataArray types, whether a base64 header is
encoded separately from its data).  expected.json holds the reference values and that
layout.

Output is deterministic: no time stamps; VTK uses the zlib bundled in the wheel, meshio
uses Python's zlib module (zlib 1.2.13 here), so compressed bytes are fixed for given
versions.

    pip install meshio==5.3.5 vtk==9.7.2     # numpy comes with them
    python3 tools/gen_test_vtu.py            # --out DIR, default tests/data/vtu
"""

import argparse
import base64
import contextlib
import io
import json
import os
import re
import sys
import zlib

import meshio
import numpy as np
from vtkmodules.util.numpy_support import numpy_to_vtk, vtk_to_numpy
from vtkmodules.vtkCommonCore import (
    VTK_TYPE_INT64,
    VTK_UNSIGNED_CHAR,
    vtkOutputWindow,
    vtkPoints,
    vtkStringOutputWindow,
    vtkVersion,
)
from vtkmodules.vtkCommonDataModel import vtkCellArray, vtkUnstructuredGrid
from vtkmodules.vtkIOXML import vtkXMLUnstructuredGridReader, vtkXMLUnstructuredGridWriter

HERE = os.path.dirname(os.path.abspath(__file__))
SOURCE = os.path.join(HERE, "..", "tests", "data", "small_51_binary.vtk")
VTK_TETRA, VTK_TRIANGLE, VTK_HEXAHEDRON = 10, 5, 12
EXTRA_CELLS = [(VTK_TRIANGLE, [0, 1, 2]), (VTK_HEXAHEDRON, list(range(8)))]
MAX_SIZE = 32 * 1024

# VTK messages go to a string window; any text there is a failure.
LOG = vtkStringOutputWindow()
vtkOutputWindow.SetInstance(LOG)


def check_vtk_quiet(what):
    text = LOG.GetOutput()
    if text:
        sys.exit(f"VTK printed something while {what}:\n{text}")


def source_mesh():
    """Return (points[85,3] f8, tets[303,4] i8, lin[85] f8, vec[85,3] f8), native order."""
    m = meshio.read(SOURCE)
    assert [c.type for c in m.cells] == ["tetra"], m.cells
    pts = np.ascontiguousarray(m.points, dtype=np.float64)
    tets = np.ascontiguousarray(m.cells[0].data, dtype=np.int64)
    lin = np.ascontiguousarray(m.point_data["lin"], dtype=np.float64)
    vec = np.ascontiguousarray(m.point_data["vec"], dtype=np.float64)
    assert list(m.point_data) == ["lin", "vec"], list(m.point_data)
    assert pts.shape == (85, 3) and tets.shape == (303, 4), (pts.shape, tets.shape)
    assert lin.shape == (85,) and vec.shape == (85, 3)
    assert not m.cell_data and not m.field_data, (m.cell_data, m.field_data)
    return pts, tets, lin, vec


# ---------------------------------------------------------------------------
# Writers
# ---------------------------------------------------------------------------

def write_meshio(path, src, **kw):
    pts, tets, lin, vec = src
    m = meshio.Mesh(pts.copy(), [("tetra", tets.copy())],
                    point_data={"lin": lin.copy(), "vec": vec.copy()})
    # meshio warns on stderr (via rich) for ASCII VTU; keep the console quiet.
    with contextlib.redirect_stderr(io.StringIO()):
        meshio.write(path, m, file_format="vtu", **kw)


def make_grid(src, float32_points=False, extra_cells=False):
    pts, tets, lin, vec = src
    ug = vtkUnstructuredGrid()
    p = vtkPoints()
    p.SetData(numpy_to_vtk(pts.astype(np.float32) if float32_points else pts, deep=1))
    assert p.GetDataType() == (10 if float32_points else 11)  # VTK_FLOAT / VTK_DOUBLE
    ug.SetPoints(p)
    conn = [tets.ravel()]
    sizes = [4] * len(tets)
    types = [VTK_TETRA] * len(tets)
    if extra_cells:
        for t, ids in EXTRA_CELLS:
            conn.append(np.array(ids, dtype=np.int64))
            sizes.append(len(ids))
            types.append(t)
    conn = np.concatenate(conn).astype(np.int64)
    offsets = np.concatenate([[0], np.cumsum(sizes)]).astype(np.int64)
    cells = vtkCellArray()
    cells.SetData(numpy_to_vtk(offsets, deep=1, array_type=VTK_TYPE_INT64),
                  numpy_to_vtk(conn, deep=1, array_type=VTK_TYPE_INT64))
    ug.SetCells(numpy_to_vtk(np.array(types, dtype=np.uint8), deep=1,
                             array_type=VTK_UNSIGNED_CHAR), cells)
    for name, arr in (("lin", lin), ("vec", vec)):
        a = numpy_to_vtk(arr, deep=1)
        a.SetName(name)
        ug.GetPointData().AddArray(a)
    return ug


def write_vtk(path, src, mode, compressor, encode=None, header=None,
              float32_points=False, extra_cells=False):
    """mode: ascii|binary|appended; compressor: 'default' (leave VTK's zlib) or None;
    encode: EncodeAppendedData (None = VTK default); header: 64 or None (= default)."""
    w = vtkXMLUnstructuredGridWriter()
    w.SetFileName(path)
    w.SetInputData(make_grid(src, float32_points, extra_cells))
    {"ascii": w.SetDataModeToAscii, "binary": w.SetDataModeToBinary,
     "appended": w.SetDataModeToAppended}[mode]()
    if compressor is None:
        w.SetCompressorTypeToNone()
    if encode is not None:
        w.SetEncodeAppendedData(encode)
    if header == 64:
        w.SetHeaderTypeToUInt64()
    if w.Write() != 1:
        sys.exit(f"vtkXMLUnstructuredGridWriter failed for {path}")


# name, writer, kwargs, note
FILES = [
    ("meshio_ascii.vtu", "meshio", dict(binary=False),
     "meshio.write(path, m, binary=False)"),
    ("meshio_binary_zlib.vtu", "meshio", dict(binary=True),
     "meshio.write(path, m, binary=True) (default compression='zlib')"),
    ("meshio_binary_raw.vtu", "meshio", dict(binary=True, compression=None),
     "meshio.write(path, m, binary=True, compression=None)"),
    ("vtk_defaults.vtu", "vtk", dict(mode="appended", compressor="default"),
     "vtkXMLUnstructuredGridWriter with all defaults (appended, base64, zlib)"),
    ("vtk_appended_raw_zlib.vtu", "vtk",
     dict(mode="appended", compressor="default", encode=False),
     "defaults + SetEncodeAppendedData(False) (VTK's default encoding is base64)"),
    ("vtk_appended_raw_uint64.vtu", "vtk",
     dict(mode="appended", compressor=None, encode=False, header=64),
     "SetDataModeToAppended, SetEncodeAppendedData(False), SetCompressorTypeToNone, "
     "SetHeaderTypeToUInt64"),
    ("vtk_appended_base64.vtu", "vtk",
     dict(mode="appended", compressor=None, encode=True),
     "SetDataModeToAppended, SetEncodeAppendedData(True), SetCompressorTypeToNone"),
    ("vtk_binary_inline.vtu", "vtk", dict(mode="binary", compressor=None),
     "SetDataModeToBinary, SetCompressorTypeToNone"),
    ("vtk_ascii_float32_points.vtu", "vtk", dict(mode="ascii", compressor="default",
                                                 float32_points=True),
     "SetDataModeToAscii (compressor left at VTK's default), points as vtkFloatArray"),
    ("vtk_mixed_cells.vtu", "vtk",
     dict(mode="appended", compressor=None, encode=False, extra_cells=True),
     "SetDataModeToAppended, SetEncodeAppendedData(False), SetCompressorTypeToNone; "
     "303 tets + triangle(0 1 2) + hexahedron(0..7)"),
]


# ---------------------------------------------------------------------------
# Independent .vtu decoder (stdlib + numpy): documents the exact layout.
# ---------------------------------------------------------------------------

VTK_TYPES = {"Float64": "f8", "Float32": "f4", "Int64": "i8", "Int32": "i4",
             "UInt8": "u1", "Int8": "i1", "UInt32": "u4", "UInt64": "u8"}


def _attrs(tag):
    return dict(re.findall(r'(\w+)="([^"]*)"', tag))


def _b64len(nbytes):
    return 4 * ((nbytes + 2) // 3)


def _decode(get, hdt, compressed, b64):
    """get(start, n) -> n bytes (raw) or n chars (base64) from the start of the array.

    Returns (payload, layout dict).  For base64 it finds out whether the header was
    base64-encoded on its own (then its base64 text ends in '=' padding: 4- and 8-byte
    headers, and compressed headers of (3 + nblocks) words with nblocks = 1) or as one
    stream together with the data."""
    hs = hdt.itemsize
    lay = {}
    if not compressed:
        hwords = 1
    else:
        # nblocks is in the first word; the first 3 words (12 or 24 bytes, a multiple
        # of 3) decode the same whether or not the header is encoded separately.
        first = base64.b64decode(get(0, _b64len(3 * hs))) if b64 else get(0, hs)
        hwords = 3 + int(np.frombuffer(first[:hs], hdt)[0])
    hbytes = hwords * hs
    if b64:
        htext = get(0, _b64len(hbytes))
        sep = htext.endswith(b"=")
        lay["header_b64"] = "separate" if sep else "one stream with data"
        lay["header_b64_text"] = htext.decode("ascii")
        lay["first_8_b64_chars"] = htext[:8].decode("ascii")
        if sep:
            head = base64.b64decode(htext)
            payload_at = _b64len(hbytes)
        else:
            head = None  # decoded together with the payload below
    else:
        head = get(0, hbytes)
        payload_at = hbytes

    def payload(nbytes):
        if not b64:
            return get(payload_at, nbytes)
        if sep:
            return base64.b64decode(get(payload_at, _b64len(nbytes)))[:nbytes]
        return base64.b64decode(get(0, _b64len(hbytes + nbytes)))[hbytes:hbytes + nbytes]

    if head is None:
        # joined stream: the header's bytes are the first bytes of the whole stream
        head = base64.b64decode(get(0, _b64len(hbytes) + 4))[:hbytes]
    h = [int(v) for v in np.frombuffer(head[:hbytes], hdt)]
    lay["header"] = h
    if not compressed:
        data = payload(h[0])
        assert len(data) == h[0], (len(data), h[0])
        return data, lay
    # compressed: header [nblocks, blocksize, lastblocksize, csize_1..n]
    nb, bs, last, csz = h[0], h[1], h[2], h[3:]
    blob = payload(sum(csz))
    out, off = [], 0
    for b, c in enumerate(csz):
        part = zlib.decompress(blob[off:off + c])
        assert len(part) == (last if (b == nb - 1 and last) else bs), (len(part), bs, last)
        out.append(part)
        off += c
    return b"".join(out), lay


def decode_vtu(path):
    """Return ({name: array}, info) decoded without VTK."""
    raw = open(path, "rb").read()
    app_at = raw.find(b"<AppendedData")
    xml = raw[:app_at if app_at >= 0 else len(raw)].decode("ascii")
    top = _attrs(re.search(r"<VTKFile[^>]*>", xml).group(0))
    piece = _attrs(re.search(r"<Piece[^>]*>", xml).group(0))
    hname = top.get("header_type", "UInt32")
    order = "<" if top.get("byte_order", "LittleEndian") == "LittleEndian" else ">"
    hdt = np.dtype(VTK_TYPES[hname]).newbyteorder(order)
    compressed = "compressor" in top
    if compressed:
        assert top["compressor"] == "vtkZLibDataCompressor", top["compressor"]
    appended = None
    if app_at >= 0:
        end = raw.index(b">", app_at)
        enc = _attrs(raw[app_at:end + 1].decode("ascii"))["encoding"]
        appended = (enc, raw.index(b"_", end) + 1)
    info = {
        "xml_declaration": raw.startswith(b"<?xml"),
        "VTKFile": top,
        "Piece": {k: v.strip() for k, v in piece.items()},
        "element_order": re.findall(r"<(Points|Cells|PointData|CellData|FieldData)\b", xml),
        "comments": re.findall(r"<!--(.*?)-->", xml),
        "information_keys": sorted(set(re.findall(r'<InformationKey name="(\w+)"', xml))),
        "appended_encoding": appended[0] if appended else None,
        "arrays": {},
    }
    arrays = {}
    for m in re.finditer(r"<DataArray([^>]*?)(/>|>(.*?)</DataArray>)", xml, re.S):
        a = _attrs(m.group(1))
        fmt, name = a["format"], a["Name"]
        # VTK puts <InformationKey> children (L2_NORM_RANGE of 3-component arrays)
        # after the data text: the data is the text before the first child element.
        body = (m.group(3) or "").split("<", 1)[0]
        dt = np.dtype(VTK_TYPES[a["type"]]).newbyteorder(order)
        ncomp = int(a.get("NumberOfComponents", "1"))
        lay = {"type": a["type"], "format": fmt, "components": ncomp}
        if fmt == "ascii":
            toks = body.split()
            if dt.kind == "f":
                vals = np.array([float(t) for t in toks], dtype=dt.newbyteorder("="))
            else:
                vals = np.array([int(t) for t in toks], dtype=dt.newbyteorder("="))
        elif fmt == "binary":
            text = re.sub(rb"\s+", b"", body.encode("ascii"))
            data, more = _decode(lambda s, n: text[s:s + n], hdt, compressed, True)
            lay.update(more)
            vals = np.frombuffer(data, dt)
        else:
            enc, start = appended
            base = start + int(a["offset"])
            data, more = _decode(lambda s, n: raw[base + s:base + s + n], hdt,
                                 compressed, enc == "base64")
            lay.update(more, offset=int(a["offset"]))
            vals = np.frombuffer(data, dt)
        arr = vals.astype(dt.newbyteorder("="))
        arrays[name] = arr.reshape(-1, ncomp) if ncomp > 1 else arr
        lay["count"] = int(arr.size)
        info["arrays"][name] = lay
    return arrays, info


# ---------------------------------------------------------------------------
# Checks
# ---------------------------------------------------------------------------

def reference(src, name):
    """What the file must hold: (points, conn, offsets_without_0, types, lin, vec)."""
    pts, tets, lin, vec = src
    conn = [tets.ravel()]
    sizes = [4] * len(tets)
    types = [VTK_TETRA] * len(tets)
    if name == "vtk_mixed_cells.vtu":
        for t, ids in EXTRA_CELLS:
            conn.append(np.array(ids, dtype=np.int64))
            sizes.append(len(ids))
            types.append(t)
    conn = np.concatenate(conn).astype(np.int64)
    offsets = np.cumsum(sizes).astype(np.int64)
    types = np.array(types, dtype=np.uint8)
    if name == "meshio_ascii.vtu":
        r = np.vectorize(lambda v: float("%.11e" % v))
        pts, lin, vec = r(pts), r(lin), r(vec)
    if name == "vtk_ascii_float32_points.vtu":
        pts = pts.astype(np.float32)
    return pts, conn, offsets, types, lin, vec


def same(a, b):
    a, b = np.asarray(a), np.asarray(b)
    return a.dtype == b.dtype and a.shape == b.shape and np.array_equal(a, b)


def check_vtk_readback(path, ref):
    pts, conn, offsets, types, lin, vec = ref
    r = vtkXMLUnstructuredGridReader()
    r.SetFileName(path)
    r.Update()
    check_vtk_quiet(f"reading {path}")
    ug = r.GetOutput()
    assert ug.GetNumberOfPoints() == len(pts) and ug.GetNumberOfCells() == len(types), path
    assert same(vtk_to_numpy(ug.GetPoints().GetData()), pts), (path, "points")
    ca = ug.GetCells()
    assert same(vtk_to_numpy(ca.GetConnectivityArray()).astype(np.int64), conn), path
    assert same(vtk_to_numpy(ca.GetOffsetsArray()).astype(np.int64),
                np.concatenate([[0], offsets])), (path, "offsets")
    assert same(vtk_to_numpy(ug.GetCellTypes()), types), (path, "types")
    pd = ug.GetPointData()
    assert [pd.GetArrayName(i) for i in range(pd.GetNumberOfArrays())] == ["lin", "vec"], path
    assert same(vtk_to_numpy(pd.GetArray("lin")), lin), (path, "lin")
    assert same(vtk_to_numpy(pd.GetArray("vec")), vec), (path, "vec")
    assert ug.GetCellData().GetNumberOfArrays() == 0, path
    assert ug.GetFieldData().GetNumberOfArrays() == 0, path


def check_decoded(path, ref):
    pts, conn, offsets, types, lin, vec = ref
    arrays, info = decode_vtu(path)
    assert sorted(arrays) == sorted(["Points", "connectivity", "offsets", "types",
                                     "lin", "vec"]), sorted(arrays)
    for key, want, cast in (("Points", pts, None), ("lin", lin, None), ("vec", vec, None),
                            ("connectivity", conn, np.int64), ("offsets", offsets, np.int64),
                            ("types", types, np.uint8)):
        got = arrays[key] if cast is None else arrays[key].astype(cast)
        assert cast is None or np.array_equal(arrays[key], got), (path, key)  # no overflow
        assert same(got, want), (path, key)
    assert info["Piece"] == {"NumberOfPoints": str(len(pts)),
                             "NumberOfCells": str(len(types))}, info["Piece"]
    return info


def summary(info):
    top, arrs = info["VTKFile"], info["arrays"]
    a0 = arrs["Points"]
    fmt = a0["format"]
    enc = {"ascii": "ascii text", "binary": "base64",
           "appended": info["appended_encoding"]}[fmt]
    return {
        "version": top.get("version"),
        "header_type": top.get("header_type"),
        "header_type_used": top.get("header_type", "UInt32 (attribute absent)"),
        "compressor": top.get("compressor"),
        "byte_order": top.get("byte_order"),
        "data_mode": fmt,
        "encoding": enc,
        "xml_declaration": info["xml_declaration"],
        "element_order": info["element_order"],
        "xml_comments": info["comments"],
        "information_keys": info["information_keys"],
        "types": {k: arrs[k]["type"] for k in ("Points", "connectivity", "offsets", "types")},
        "arrays": arrs,
    }


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", default=os.path.join("tests", "data", "vtu"),
                    help="output directory (default: tests/data/vtu)")
    args = ap.parse_args()
    os.makedirs(args.out, exist_ok=True)
    src = source_mesh()
    pts, tets, lin, vec = src
    files = {}
    for name, writer, kw, note in FILES:
        path = os.path.join(args.out, name)
        if writer == "meshio":
            write_meshio(path, src, **kw)
        else:
            write_vtk(path, src, **kw)
            check_vtk_quiet(f"writing {name}")
        ref = reference(src, name)
        check_vtk_readback(path, ref)
        info = check_decoded(path, ref)
        entry = {"size": os.path.getsize(path), "writer": writer, "call": note}
        entry.update(summary(info))
        entry["exact"] = name != "meshio_ascii.vtu"
        if name == "meshio_ascii.vtu":
            err = max(float(np.max(np.abs(ref[0] - pts) / np.maximum(np.abs(pts), 1e-300))),
                      float(np.max(np.abs(ref[4] - lin) / np.maximum(np.abs(lin), 1e-300))))
            assert err <= 5e-12, err
            entry["float_text"] = "{:.11e} (12 significant digits)"
            entry["max_rel_error_vs_source"] = err
        if name == "vtk_ascii_float32_points.vtu":
            entry["points_are"] = "float32(points), round to nearest"
        if name == "vtk_mixed_cells.vtu":
            entry["extra_cells"] = [{"type": t, "points": ids} for t, ids in EXTRA_CELLS]
            entry["number_of_cells"] = len(tets) + len(EXTRA_CELLS)
            entry["cell_type_counts"] = {"10": len(tets), "5": 1, "12": 1}
        files[name] = entry

    expected = {
        "written_by": "tools/gen_test_vtu.py (meshio %s, vtk %s, numpy %s, zlib %s)" % (
            meshio.__version__, vtkVersion.GetVTKVersion(), np.__version__,
            zlib.ZLIB_RUNTIME_VERSION),
        "source": "tests/data/small_51_binary.vtk",
        "number_of_points": len(pts),
        "number_of_tets": len(tets),
        "points": pts.tolist(),
        "tets": tets.tolist(),
        "lin": lin.tolist(),
        "vec": vec.ravel().tolist(),
        "files": files,
    }
    path = os.path.join(args.out, "expected.json")
    with open(path, "w") as f:
        # one line per list of plain numbers (a point, a tet, lin, vec, a header)
        text = re.sub(r"\[[^\[\]{}\"]*\]", lambda m: json.dumps(json.loads(m.group(0))),
                      json.dumps(expected, indent=1))
        assert json.loads(text) == expected
        f.write(text + "\n")

    for name, e in files.items():
        t = e["types"]
        print(f"{e['size']:6d} B  {name}: {e['data_mode']}/{e['encoding']} "
              f"header_type={e['header_type']} compressor={e['compressor']} "
              f"Points={t['Points']} conn={t['connectivity']} offsets={t['offsets']} "
              f"types={t['types']}")
        b64 = {k: a.get("header_b64") for k, a in e["arrays"].items() if "header_b64" in a}
        if b64:
            print(f"          base64 header: {b64}")
    print(f"{os.path.getsize(path):6d} B  expected.json")
    big = [n for n, e in files.items() if e["size"] > MAX_SIZE]
    if big:
        sys.exit(f"files larger than {MAX_SIZE} B: {big}")


if __name__ == "__main__":
    main()
