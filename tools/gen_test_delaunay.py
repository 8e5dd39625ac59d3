#!/usr/bin/env python3
"""Oracle data for meshhaze's 3D Delaunay tetrahedralisation, from an independent
implementation: scipy.spatial.Delaunay (Qhull) and scipy.spatial.ConvexHull.

Writes tests/data/delaunay/<name>.json with
  points       [[x, y, z], ...]  (float64, written with repr: read back bit for bit)
  tets         the Delaunay tets as sorted vertex index quadruples, sorted (small sets only)
  tet_count    number of tets
  hull_volume  volume of the convex hull
  hull_faces   number of triangles of the convex hull

Only point sets in general position are written (no 4 points coplanar on a hull face
and no 5 cospherical with an empty ball: random doubles), where the Delaunay
tetrahedralisation is unique, so the tet sets must agree exactly.

Usage: python3 tools/gen_test_delaunay.py   (versions in tools/requirements.txt)
"""
import json
import os

import numpy as np
from scipy.spatial import ConvexHull, Delaunay

OUT = os.path.join(os.path.dirname(__file__), "..", "tests", "data", "delaunay")


def write(name, points, with_tets):
    dt = Delaunay(points, qhull_options="Qbb Qc Qz Q12 Qt")
    hull = ConvexHull(points)
    tets = sorted(sorted(int(i) for i in s) for s in dt.simplices)
    if dt.coplanar.size:
        raise SystemExit(f"{name}: Qhull left {len(dt.coplanar)} points out")
    record = {
        "source": f"scipy {__import__('scipy').__version__} (Qhull) spatial.Delaunay / ConvexHull",
        "points": [[float(c) for c in p] for p in points],
        "tet_count": len(tets),
        "hull_volume": float(hull.volume),
        "hull_faces": int(len(hull.simplices)),
    }
    if with_tets:
        record["tets"] = tets
    with open(os.path.join(OUT, name + ".json"), "w") as f:
        json.dump(record, f, separators=(",", ":"))
    print(f"{name}: {len(points)} points, {len(tets)} tets, hull {hull.volume:.6f}, "
          f"{len(hull.simplices)} hull faces")


def main():
    os.makedirs(OUT, exist_ok=True)
    rng = np.random.default_rng(20261215)
    # Uniform in a cube.
    write("uniform_400", rng.random((400, 3)), True)
    # Clusters of very different density: long thin cavities and tiny tets together.
    centres = rng.random((5, 3)) * 10.0
    scales = [0.01, 0.1, 0.5, 1.0, 3.0]
    clustered = np.concatenate([c + s * rng.standard_normal((120, 3)) for c, s in zip(centres, scales)])
    write("clusters_600", clustered, True)
    # A flat, wide point cloud (anisotropic: aspect 1000:1000:1).
    flat = rng.random((500, 3)) * np.array([1000.0, 1000.0, 1.0])
    write("flat_500", flat, True)
    # A larger uniform set (counts only).
    write("uniform_5000", rng.random((5000, 3)), False)


if __name__ == "__main__":
    main()
