#!/usr/bin/env python3
"""Write the compressed / parallel / time-series VTK XML test files in tests/data/vtu_more/.

Why: meshhaze reads `.vtu`, `.pvtu` and `.pvd` files.  tests/data/vtu/ covers the
uncompressed and zlib encodings; this script adds what VTK 9.7.2 (PyPI `vtk` wheel)
writes with its other compressors and its parallel writer:

* LZ4 and LZMA `.vtu` files (appended raw and inline base64, UInt64 header), an LZ4
  file with a UInt32 header and BlockSize 1024, and a zlib file with BlockSize 1024, so
  that arrays span several compressed blocks (and some end in a full block, which the
  header records as lastblocksize = 0);
* a 3-piece parallel set written by `vtkXMLPUnstructuredGridWriter` itself
  (parallel.pvtu + parallel_0..2.vtu, VTK's own naming).  Without MPI that writer cannot
  split a serial grid: fed the grid directly it writes the WHOLE grid into every piece
  file, and `vtkExtractUnstructuredGridPiece` upstream turns the points into Float32.
  So a small VTKPythonAlgorithmBase source answers the writer's piece requests with
  `vtkExtractCells` of the cell range [128 p, 128 p + 128): Float64 points kept, the
  points a piece uses in ascending whole-grid order, interface nodes duplicated in every
  piece that uses them (ghost level 0, no ghost arrays);
* `.pvd` collections, written by hand in ParaView's format (the wheel has no PVD writer
  or reader; vtkPVDReader is a ParaView class): series.pvd (3 timesteps), a copy with the
  DataSet entries out of time order, and one timestep with two parts.

The mesh: a jittered lattice of 4 x 4 x 4 cubes on [0,1]^3 (5^3 = 125 points, x fastest;
every coordinate not on the box boundary moved by a uniform offset in +-15 % of the
spacing 0.25, numpy default_rng(20240613)), each cube split into the 6 Kuhn tets
(384 tets, cubes x fastest, all positively oriented).  Point arrays `lin` = 2x - 3y +
0.5z + 1 (Float64) and `vec` = (x, y, z) (Float64 x3); cell array `cid` = cell index
(Float64).  series_k.vtu holds `lin` * (k + 1).

Every file is read back with VTK (vtkXMLUnstructuredGridReader, and
vtkXMLPUnstructuredGridReader for the .pvtu) and decoded a second time by the small
stdlib+numpy decoder below (zlib, Python's lzma, and a pure-Python LZ4 block decoder:
the wheel's LZ4 has no Python binding), which also records the block headers and the
first bytes of each array's first compressed block.  The .pvd files are parsed with
xml.etree and each file they name is read with VTK.  expected.json holds the reference
values and the layout.

Output is deterministic (no time stamps; the compressors are the ones bundled in the
wheel):

    pip install vtk==9.7.2                     # numpy comes with it
    python3 tools/gen_test_vtk_parallel.py     # --out DIR, default tests/data/vtu_more
"""

import argparse
import base64
import json
import lzma
import os
import re
import sys
import xml.etree.ElementTree as ET
import zlib

import numpy as np
from vtkmodules.util.numpy_support import numpy_to_vtk, vtk_to_numpy
from vtkmodules.util.vtkAlgorithm import VTKPythonAlgorithmBase
from vtkmodules.vtkCommonCore import (
    VTK_TYPE_INT64,
    VTK_UNSIGNED_CHAR,
    vtkOutputWindow,
    vtkPoints,
    vtkStringOutputWindow,
    vtkVersion,
)
from vtkmodules.vtkCommonDataModel import vtkCellArray, vtkUnstructuredGrid
from vtkmodules.vtkCommonExecutionModel import vtkAlgorithm, vtkStreamingDemandDrivenPipeline
from vtkmodules.vtkFiltersCore import vtkExtractCells
from vtkmodules.vtkIOParallelXML import vtkXMLPUnstructuredGridWriter
from vtkmodules.vtkIOXML import (
    vtkXMLPUnstructuredGridReader,
    vtkXMLUnstructuredGridReader,
    vtkXMLUnstructuredGridWriter,
)

VTK_TETRA = 10
N = 4                      # cubes per axis
H = 1.0 / N                # lattice spacing
JITTER = 0.15              # fraction of H
SEED = 20240613
NPIECES = 3
TIMESTEPS = [0.0, 0.5, 1.25]
MAX_SIZE = 100 * 1024

# VTK messages go to a string window; any text there is a failure.
LOG = vtkStringOutputWindow()
vtkOutputWindow.SetInstance(LOG)


def check_vtk_quiet(what):
    text = LOG.GetOutput()
    if text:
        sys.exit(f"VTK printed something while {what}:\n{text}")


# ---------------------------------------------------------------------------
# Mesh
# ---------------------------------------------------------------------------

def lattice_mesh():
    """Return (points[125,3] f8, tets[384,4] i8, lin[125] f8, vec[125,3] f8, cid[384] f8)."""
    g = np.arange(N + 1, dtype=np.float64) * H
    k, j, i = np.meshgrid(np.arange(N + 1), np.arange(N + 1), np.arange(N + 1),
                          indexing="ij")
    ijk = np.stack([i.ravel(), j.ravel(), k.ravel()], axis=1)      # x fastest
    pts = g[ijk]
    rng = np.random.default_rng(SEED)
    jit = rng.uniform(-JITTER * H, JITTER * H, size=pts.shape)
    interior = (ijk > 0) & (ijk < N)                                # per component
    pts = np.ascontiguousarray(pts + np.where(interior, jit, 0.0))

    def pid(a, b, c):
        return a + (N + 1) * (b + (N + 1) * c)

    # Kuhn split: the 6 monotone paths 000 -> 111 through the cube's corners; odd
    # permutations get their last two vertices swapped so that every tet is positive.
    perms = [(0, 1, 2), (0, 2, 1), (1, 0, 2), (1, 2, 0), (2, 0, 1), (2, 1, 0)]
    odd = {(0, 2, 1), (1, 0, 2), (2, 1, 0)}
    tets = []
    for c in range(N):
        for b in range(N):
            for a in range(N):
                for p in perms:
                    v = [0, 0, 0]
                    ids = [pid(a, b, c)]
                    for axis in p:
                        v[axis] += 1
                        ids.append(pid(a + v[0], b + v[1], c + v[2]))
                    if p in odd:
                        ids[2], ids[3] = ids[3], ids[2]
                    tets.append(ids)
    tets = np.array(tets, dtype=np.int64)
    e = pts[tets]
    vol6 = np.einsum("ij,ij->i", np.cross(e[:, 1] - e[:, 0], e[:, 2] - e[:, 0]),
                     e[:, 3] - e[:, 0])
    assert vol6.min() > 0, vol6.min()
    assert abs(vol6.sum() / 6 - 1.0) < 1e-12, vol6.sum() / 6
    x, y, z = pts[:, 0], pts[:, 1], pts[:, 2]
    lin = 2 * x - 3 * y + 0.5 * z + 1
    vec = pts.copy()
    cid = np.arange(len(tets), dtype=np.float64)
    return pts, tets, lin, vec, cid


def make_grid(pts, tets, lin, vec, cid):
    ug = vtkUnstructuredGrid()
    p = vtkPoints()
    p.SetData(numpy_to_vtk(pts, deep=1))
    assert p.GetDataType() == 11  # VTK_DOUBLE
    ug.SetPoints(p)
    offsets = np.arange(0, 4 * len(tets) + 1, 4, dtype=np.int64)
    cells = vtkCellArray()
    cells.SetData(numpy_to_vtk(offsets, deep=1, array_type=VTK_TYPE_INT64),
                  numpy_to_vtk(tets.ravel(), deep=1, array_type=VTK_TYPE_INT64))
    ug.SetCells(numpy_to_vtk(np.full(len(tets), VTK_TETRA, dtype=np.uint8), deep=1,
                             array_type=VTK_UNSIGNED_CHAR), cells)
    for name, arr in (("lin", lin), ("vec", vec)):
        a = numpy_to_vtk(arr, deep=1)
        a.SetName(name)
        ug.GetPointData().AddArray(a)
    a = numpy_to_vtk(cid, deep=1)
    a.SetName("cid")
    ug.GetCellData().AddArray(a)
    return ug


def split_pieces(src):
    """The NPIECES cell-range pieces, made with vtkExtractCells and checked against numpy.

    Returns a list of (grid, dict of reference arrays incl. point_map and cell_range)."""
    pts, tets, lin, vec, cid = src
    whole = make_grid(*src)
    per = len(tets) // NPIECES
    assert per * NPIECES == len(tets)
    out = []
    for p in range(NPIECES):
        lo, hi = p * per, (p + 1) * per
        e = vtkExtractCells()
        e.SetInputData(whole)
        e.AddCellRange(lo, hi - 1)          # inclusive range
        e.Update()
        check_vtk_quiet(f"extracting piece {p}")
        g = vtkUnstructuredGrid()
        g.DeepCopy(e.GetOutput())
        orig = vtk_to_numpy(g.GetCellData().GetArray("vtkOriginalCellIds"))
        assert np.array_equal(orig, np.arange(lo, hi)), p
        g.GetCellData().RemoveArray("vtkOriginalCellIds")
        # numpy reference: the points the piece's tets use, ascending whole-grid order
        pmap = np.unique(tets[lo:hi].ravel())
        ref = {
            "point_map": pmap,
            "cell_range": [lo, hi],
            "points": pts[pmap],
            "tets": np.searchsorted(pmap, tets[lo:hi]).astype(np.int64),
            "lin": lin[pmap],
            "vec": vec[pmap],
            "cid": cid[lo:hi],
        }
        check_grid(g, ref, f"vtkExtractCells piece {p}")
        out.append((g, ref))
    return out


class PieceSource(VTKPythonAlgorithmBase):
    """Serves piece UPDATE_PIECE_NUMBER of UPDATE_NUMBER_OF_PIECES to the parallel writer."""

    def __init__(self, grids):
        VTKPythonAlgorithmBase.__init__(self, nInputPorts=0, nOutputPorts=1,
                                        outputType="vtkUnstructuredGrid")
        self.grids = grids
        self.served = []

    def RequestInformation(self, request, inInfo, outInfo):
        outInfo.GetInformationObject(0).Set(vtkAlgorithm.CAN_HANDLE_PIECE_REQUEST(), 1)
        return 1

    def RequestData(self, request, inInfo, outInfo):
        info = outInfo.GetInformationObject(0)
        sddp = vtkStreamingDemandDrivenPipeline
        piece = info.Get(sddp.UPDATE_PIECE_NUMBER())
        assert info.Get(sddp.UPDATE_NUMBER_OF_PIECES()) == len(self.grids)
        vtkUnstructuredGrid.GetData(outInfo).ShallowCopy(self.grids[piece])
        self.served.append(piece)
        return 1


# ---------------------------------------------------------------------------
# Writers
# ---------------------------------------------------------------------------

def configure(w, mode, compressor, header, block):
    {"binary": w.SetDataModeToBinary, "appended": w.SetDataModeToAppended}[mode]()
    if mode == "appended":
        w.EncodeAppendedDataOff()
    {None: w.SetCompressorTypeToNone, "zlib": w.SetCompressorTypeToZLib,
     "lz4": w.SetCompressorTypeToLZ4, "lzma": w.SetCompressorTypeToLZMA}[compressor]()
    {32: w.SetHeaderTypeToUInt32, 64: w.SetHeaderTypeToUInt64}[header]()
    if block is not None:
        w.SetBlockSize(block)


def write_vtu(path, grid, mode, compressor, header, block=None):
    w = vtkXMLUnstructuredGridWriter()
    w.SetFileName(path)
    w.SetInputData(grid)
    configure(w, mode, compressor, header, block)
    if w.Write() != 1:
        sys.exit(f"vtkXMLUnstructuredGridWriter failed for {path}")
    check_vtk_quiet(f"writing {path}")


# name, kwargs of write_vtu, note
COMPRESSED = [
    ("lz4_appended.vtu", dict(mode="appended", compressor="lz4", header=64),
     "SetDataModeToAppended, EncodeAppendedDataOff, SetCompressorTypeToLZ4, "
     "SetHeaderTypeToUInt64"),
    ("lz4_binary.vtu", dict(mode="binary", compressor="lz4", header=64),
     "SetDataModeToBinary, SetCompressorTypeToLZ4, SetHeaderTypeToUInt64"),
    ("lzma_appended.vtu", dict(mode="appended", compressor="lzma", header=64),
     "SetDataModeToAppended, EncodeAppendedDataOff, SetCompressorTypeToLZMA, "
     "SetHeaderTypeToUInt64"),
    ("lzma_binary.vtu", dict(mode="binary", compressor="lzma", header=64),
     "SetDataModeToBinary, SetCompressorTypeToLZMA, SetHeaderTypeToUInt64"),
    ("lz4_uint32_blocks.vtu", dict(mode="appended", compressor="lz4", header=32, block=1024),
     "SetDataModeToAppended, EncodeAppendedDataOff, SetCompressorTypeToLZ4, "
     "SetHeaderTypeToUInt32, SetBlockSize(1024)"),
    ("zlib_blocks.vtu", dict(mode="appended", compressor="zlib", header=64, block=1024),
     "SetDataModeToAppended, EncodeAppendedDataOff, SetCompressorTypeToZLib, "
     "SetHeaderTypeToUInt64, SetBlockSize(1024)"),
]
# parallel pieces and series files: appended raw, uncompressed, UInt32 header
PLAIN = dict(mode="appended", compressor=None, header=32)
PLAIN_NOTE = ("SetDataModeToAppended, EncodeAppendedDataOff, SetCompressorTypeToNone, "
              "SetHeaderTypeToUInt32")


def write_parallel(out, pieces):
    src = PieceSource([g for g, _ in pieces])
    w = vtkXMLPUnstructuredGridWriter()
    w.SetFileName(os.path.join(out, "parallel.pvtu"))
    w.SetInputConnection(src.GetOutputPort())
    w.SetNumberOfPieces(NPIECES)
    w.SetStartPiece(0)
    w.SetEndPiece(NPIECES - 1)
    configure(w, PLAIN["mode"], PLAIN["compressor"], PLAIN["header"], None)
    if w.Write() != 1:
        sys.exit("vtkXMLPUnstructuredGridWriter failed")
    check_vtk_quiet("writing parallel.pvtu")
    assert src.served == list(range(NPIECES)), src.served


def fmt_time(t):
    return "%.17g" % t      # what C++ ostream << double gives for these values


def write_pvd(path, entries):
    """entries: [(timestep, part, file)], written in the given order, ParaView's layout."""
    lines = ['<?xml version="1.0"?>',
             '<VTKFile type="Collection" version="0.1" byte_order="LittleEndian">',
             "  <Collection>"]
    for t, part, f in entries:
        lines.append(f'    <DataSet timestep="{fmt_time(t)}" group="" part="{part}" '
                     f'file="{f}"/>')
    lines += ["  </Collection>", "</VTKFile>"]
    with open(path, "w", newline="\n") as fh:
        fh.write("\n".join(lines) + "\n")


# ---------------------------------------------------------------------------
# Independent .vtu decoder (stdlib + numpy): documents the exact layout.
# ---------------------------------------------------------------------------

VTK_TYPES = {"Float64": "f8", "Float32": "f4", "Int64": "i8", "Int32": "i4",
             "UInt8": "u1", "Int8": "i1", "UInt32": "u4", "UInt64": "u8"}
COMPRESSORS = {"vtkZLibDataCompressor": "zlib", "vtkLZ4DataCompressor": "lz4",
               "vtkLZMADataCompressor": "lzma"}


def lz4_block_decompress(src, size):
    """Decode one raw LZ4 block (no frame) of known decompressed size."""
    dst = bytearray()
    i, n = 0, len(src)
    while True:
        token = src[i]
        i += 1
        lit = token >> 4
        if lit == 15:
            while True:
                b = src[i]
                i += 1
                lit += b
                if b != 255:
                    break
        dst += src[i:i + lit]
        i += lit
        if i >= n:
            break
        off = src[i] | (src[i + 1] << 8)
        i += 2
        assert off > 0
        ml = token & 15
        if ml == 15:
            while True:
                b = src[i]
                i += 1
                ml += b
                if b != 255:
                    break
        ml += 4
        start = len(dst) - off
        assert start >= 0
        for k in range(ml):
            dst.append(dst[start + k])
    assert len(dst) == size, (len(dst), size)
    return bytes(dst)


def decompress(kind, blob, size):
    if kind == "zlib":
        return zlib.decompress(blob)
    if kind == "lzma":
        return lzma.decompress(blob)     # FORMAT_AUTO: xz or lzma-alone
    return lz4_block_decompress(blob, size)


def magic_kind(block):
    if block.startswith(b"\xfd7zXZ\x00"):
        return "xz"
    if block.startswith(b"\x5d\x00\x00"):
        return "lzma-alone"
    if block[:1] == b"\x78":
        return "zlib"
    return "other"


def _attrs(tag):
    return dict(re.findall(r'(\w+)="([^"]*)"', tag))


def _b64len(nbytes):
    return 4 * ((nbytes + 2) // 3)


def _decode(get, hdt, kind, b64):
    """get(start, n) -> n bytes (raw) or n chars (base64) from the start of the array.

    Compressed base64 data (VTK): the header [nblocks, blocksize, lastblocksize,
    csize_1..n] is base64-encoded on its own, then one stream of all blocks."""
    hs = hdt.itemsize
    lay = {}

    def raw(start_bytes_or_chars, nbytes):
        if not b64:
            return get(start_bytes_or_chars, nbytes)
        return base64.b64decode(get(start_bytes_or_chars, _b64len(nbytes)))[:nbytes]

    if kind is None:
        # one stream: [nbytes] + data
        n = int(np.frombuffer(raw(0, hs), hdt)[0])
        lay["header"] = [n]
        return raw(0, hs + n)[hs:], lay
    nb = int(np.frombuffer(raw(0, hs), hdt)[0])
    hbytes = (3 + nb) * hs
    h = [int(v) for v in np.frombuffer(raw(0, hbytes), hdt)]
    if b64:
        htext = get(0, _b64len(hbytes))
        lay["header_b64_text"] = htext.decode("ascii")
        data_at = _b64len(hbytes)
    else:
        data_at = hbytes
    lay["header"] = h
    bs, last, csz = h[1], h[2], h[3:]
    assert h[0] == len(csz)
    blob = raw(data_at, sum(csz))
    out, off = [], 0
    for b, c in enumerate(csz):
        want = last if (b == nb - 1 and last) else bs
        block = blob[off:off + c]
        if b == 0:
            lay["first_block_magic"] = block[:6].hex(" ")
            lay["first_block_kind"] = magic_kind(block)
        part = decompress(kind, block, want)
        assert len(part) == want, (len(part), want)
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
    hdt = np.dtype(VTK_TYPES[top.get("header_type", "UInt32")])
    assert top.get("byte_order") == "LittleEndian"
    kind = COMPRESSORS[top["compressor"]] if "compressor" in top else None
    appended = None
    if app_at >= 0:
        end = raw.index(b">", app_at)
        enc = _attrs(raw[app_at:end + 1].decode("ascii"))["encoding"]
        assert enc == "raw", enc
        appended = raw.index(b"_", end) + 1
    info = {
        "xml_declaration": raw.startswith(b"<?xml"),
        "VTKFile": top,
        "VTKFile_line": re.search(r"<VTKFile[^>]*>", xml).group(0),
        "Piece": {k: v.strip() for k, v in piece.items()},
        "element_order": re.findall(r"<(Points|Cells|PointData|CellData|FieldData)\b", xml),
        "appended_encoding": "raw" if appended else None,
        "arrays": {},
    }
    arrays = {}
    for m in re.finditer(r"<DataArray([^>]*?)(/>|>(.*?)</DataArray>)", xml, re.S):
        a = _attrs(m.group(1))
        fmt, name = a["format"], a["Name"]
        body = (m.group(3) or "").split("<", 1)[0]     # InformationKey children follow
        dt = np.dtype(VTK_TYPES[a["type"]])
        ncomp = int(a.get("NumberOfComponents", "1"))
        lay = {"type": a["type"], "format": fmt, "components": ncomp}
        if fmt == "binary":
            text = re.sub(rb"\s+", b"", body.encode("ascii"))
            data, more = _decode(lambda s, n: text[s:s + n], hdt, kind, True)
        else:
            assert fmt == "appended", fmt
            base = appended + int(a["offset"])
            data, more = _decode(lambda s, n: raw[base + s:base + s + n], hdt, kind, False)
            lay["offset"] = int(a["offset"])
        lay.update(more)
        arr = np.frombuffer(data, dt).copy()
        arrays[name] = arr.reshape(-1, ncomp) if ncomp > 1 else arr
        lay["count"] = int(arr.size)
        info["arrays"][name] = lay
    return arrays, info


# ---------------------------------------------------------------------------
# Checks
# ---------------------------------------------------------------------------

def same(a, b):
    a, b = np.asarray(a), np.asarray(b)
    return a.dtype == b.dtype and a.shape == b.shape and np.array_equal(a, b)


def check_grid(ug, ref, what):
    """ug (a vtkUnstructuredGrid) must hold exactly ref's points/tets/lin/vec/cid."""
    pts, tets = ref["points"], ref["tets"]
    assert ug.GetNumberOfPoints() == len(pts) and ug.GetNumberOfCells() == len(tets), what
    assert same(vtk_to_numpy(ug.GetPoints().GetData()), pts), (what, "points")
    ca = ug.GetCells()
    assert same(vtk_to_numpy(ca.GetConnectivityArray()).astype(np.int64),
                tets.ravel()), (what, "connectivity")
    assert same(vtk_to_numpy(ca.GetOffsetsArray()).astype(np.int64),
                np.arange(0, 4 * len(tets) + 1, 4)), (what, "offsets")
    assert same(vtk_to_numpy(ug.GetCellTypes()),
                np.full(len(tets), VTK_TETRA, np.uint8)), (what, "types")
    pd, cd = ug.GetPointData(), ug.GetCellData()
    assert [pd.GetArrayName(i) for i in range(pd.GetNumberOfArrays())] == ["lin", "vec"], what
    assert [cd.GetArrayName(i) for i in range(cd.GetNumberOfArrays())] == ["cid"], what
    for key, data in (("lin", pd), ("vec", pd), ("cid", cd)):
        assert same(vtk_to_numpy(data.GetArray(key)), ref[key]), (what, key)
    assert ug.GetFieldData().GetNumberOfArrays() == 0, what


def read_vtu(path):
    r = vtkXMLUnstructuredGridReader()
    r.SetFileName(path)
    r.Update()
    check_vtk_quiet(f"reading {path}")
    return r.GetOutput()


def check_file(path, ref):
    """VTK read-back and independent decode; returns the layout summary."""
    check_grid(read_vtu(path), ref, path)
    arrays, info = decode_vtu(path)
    want = {"Points": ref["points"], "connectivity": ref["tets"].ravel(),
            "offsets": np.arange(4, 4 * len(ref["tets"]) + 1, 4, dtype=np.int64),
            "types": np.full(len(ref["tets"]), VTK_TETRA, np.uint8),
            "lin": ref["lin"], "vec": ref["vec"], "cid": ref["cid"]}
    assert sorted(arrays) == sorted(want), (path, sorted(arrays))
    for k, v in want.items():
        assert same(arrays[k], v), (path, k)
    assert info["Piece"] == {"NumberOfPoints": str(len(ref["points"])),
                             "NumberOfCells": str(len(ref["tets"]))}, info["Piece"]
    return {
        "size": os.path.getsize(path),
        "VTKFile": info["VTKFile"],
        "VTKFile_line": info["VTKFile_line"],
        "xml_declaration": info["xml_declaration"],
        "element_order": info["element_order"],
        "data_mode": info["arrays"]["Points"]["format"],
        "appended_encoding": info["appended_encoding"],
        "arrays": info["arrays"],
    }


def parse_pvtu(path):
    root = ET.parse(path).getroot()
    pug = root.find("PUnstructuredGrid")

    def arrs(tag):
        return [dict(a.attrib) for a in pug.find(tag)]

    return {
        "VTKFile": dict(root.attrib),
        "GhostLevel": pug.get("GhostLevel"),
        "PPointData": arrs("PPointData"),
        "PCellData": arrs("PCellData"),
        "PPoints": arrs("PPoints"),
        "Piece_sources": [p.get("Source") for p in pug.findall("Piece")],
    }


def parse_pvd(path):
    root = ET.parse(path).getroot()
    assert root.get("type") == "Collection", root.attrib
    return [dict(d.attrib) for d in root.find("Collection").findall("DataSet")]


def tolist(v):
    return v.ravel().tolist() if isinstance(v, np.ndarray) else v


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", default=os.path.join("tests", "data", "vtu_more"),
                    help="output directory (default: tests/data/vtu_more)")
    args = ap.parse_args()
    out = args.out
    os.makedirs(out, exist_ok=True)
    src = lattice_mesh()
    pts, tets, lin, vec, cid = src
    whole_ref = {"points": pts, "tets": tets, "lin": lin, "vec": vec, "cid": cid}
    grid = make_grid(*src)
    check_grid(grid, whole_ref, "in-memory grid")
    files = {}

    # 1. compressed files
    for name, kw, note in COMPRESSED:
        path = os.path.join(out, name)
        write_vtu(path, grid, **kw)
        files[name] = dict(call=note, **check_file(path, whole_ref))

    # 2. parallel set
    pieces = split_pieces(src)
    write_parallel(out, pieces)
    pvtu = parse_pvtu(os.path.join(out, "parallel.pvtu"))
    assert pvtu["Piece_sources"] == [f"parallel_{p}.vtu" for p in range(NPIECES)], pvtu
    piece_info = []
    for p, (g, ref) in enumerate(pieces):
        name = pvtu["Piece_sources"][p]
        entry = dict(call="vtkXMLPUnstructuredGridWriter piece (" + PLAIN_NOTE + ")",
                     **check_file(os.path.join(out, name), ref))
        files[name] = entry
        piece_info.append({
            "file": name,
            "cell_range": ref["cell_range"],
            "number_of_points": len(ref["points"]),
            "number_of_tets": len(ref["tets"]),
            "point_map": ref["point_map"].tolist(),
            "points": ref["points"].tolist(),
            "tets": ref["tets"].tolist(),
            "lin": ref["lin"].tolist(),
            "vec": ref["vec"].ravel().tolist(),
            "cid": ref["cid"].tolist(),
        })
    # the P reader appends the pieces without welding
    r = vtkXMLPUnstructuredGridReader()
    r.SetFileName(os.path.join(out, "parallel.pvtu"))
    r.Update()
    check_vtk_quiet("reading parallel.pvtu")
    shift = np.cumsum([0] + [len(ref["points"]) for _, ref in pieces])
    cat = {k: np.concatenate([ref[k] for _, ref in pieces]) for k in
           ("points", "lin", "vec", "cid")}
    cat["tets"] = np.concatenate([ref["tets"] + shift[p] for p, (_, ref) in
                                  enumerate(pieces)])
    check_grid(r.GetOutput(), cat, "parallel.pvtu (vtkXMLPUnstructuredGridReader)")
    # weld by exact coordinates
    allp = np.concatenate([ref["points"] for _, ref in pieces])
    welded = np.unique(allp, axis=0)
    assert len(welded) == len(pts)
    assert same(welded, np.unique(pts, axis=0))
    allmap = np.concatenate([ref["point_map"] for _, ref in pieces])
    assert same(allp, pts[allmap])
    counts = np.bincount(allmap, minlength=len(pts))
    with open(os.path.join(out, "parallel.pvtu")) as fh:
        pvtu_text = fh.read()

    # 3. time series
    scaled = []
    for k in range(len(TIMESTEPS)):
        name = f"series_{k}.vtu"
        ref = dict(whole_ref, lin=lin * (k + 1))
        write_vtu(os.path.join(out, name), make_grid(pts, tets, ref["lin"], vec, cid),
                  **PLAIN)
        files[name] = dict(call=PLAIN_NOTE + f"; lin * {k + 1}",
                           **check_file(os.path.join(out, name), ref))
        scaled.append(ref)
    pvds = {
        "series.pvd": [(TIMESTEPS[k], 0, f"series_{k}.vtu") for k in range(3)],
        "series_unordered.pvd": [(TIMESTEPS[k], 0, f"series_{k}.vtu") for k in (2, 0, 1)],
        "multipart.pvd": [(0.0, 0, "parallel_0.vtu"), (0.0, 1, "parallel_1.vtu")],
    }
    pvd_info = {}
    for name, entries in pvds.items():
        path = os.path.join(out, name)
        write_pvd(path, entries)
        parsed = parse_pvd(path)
        assert [(float(d["timestep"]), int(d["part"]), d["file"]) for d in parsed] == \
            [(float(t), p, f) for t, p, f in entries], parsed
        rows = []
        for d in parsed:
            f = d["file"]
            if f.startswith("series_"):
                k = int(f[len("series_"):-4])
                check_grid(read_vtu(os.path.join(out, f)), scaled[k], f"{name}: {f}")
                scale = k + 1
            else:
                p = int(f[len("parallel_"):-4])
                check_grid(read_vtu(os.path.join(out, f)), pieces[p][1], f"{name}: {f}")
                scale = 1
            rows.append({"timestep": float(d["timestep"]), "timestep_text": d["timestep"],
                         "group": d["group"], "part": int(d["part"]), "file": f,
                         "lin_scale": scale})
        pvd_info[name] = {"size": os.path.getsize(path), "datasets_in_file_order": rows}
    with open(os.path.join(out, "series.pvd")) as fh:
        pvd_text = fh.read()

    expected = {
        "written_by": "tools/gen_test_vtk_parallel.py (vtk %s, numpy %s)" % (
            vtkVersion.GetVTKVersion(), np.__version__),
        "mesh": ("jittered %d^3-cube lattice on the unit cube 0..1, spacing %g, interior coordinates "
                 "+-%g*spacing, numpy default_rng(%d); 6 Kuhn tets per cube, cubes x "
                 "fastest, all positive" % (N, H, JITTER, SEED)),
        "number_of_points": len(pts),
        "number_of_tets": len(tets),
        "points": pts.tolist(),
        "tets": tets.tolist(),
        "lin": lin.tolist(),
        "vec": vec.ravel().tolist(),
        "cid": cid.tolist(),
        "files": files,
        "parallel": {
            "pvtu": "parallel.pvtu",
            "writer": ("vtkXMLPUnstructuredGridWriter, SetNumberOfPieces(3), "
                       "SetStartPiece(0), SetEndPiece(2), " + PLAIN_NOTE + "; pieces "
                       "served by a VTKPythonAlgorithmBase source from vtkExtractCells "
                       "(cell ranges, vtkOriginalCellIds removed)"),
            "pvtu_layout": pvtu,
            "pieces": piece_info,
            "sum_of_piece_points": int(len(allp)),
            "distinct_points_after_welding_by_exact_coordinates": int(len(welded)),
            "whole_grid_points": len(pts),
            "points_in_more_than_one_piece": int((counts > 1).sum()),
            "vtkXMLPUnstructuredGridReader_output": {
                "number_of_points": int(len(allp)),
                "number_of_cells": len(tets),
                "note": "pieces appended in order, NOT welded",
            },
        },
        "pvd": pvd_info,
        "timesteps": TIMESTEPS,
        "lin_scale_per_series_file": {f"series_{k}.vtu": k + 1 for k in range(3)},
    }
    path = os.path.join(out, "expected.json")
    with open(path, "w") as f:
        text = re.sub(r"\[[^\[\]{}\"]*\]", lambda m: json.dumps(json.loads(m.group(0))),
                      json.dumps(expected, indent=1))
        assert json.loads(text) == expected
        f.write(text + "\n")

    for name in sorted(os.listdir(out)):
        size = os.path.getsize(os.path.join(out, name))
        e = files.get(name)
        extra = ""
        if e is not None:
            top = e["VTKFile"]
            extra = (f"{e['data_mode']} header_type={top.get('header_type')} "
                     f"compressor={top.get('compressor')}")
            hdr = {k: a["header"][:3] for k, a in e["arrays"].items()}
            if top.get("compressor"):
                extra += f" [nblocks, blocksize, last]={hdr}"
        print(f"{size:6d} B  {name}  {extra}")
    print(f"pieces: {[len(r['points']) for _, r in pieces]} points, "
          f"{len(allp)} in all, {len(welded)} after welding")
    print("--- parallel.pvtu\n" + pvtu_text + "--- series.pvd\n" + pvd_text, end="")
    big = [n for n in os.listdir(out) if os.path.getsize(os.path.join(out, n)) > MAX_SIZE]
    if big:
        sys.exit(f"files larger than {MAX_SIZE} B: {big}")


if __name__ == "__main__":
    main()
