#!/usr/bin/env python3
"""Reference colours for meshhaze's colour maps, computed by VTK's vtkColorTransferFunction.

Why: meshhaze's colour maps (src/colour/presets.json, ParaView presets extracted by
tools/extract_presets.py) must give the colours ParaView/VTK give.  This script is the
independent oracle: for every preset it builds a vtkColorTransferFunction the way
ParaView's vtkSMTransferFunctionProxy applies a preset, and records GetColor(x).

How a preset is applied (as ParaView does it):
* AddRGBPoint(x, r, g, b) for every (x, r, g, b) of "RGBPoints" (midpoint 0.5,
  sharpness 0, the VTK defaults; "Points" is the opacity function and is not used here);
* "ColorSpace" -> SetColorSpaceTo...: "RGB", "HSV", "Lab", "Diverging",
  "Lab/CIEDE2000", "Step" (ParaView's enumeration texts), also "Prolab";
* HSVWrap = the preset's "HSVWrap" key if present, else 0.  ParaView's proxy default is
  HSVWrap = 0, while a bare vtkColorTransferFunction defaults to HSVWrap = 1;
* NanColor from "NanColor" if present (it does not affect GetColor of a finite x);
* Clamping on (the VTK and ParaView default); no rescaling: x is the preset's own x
  (ParaView would additionally rescale the points to the data range).

Output, tests/data/colormap_oracle.toml, one [[case]] per (preset, x):
* every preset of src/colour/presets.json at 11 evenly spaced x from its first to its last
  control point (inclusive), plus 3 x strictly between its first two control points
  (x0 + k/4 (x1 - x0), k = 1, 2, 3); an x equal to an earlier one is not repeated;
* the two-point maps "test-lab", "test-hsv", "test-diverging", from (0: 0.1, 0.2, 0.9) to
  (1: 0.9, 0.8, 0.1), at x in {0, 0.2, 0.4, 0.5, 0.8, 1}.  They are written first to
  tests/data/two_point_presets.json (ParaView preset export format) and read back from
  there, so the Rust tests load the very same maps.
x is written as the shortest decimal that round-trips the double VTK was given; rgb is
the display (sRGB, not linearised) colour GetColor returns, with 10 significant digits.

Also written: tests/data/constant_preset.json, a one-map preset file ("constant", RGB,
both control points (0.2, 0.6, 0.4)).  It gets no oracle cases.

Needs the PyPI `vtk` wheel (e.g. in a venv: python3 -m venv /tmp/venv &&
/tmp/venv/bin/pip install numpy vtk).  Run from anywhere:

    /tmp/venv/bin/python tools/colormap_oracle.py

Output is deterministic for a given VTK version.
"""

import json
import os

import vtk

ROOT = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
PRESETS = os.path.join(ROOT, "src", "colour", "presets.json")
DATA = os.path.join(ROOT, "tests", "data")
ORACLE = os.path.join(DATA, "colormap_oracle.toml")
TWO_POINT = os.path.join(DATA, "two_point_presets.json")
CONSTANT = os.path.join(DATA, "constant_preset.json")

TWO_POINT_RGB = [0, 0.1, 0.2, 0.9, 1, 0.9, 0.8, 0.1]
TWO_POINT_MAPS = [("test-lab", "Lab"), ("test-hsv", "HSV"), ("test-diverging", "Diverging")]
TWO_POINT_X = [0.0, 0.2, 0.4, 0.5, 0.8, 1.0]

SPACES = {
    "RGB": "SetColorSpaceToRGB",
    "HSV": "SetColorSpaceToHSV",
    "Lab": "SetColorSpaceToLab",
    "Diverging": "SetColorSpaceToDiverging",
    "Lab/CIEDE2000": "SetColorSpaceToLabCIEDE2000",
    "Step": "SetColorSpaceToStep",
    "Prolab": "SetColorSpaceToProlab",
}


def preset_json(maps):
    """ParaView preset export format: a list of objects, control points one per line."""
    out = []
    for m in maps:
        lines = []
        for k in ("ColorSpace", "Name", "NanColor", "RGBPoints"):
            if k not in m:
                continue
            v = m[k]
            if k == "RGBPoints":
                rows = [", ".join(json.dumps(e) for e in v[i : i + 4]) for i in range(0, len(v), 4)]
                s = "[\n" + ",\n".join("      " + r for r in rows) + "\n    ]"
            else:
                s = json.dumps(v)
            lines.append(f'    "{k}": {s}')
        out.append("  {\n" + ",\n".join(lines) + "\n  }")
    return "[\n" + ",\n".join(out) + "\n]\n"


def write(path, text):
    with open(path, "w", encoding="utf-8", newline="\n") as f:
        f.write(text)


def build(preset):
    ctf = vtk.vtkColorTransferFunction()
    space = preset["ColorSpace"]
    if space not in SPACES:
        raise SystemExit(f"{preset['Name']}: unknown ColorSpace {space!r}")
    getattr(ctf, SPACES[space])()
    ctf.SetHSVWrap(int(preset.get("HSVWrap", 0)))
    if "NanColor" in preset:
        ctf.SetNanColor(*preset["NanColor"])
    pts = preset["RGBPoints"]
    assert len(pts) % 4 == 0 and len(pts) >= 8
    for i in range(0, len(pts), 4):
        ctf.AddRGBPoint(*(float(v) for v in pts[i : i + 4]))
    assert ctf.GetSize() == len(pts) // 4, f"{preset['Name']}: duplicate x in RGBPoints"
    return ctf


def num(v):
    """A TOML float with 10 significant digits."""
    s = f"{v:.10g}"
    if not any(c in s for c in ".en"):
        s += ".0"
    return s


def sample_xs(preset):
    xs = [float(v) for v in preset["RGBPoints"][0::4]]
    x0, xn, x1 = xs[0], xs[-1], xs[1]
    out = [x0 + (xn - x0) * i / 10 for i in range(11)]
    out[-1] = xn  # exactly the last control point
    out += [x0 + (x1 - x0) * k / 4 for k in (1, 2, 3)]
    seen, uniq = set(), []
    for x in out:
        if x not in seen:
            seen.add(x)
            uniq.append(x)
    return uniq


def main():
    with open(PRESETS, encoding="utf-8") as f:
        presets = json.load(f)

    two_point = [{"ColorSpace": cs, "Name": n, "NanColor": [0.5, 0, 0], "RGBPoints": TWO_POINT_RGB} for n, cs in TWO_POINT_MAPS]
    write(TWO_POINT, preset_json(two_point))
    write(CONSTANT, preset_json([{"ColorSpace": "RGB", "Name": "constant", "NanColor": [0.5, 0, 0], "RGBPoints": [0, 0.2, 0.6, 0.4, 1, 0.2, 0.6, 0.4]}]))
    with open(TWO_POINT, encoding="utf-8") as f:
        two_point = json.load(f)  # use exactly what the Rust tests will read

    version = vtk.vtkVersion.GetVTKVersion()
    lines = [
        f"# made by tools/colormap_oracle.py with VTK {version}'s vtkColorTransferFunction",
        "# maps: src/colour/presets.json and tests/data/two_point_presets.json; HSVWrap off (ParaView's default),",
        "# clamping on, midpoint 0.5, sharpness 0; rgb = GetColor(x), display sRGB, 10 significant digits",
    ]
    cases = [(p, sample_xs(p)) for p in presets] + [(p, TWO_POINT_X) for p in two_point]
    n = 0
    for preset, xs in cases:
        ctf = build(preset)
        for x in xs:
            rgb = ctf.GetColor(x)
            lines += ["", "[[case]]", f"preset = {json.dumps(preset['Name'])}", f"x = {repr(float(x))}",
                      "rgb = [" + ", ".join(num(c) for c in rgb) + "]"]
            n += 1
    write(ORACLE, "\n".join(lines) + "\n")
    print(f"VTK {version}: {n} cases -> {os.path.relpath(ORACLE, ROOT)}; "
          f"wrote {os.path.relpath(TWO_POINT, ROOT)}, {os.path.relpath(CONSTANT, ROOT)}")


if __name__ == "__main__":
    main()
