#!/usr/bin/env python3
"""Write the small image-data (regular grid) reader-test files in tests/data/grids/.

Why: meshhaze reads VTK XML ImageData (`.vti`) and legacy `DATASET STRUCTURED_POINTS`
files.  Its readers are tested here against files written by VTK itself (the PyPI
`vtk` package), an independent writer, in every encoding VTK offers: ASCII, inline
base64 binary (plain and zlib), appended raw and appended base64, a UInt64 header,
big-endian, a non-zero extent start, and the legacy ASCII/BINARY writer.

The field (the same in every file):

* 5 x 4 x 3 points (x fastest), origin (-1.0, 0.5, 2.0), spacing (0.5, 0.25, 1.0).
* point array `lin`  (Float64)           = 1.5*x - 2.0*y + 0.25*z + 3.0
* point array `vec`  (Float32, 3 comps)  = (x, y, z)
* cell  array `cid`  (Float64)           = cell index 0..23 (cells x fastest)
  `lin` is the active point scalars, `vec` the active point vectors, `cid` the active
  cell scalars (so the legacy files use SCALARS / VECTORS / CELL_DATA SCALARS).
* extent_offset.vti holds the *same* values (byte-identical arrays) on extent
  (2..6, 0..3, 1..3) with the same Origin, so its first point sits at
  origin + spacing*(2,0,1) = (0.0, 0.5, 3.0).  (There `lin`/`vec` are therefore not the
  formula of the physical position; they are the values of the unshifted grid.)

Every file is read back with VTK's own reader (values, types, names, geometry must be
equal) and, for .vti, decoded a second time by the small stdlib decoder below (which
documents the exact byte layout), before the next one is written.  expected.json holds
the reference values.  All values are exactly representable (multiples of 1/4), so
ASCII and binary files hold identical numbers.

Output is deterministic (no time stamps; zlib is the one bundled in the vtk wheel, so
compressed bytes are fixed for a given vtk version).

    pip install vtk==9.7.2            # numpy comes with it
    python3 tools/gen_test_grids.py   # --out DIR, default tests/data/grids
"""

import argparse
import base64
import json
import os
import re
import sys
import zlib

import numpy as np
from vtkmodules.util.numpy_support import numpy_to_vtk, vtk_to_numpy
from vtkmodules.vtkCommonCore import vtkOutputWindow, vtkStringOutputWindow
from vtkmodules.vtkCommonDataModel import vtkImageData
from vtkmodules.vtkIOLegacy import vtkStructuredPointsReader, vtkStructuredPointsWriter
from vtkmodules.vtkIOXML import vtkXMLImageDataReader, vtkXMLImageDataWriter

DIMS = (5, 4, 3)
ORIGIN = (-1.0, 0.5, 2.0)
SPACING = (0.5, 0.25, 1.0)
OFFSET_EXTENT = (2, 6, 0, 3, 1, 3)
LEGACY_HEADER = "meshhaze test grid 5x4x3: lin, vec, cid (tools/gen_test_grids.py)"

# VTK messages go to a string window; any text there is a failure.
LOG = vtkStringOutputWindow()
vtkOutputWindow.SetInstance(LOG)


def check_vtk_quiet(what):
    text = LOG.GetOutput()
    if text:
        sys.exit(f"VTK printed something while {what}:\n{text}")


def field():
    """Return (lin[60] f8, vec[60,3] f4, cid[24] f8), x fastest."""
    nx, ny, nz = DIMS
    k, j, i = np.meshgrid(np.arange(nz), np.arange(ny), np.arange(nx), indexing="ij")
    x = ORIGIN[0] + SPACING[0] * i.ravel()
    y = ORIGIN[1] + SPACING[1] * j.ravel()
    z = ORIGIN[2] + SPACING[2] * k.ravel()
    lin = (1.5 * x - 2.0 * y + 0.25 * z + 3.0).astype(np.float64)
    vec = np.stack([x, y, z], axis=1).astype(np.float32)
    cid = np.arange((nx - 1) * (ny - 1) * (nz - 1), dtype=np.float64)
    return lin, vec, cid


def make_image(extent=None):
    lin, vec, cid = field()
    img = vtkImageData()
    if extent is None:
        img.SetDimensions(*DIMS)
    else:
        img.SetExtent(*extent)
    img.SetOrigin(*ORIGIN)
    img.SetSpacing(*SPACING)
    for arr, name, pd, active in (
        (lin, "lin", img.GetPointData(), "scalars"),
        (vec, "vec", img.GetPointData(), "vectors"),
        (cid, "cid", img.GetCellData(), "scalars"),
    ):
        a = numpy_to_vtk(arr, deep=1)
        a.SetName(name)
        if active == "scalars":
            pd.SetScalars(a)
        else:
            pd.SetVectors(a)
    return img


def check_vtk_readback(img, path, first_point):
    """img: output of a VTK reader. Checks geometry, names, types and values."""
    lin, vec, cid = field()
    assert img.GetDimensions() == DIMS, img.GetDimensions()
    assert np.allclose(img.GetSpacing(), SPACING, rtol=0, atol=0), img.GetSpacing()
    assert tuple(img.GetPoint(0)) == tuple(first_point), (path, img.GetPoint(0))
    pd, cd = img.GetPointData(), img.GetCellData()
    assert pd.GetNumberOfArrays() == 2 and cd.GetNumberOfArrays() == 1, path
    for data, name, ref, vtype in ((pd, "lin", lin, "double"), (pd, "vec", vec, "float"),
                                   (cd, "cid", cid, "double")):
        a = data.GetArray(name)
        assert a is not None, (path, name)
        assert a.GetDataTypeAsString() == vtype, (path, name, a.GetDataTypeAsString())
        got = vtk_to_numpy(a)
        assert got.dtype == ref.dtype and np.array_equal(got, ref), (path, name)
    assert pd.GetScalars().GetName() == "lin" and pd.GetVectors().GetName() == "vec", path
    assert cd.GetScalars().GetName() == "cid", path


# ---------------------------------------------------------------------------
# Independent .vti decoder (stdlib + numpy): documents the exact layout.
# ---------------------------------------------------------------------------

VTK_TYPES = {"Float64": "f8", "Float32": "f4", "UInt32": "u4", "UInt64": "u8"}


def _attrs(tag):
    return dict(re.findall(r'(\w+)="([^"]*)"', tag))


def _b64len(nbytes):
    return 4 * ((nbytes + 2) // 3)


def _decode_stream(get, hdt, compressed, base64_mode):
    """get(start, n): n bytes (raw) or n chars (base64) from the array's start.

    Returns (payload bytes, layout description)."""
    hs = np.dtype(hdt).itemsize

    def read(start, nbytes):
        if base64_mode:
            return base64.b64decode(get(start, _b64len(nbytes)))[:nbytes], start + _b64len(nbytes)
        return get(start, nbytes), start + nbytes

    if not compressed:
        if base64_mode:
            # header and data are one base64 stream or two?  Try "separate" first.
            head, pos = read(0, hs)
            n = int(np.frombuffer(head, hdt)[0])
            sep = get(0, _b64len(hs)).endswith(b"=") if hs % 3 else None
            if sep:
                data, _ = read(pos, n)
                return data, "base64(header) + base64(data), encoded separately"
            both = base64.b64decode(get(0, _b64len(hs + n)))
            n = int(np.frombuffer(both[:hs], hdt)[0])
            return both[hs:hs + n], "base64(header + data), one stream"
        head, pos = read(0, hs)
        n = int(np.frombuffer(head, hdt)[0])
        return get(pos, n), "raw header + raw data"
    # compressed: header = [nblocks, blocksize, lastblocksize, csize_1..csize_n]
    if base64_mode:
        # the whole header is base64-encoded on its own, then the blocks as one stream
        first = base64.b64decode(get(0, _b64len(3 * hs)))[:3 * hs]
        nb = int(np.frombuffer(first[:hs], hdt)[0])
        head, pos = read(0, (3 + nb) * hs)
    else:
        first, _ = read(0, 3 * hs)
        nb = int(np.frombuffer(first[:hs], hdt)[0])
        head, pos = read(0, (3 + nb) * hs)
    h = np.frombuffer(head, hdt).astype(np.int64)
    nb, bs, last, csz = int(h[0]), int(h[1]), int(h[2]), [int(c) for c in h[3:]]
    total = sum(csz)
    blob, _ = read(pos, total)
    out, off = [], 0
    for b, c in enumerate(csz):
        part = zlib.decompress(blob[off:off + c])
        want = last if (b == nb - 1 and last) else bs
        assert len(part) == want, (len(part), want)
        out.append(part)
        off += c
    how = ("base64(header) + base64(all compressed blocks), encoded separately"
           if base64_mode else "raw header + raw compressed blocks")
    return b"".join(out), f"{how}; {nb} blocks of {bs} B, last {last or bs} B"


def decode_vti(path):
    """Return ({name: array}, info) decoded without VTK."""
    raw = open(path, "rb").read()
    app_at = raw.find(b"<AppendedData")
    xml = raw[:app_at if app_at >= 0 else len(raw)].decode("ascii")
    top = _attrs(re.search(r"<VTKFile[^>]*>", xml).group(0))
    img = _attrs(re.search(r"<ImageData[^>]*>", xml).group(0))
    hdt = np.dtype(VTK_TYPES[top.get("header_type", "UInt32")])
    order = "<" if top.get("byte_order", "LittleEndian") == "LittleEndian" else ">"
    hdt = hdt.newbyteorder(order)
    compressed = "compressor" in top
    if compressed:
        assert top["compressor"] == "vtkZLibDataCompressor", top["compressor"]
    appended = None
    if app_at >= 0:
        atag_end = raw.index(b">", app_at)
        enc = _attrs(raw[app_at:atag_end + 1].decode("ascii"))["encoding"]
        start = raw.index(b"_", atag_end) + 1
        appended = (enc, start)
    info = {"top": top, "ImageData": img, "arrays": {}}
    arrays = {}
    for m in re.finditer(r"<DataArray([^>]*?)(/>|>(.*?)</DataArray>)", xml, re.S):
        a = _attrs(m.group(1))
        fmt, name = a["format"], a["Name"]
        # VTK puts <InformationKey> children (e.g. L2_NORM_RANGE of a vector array)
        # after the data text: keep only the text before the first child element.
        body = (m.group(3) or "").split("<", 1)[0]
        dt = np.dtype(VTK_TYPES[a["type"]]).newbyteorder(order)
        ncomp = int(a.get("NumberOfComponents", "1"))
        if fmt == "ascii":
            vals = np.array(body.split(), dtype=np.float64).astype(dt.newbyteorder("="))
            how = "ascii text"
        elif fmt == "binary":
            text = re.sub(rb"\s+", b"", body.encode("ascii"))
            data, how = _decode_stream(lambda s, n: text[s:s + n], hdt, compressed, True)
            vals = np.frombuffer(data, dt)
        else:
            enc, start = appended
            base = start + int(a["offset"])
            data, how = _decode_stream(lambda s, n: raw[base + s:base + s + n], hdt,
                                       compressed, enc == "base64")
            vals = np.frombuffer(data, dt)
            how = f"appended {enc}: {how}"
        arrays[name] = vals.astype(dt.newbyteorder("=")).reshape(-1, ncomp).squeeze()
        info["arrays"][name] = how
    return arrays, info


def check_decoded(path, first_point, extent):
    lin, vec, cid = field()
    arrays, info = decode_vti(path)
    img = info["ImageData"]
    assert [int(v) for v in img["WholeExtent"].split()] == list(extent), img
    assert tuple(float(v) for v in img["Origin"].split()) == ORIGIN, img
    assert tuple(float(v) for v in img["Spacing"].split()) == SPACING, img
    e = extent
    p0 = tuple(ORIGIN[d] + SPACING[d] * e[2 * d] for d in range(3))
    assert p0 == tuple(first_point), (p0, first_point)
    for name, ref in (("lin", lin), ("vec", vec), ("cid", cid)):
        got = arrays[name]
        assert got.dtype == ref.dtype and np.array_equal(got, ref), (path, name)
    return info


# ---------------------------------------------------------------------------

def xml_writer(mode, compressor=None, header=32, big_endian=False, block=None,
               encode=None):
    w = vtkXMLImageDataWriter()
    {"ascii": w.SetDataModeToAscii, "binary": w.SetDataModeToBinary,
     "appended": w.SetDataModeToAppended}[mode]()
    if compressor == "zlib":
        w.SetCompressorTypeToZLib()
    else:
        w.SetCompressorTypeToNone()   # VTK's default is zlib
    w.SetHeaderType(w.UInt64 if header == 64 else w.UInt32)
    if big_endian:
        w.SetByteOrderToBigEndian()
    else:
        w.SetByteOrderToLittleEndian()
    if block is not None:
        w.SetBlockSize(block)
    if encode is not None:
        w.SetEncodeAppendedData(encode)
    return w


XML_FILES = [
    ("ascii.vti", dict(mode="ascii"), None),
    ("binary.vti", dict(mode="binary"), None),
    ("binary_zlib.vti", dict(mode="binary", compressor="zlib", block=64), None),
    ("appended_raw.vti", dict(mode="appended", encode=False), None),
    ("appended_base64.vti", dict(mode="appended", encode=True), None),
    ("appended_zlib_uint64.vti",
     dict(mode="appended", encode=False, compressor="zlib", header=64, block=64), None),
    ("big_endian.vti", dict(mode="appended", encode=False, big_endian=True), None),
    ("extent_offset.vti", dict(mode="appended", encode=False), OFFSET_EXTENT),
]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", default=os.path.join("tests", "data", "grids"),
                    help="output directory (default: tests/data/grids)")
    args = ap.parse_args()
    os.makedirs(args.out, exist_ok=True)
    lin, vec, cid = field()
    normal_p0 = ORIGIN
    offset_p0 = tuple(ORIGIN[d] + SPACING[d] * OFFSET_EXTENT[2 * d] for d in range(3))
    sizes, layouts = {}, {}

    for name, opts, extent in XML_FILES:
        path = os.path.join(args.out, name)
        img = make_image(extent)
        w = xml_writer(**opts)
        w.SetFileName(path)
        w.SetInputData(img)
        if w.Write() != 1:
            sys.exit(f"vtkXMLImageDataWriter failed for {path}")
        check_vtk_quiet(f"writing {name}")
        r = vtkXMLImageDataReader()
        r.SetFileName(path)
        r.Update()
        check_vtk_quiet(f"reading {name}")
        p0 = offset_p0 if extent else normal_p0
        check_vtk_readback(r.GetOutput(), path, p0)
        info = check_decoded(path, p0, extent or (0, 4, 0, 3, 0, 2))
        top = info["top"]
        layouts[name] = (
            f"byte_order={top.get('byte_order')} header_type={top.get('header_type')} "
            f"compressor={top.get('compressor', '-')}; "
            + "; ".join(f"{k}: {v}" for k, v in info["arrays"].items()))
        sizes[name] = os.path.getsize(path)

    for name, binary in (("legacy_ascii.vtk", False), ("legacy_binary.vtk", True)):
        path = os.path.join(args.out, name)
        w = vtkStructuredPointsWriter()
        w.SetFileName(path)
        w.SetInputData(make_image())
        w.SetHeader(LEGACY_HEADER)
        if binary:
            w.SetFileTypeToBinary()
        else:
            w.SetFileTypeToASCII()
        if w.Write() != 1:
            sys.exit(f"vtkStructuredPointsWriter failed for {path}")
        check_vtk_quiet(f"writing {name}")
        r = vtkStructuredPointsReader()
        r.SetFileName(path)
        r.Update()
        check_vtk_quiet(f"reading {name}")
        check_vtk_readback(r.GetOutput(), path, normal_p0)
        kw = [ln.decode("latin-1") for ln in open(path, "rb").read().split(b"\n")
              if re.match(rb"^[A-Z_#]{3,}", ln) and len(ln) < 100]
        layouts[name] = " | ".join(kw)
        sizes[name] = os.path.getsize(path)

    expected = {
        "written_by": "tools/gen_test_grids.py (vtk %s)" % __import__("vtk").vtkVersion.GetVTKVersion(),
        "dims": list(DIMS),
        "origin": list(ORIGIN),
        "spacing": list(SPACING),
        "point0": list(normal_p0),
        "extent": [0, 4, 0, 3, 0, 2],
        "extent_offset_vti": {"extent": list(OFFSET_EXTENT), "origin": list(ORIGIN),
                              "point0": list(offset_p0),
                              "note": "same lin/vec/cid values as the other files"},
        "lin_formula": "1.5*x - 2.0*y + 0.25*z + 3.0 (x,y,z of the unshifted grid)",
        "lin": [float(v) for v in lin],
        "vec": [float(v) for v in vec.ravel()],
        "cid": [float(v) for v in cid],
    }
    path = os.path.join(args.out, "expected.json")
    with open(path, "w") as f:
        json.dump(expected, f, indent=1)
        f.write("\n")
    sizes["expected.json"] = os.path.getsize(path)

    for name, size in sizes.items():
        print(f"{size:6d} B  {name}")
        if name in layouts:
            print(f"          {layouts[name]}")
    big = [n for n, s in sizes.items() if s > 8192]
    if big:
        sys.exit(f"files larger than 8 KiB: {big}")


if __name__ == "__main__":
    main()
