#!/usr/bin/env python3
"""Write the meshhaze floor plane: meshes/floor.obj + meshes/floor.mtl.

A square at z = -1.2 covering x, y in [-3, 3]: 4 vertices, 1 normal (0 0 1),
2 triangles (1 2 3) and (1 3 4), counter-clockwise seen from above (+z).
Faces use the `v//vn` form (vertex index // normal index, both 1-based).
The material "floor" in floor.mtl has Kd 0.8 0.8 0.8.

    python3 tools/gen_floor.py            # writes meshes/floor.obj, meshes/floor.mtl
    python3 tools/gen_floor.py -d OUTDIR
"""

import argparse
import os
import sys

OBJ = """\
# meshhaze floor plane, written by tools/gen_floor.py
# square z = -1.2, x,y in [-3, 3]; triangles CCW seen from +z (normal +z)
mtllib floor.mtl
o floor
v -3 -3 -1.2
v 3 -3 -1.2
v 3 3 -1.2
v -3 3 -1.2
vn 0 0 1
usemtl floor
f 1//1 2//1 3//1
f 1//1 3//1 4//1
"""

MTL = """\
# meshhaze floor material, written by tools/gen_floor.py
newmtl floor
Kd 0.8 0.8 0.8
illum 1
"""


def verify(obj_path):
    """Parse the OBJ back (meshio 5.3.5's OBJ reader rejects a single shared
    `vn`, it wants one normal per vertex) and check winding against the normal."""
    v, vn, faces, mtllib = [], [], [], None
    with open(obj_path) as f:
        for line in f:
            tok = line.split("#", 1)[0].split()
            if not tok:
                continue
            if tok[0] == "v":
                v.append(tuple(map(float, tok[1:4])))
            elif tok[0] == "vn":
                vn.append(tuple(map(float, tok[1:4])))
            elif tok[0] == "f":
                faces.append([int(t.split("/")[0]) for t in tok[1:]])
            elif tok[0] == "mtllib":
                mtllib = tok[1]
    assert mtllib == "floor.mtl"
    for face in faces:
        a, b, c = (v[i - 1] for i in face)
        u = [b[k] - a[k] for k in range(3)]
        w = [c[k] - a[k] for k in range(3)]
        n = (u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2], u[0] * w[1] - u[1] * w[0])
        assert n[0] == 0 and n[1] == 0 and n[2] > 0, (face, n)
    assert vn == [(0.0, 0.0, 1.0)]
    print(f"verified {obj_path}: {len(v)} vertices, {len(faces)} triangles "
          f"{faces}, winding normal +z, vn {vn[0]}")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("-d", "--dir", default="meshes", help="output directory")
    args = ap.parse_args(argv)
    os.makedirs(args.dir, exist_ok=True)
    for name, text in (("floor.obj", OBJ), ("floor.mtl", MTL)):
        path = os.path.join(args.dir, name)
        with open(path, "w", newline="\n") as f:
            f.write(text)
        print(f"wrote {path} ({os.path.getsize(path)} bytes)")
    verify(os.path.join(args.dir, "floor.obj"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
