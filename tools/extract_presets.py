#!/usr/bin/env python3
"""Extract meshhaze's built-in colour maps from ParaView's preset file.

Where the data comes from: ParaView ships its colour-map presets as
`Remoting/Views/ColorMaps.json` in the ParaView source tree
(https://gitlab.kitware.com/paraview/paraview, mirrored at github.com/Kitware/ParaView).
ParaView is BSD-licensed (3-clause, Copyright Kitware, Inc.); the matplotlib-derived maps
(Viridis, Inferno, Plasma) carry their own "License": "CC0" key in that file.  The file
used for src/colour/presets.json is blob 9a58ae5a6539a309be8b11f59e7e37347320887b
(identical in ParaView v6.1.0, v6.1.1 and v6.2.0-RC1).

What it does: reads such a ColorMaps.json (standard library only), picks exactly the
presets listed in WANTED, keeps only the keys of ParaView's own preset *export* format
("Name", "ColorSpace", "RGBPoints", "NanColor", and "Points" if present; every other key,
e.g. "Creator", "DefaultMap", "Source", "License", is dropped) and writes them, in
WANTED's order, as a JSON list to src/colour/presets.json (or the path given with -o).
The result can be imported into ParaView as-is (Choose Preset > Import).

Numbers are copied as the exact text that appears in the source file (no float
round-trip), so e.g. 0.23137254902 stays 0.23137254902 and 0 stays 0.

Quirks handled:
* ParaView's file has a trailing comma after the last list element (jsoncpp accepts it,
  Python's json does not); trailing commas outside strings are removed before parsing.
* ParaView 6.1 renamed "Viridis (matplotlib)", "Inferno (matplotlib)",
  "Plasma (matplotlib)" to "Viridis", "Inferno", "Plasma" (ParaView's Python layer maps
  the old names to the new ones).  A wanted name that is missing is looked up without
  its " (matplotlib)" suffix, or with it; the name written is the one in the source file.
* The black-to-white grey map is "Grayscale" (ParaView's "X Ray" is white to black).

Usage (from the repository root):

    git --git-dir=<ParaView git dir> show HEAD:Remoting/Views/ColorMaps.json > /tmp/ColorMaps.json
    python3 tools/extract_presets.py /tmp/ColorMaps.json            # -> src/colour/presets.json
    python3 tools/extract_presets.py /tmp/ColorMaps.json -o out.json
"""

import argparse
import json
import os
import sys

WANTED = [
    "Cool to Warm",
    "Viridis (matplotlib)",
    "Inferno (matplotlib)",
    "Plasma (matplotlib)",
    "Black-Body Radiation",
    "Jet",
    "Rainbow Uniform",
    "Grayscale",
]

# Output key order: that of ParaView's own exporter (jsoncpp writes keys sorted).
KEYS = ["ColorSpace", "Name", "NanColor", "Points", "RGBPoints"]

SUFFIX = " (matplotlib)"

DEFAULT_OUT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "src", "colour", "presets.json")


class RawNumber:
    """A JSON number kept as the text it had in the source file."""

    def __init__(self, text):
        self.text = text
        self.value = float(text)


def strip_trailing_commas(text):
    """Remove commas that are followed (after whitespace) by ']' or '}', outside strings."""
    out = []
    in_string = False
    escaped = False
    i = 0
    n = len(text)
    while i < n:
        c = text[i]
        if in_string:
            out.append(c)
            if escaped:
                escaped = False
            elif c == "\\":
                escaped = True
            elif c == '"':
                in_string = False
        elif c == '"':
            in_string = True
            out.append(c)
        elif c == ",":
            j = i + 1
            while j < n and text[j] in " \t\r\n":
                j += 1
            if j < n and text[j] in "]}":
                pass  # drop the trailing comma, keep the whitespace
            else:
                out.append(c)
        else:
            out.append(c)
        i += 1
    return "".join(out)


def load_presets(path):
    with open(path, encoding="utf-8") as f:
        text = f.read()
    return json.loads(strip_trailing_commas(text), parse_float=RawNumber, parse_int=RawNumber)


def find(presets, wanted):
    candidates = [wanted]
    if wanted.endswith(SUFFIX):
        candidates.append(wanted[: -len(SUFFIX)])
    else:
        candidates.append(wanted + SUFFIX)
    for name in candidates:
        hits = [p for p in presets if p.get("Name") == name]
        if len(hits) > 1:
            sys.exit(f"preset {name!r} occurs {len(hits)} times")
        if hits:
            return hits[0]
    sys.exit(f"preset {wanted!r} not found (tried {candidates})")


def check(p):
    name = p["Name"]
    if not isinstance(p.get("ColorSpace"), str):
        sys.exit(f"{name}: no ColorSpace")
    pts = p.get("RGBPoints")
    if not isinstance(pts, list) or len(pts) < 8 or len(pts) % 4:
        sys.exit(f"{name}: RGBPoints must be a list of 4*n (n >= 2) numbers")
    xs = [v.value for v in pts[0::4]]
    if any(b < a for a, b in zip(xs, xs[1:])):
        sys.exit(f"{name}: RGBPoints x not non-decreasing")
    for i, v in enumerate(pts):
        if i % 4 and not 0.0 <= v.value <= 1.0:
            sys.exit(f"{name}: colour component {v.text} outside [0, 1]")
    if "NanColor" in p and len(p["NanColor"]) != 3:
        sys.exit(f"{name}: NanColor must have 3 components")


def dump_value(v, indent):
    """Serialise, keeping RawNumber text; RGBPoints/Points print one control point a line."""
    if isinstance(v, RawNumber):
        return v.text
    if isinstance(v, str):
        return json.dumps(v, ensure_ascii=False)
    if isinstance(v, list):
        if all(isinstance(e, RawNumber) for e in v):
            if len(v) <= 3:
                return "[" + ", ".join(e.text for e in v) + "]"
            pad = " " * (indent + 2)
            rows = [", ".join(e.text for e in v[i : i + 4]) for i in range(0, len(v), 4)]
            return "[\n" + ",\n".join(pad + r for r in rows) + "\n" + " " * indent + "]"
        pad = " " * (indent + 2)
        return "[\n" + ",\n".join(pad + dump_value(e, indent + 2) for e in v) + "\n" + " " * indent + "]"
    if isinstance(v, dict):
        pad = " " * (indent + 2)
        items = [pad + json.dumps(k) + ": " + dump_value(e, indent + 2) for k, e in v.items()]
        return "{\n" + ",\n".join(items) + "\n" + " " * indent + "}"
    raise TypeError(f"unexpected value {v!r}")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("colormaps_json", help="path of ParaView's Remoting/Views/ColorMaps.json")
    ap.add_argument("-o", "--output", default=DEFAULT_OUT, help="output path (default: src/colour/presets.json)")
    args = ap.parse_args()

    presets = load_presets(args.colormaps_json)
    out = []
    for wanted in WANTED:
        p = find(presets, wanted)
        check(p)
        out.append({k: p[k] for k in KEYS if k in p})

    grey = out[WANTED.index("Grayscale")]["RGBPoints"]
    if [v.value for v in grey[1:4]] != [0, 0, 0] or [v.value for v in grey[-3:]] != [1, 1, 1]:
        sys.exit("Grayscale does not go from black to white")

    text = dump_value(out, 0) + "\n"
    json.loads(text)  # must be valid strict JSON
    os.makedirs(os.path.dirname(os.path.abspath(args.output)), exist_ok=True)
    with open(args.output, "w", encoding="utf-8", newline="\n") as f:
        f.write(text)

    for p in out:
        pts = p["RGBPoints"]
        xs = [v.value for v in pts[0::4]]
        print(
            f"{p['Name']:24s} {p['ColorSpace']:10s} {len(pts) // 4:4d} points, x in [{xs[0]:g}, {xs[-1]:g}]"
            + ("" if "NanColor" in p else ", no NanColor")
            + (", has Points" if "Points" in p else "")
        )
    print(f"wrote {os.path.normpath(args.output)}")


if __name__ == "__main__":
    main()
