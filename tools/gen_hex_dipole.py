#!/usr/bin/env python3
"""The benchmark dipole (tools/gen_dipole.py) on hexahedra: the graded lattice of
gen_dipole.py --lattice, each cube one VTK hexahedron (type 12) instead of six tets, written
by meshio as legacy binary VTK with the same point arrays ("E", "E_magnitude").

With --jitter (the default 0.15 of the local spacing, as gen_dipole.py) the hexahedra are
distorted (not affine); --jitter 0 gives boxes, on which the trilinear function is a cubic
along any ray. meshhaze splits each hexahedron into 12 tets around its centre, so a target
of N tets is about N / 12 hexahedra.

Example:
    python3 tools/gen_hex_dipole.py --tets 1000000 -o target/bench-data/dipole_hex_L.vtk
"""

import argparse
import os

import meshio
import numpy as np

from gen_dipole import BOX_MAX, BOX_MIN, CHARGES, dipole_field, graded_axis


def build(target_tets, jitter, seed):
    n = max(1, int(round((target_tets / 12.0) ** (1.0 / 3.0))))
    ax_xy = graded_axis(n, [0.0])
    ax_z = graded_axis(n, [CHARGES[0, 2], CHARGES[1, 2]])
    X, Y, Z = np.meshgrid(ax_xy, ax_xy, ax_z, indexing="ij")
    pts = np.stack([X.ravel(), Y.ravel(), Z.ravel()], axis=1)
    rng = np.random.default_rng(seed)
    i, j, k = np.meshgrid(np.arange(n + 1), np.arange(n + 1), np.arange(n + 1), indexing="ij")
    for dim, (ax, ii) in enumerate(zip((ax_xy, ax_xy, ax_z), (i.ravel(), j.ravel(), k.ravel()))):
        h = np.diff(ax)
        local = np.minimum(h[np.clip(ii - 1, 0, n - 1)], h[np.clip(ii, 0, n - 1)])
        shift = rng.uniform(-jitter, jitter, size=len(pts)) * local
        shift[(ii == 0) | (ii == n)] = 0.0
        pts[:, dim] += shift

    def vid(a, b, c):
        return (a * (n + 1) + b) * (n + 1) + c

    ci, cj, ck = (g.ravel() for g in np.meshgrid(np.arange(n), np.arange(n), np.arange(n),
                                                 indexing="ij"))
    # VTK hexahedron order: the bottom quad counter-clockwise, then the top one.
    corners = [(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0), (0, 0, 1), (1, 0, 1), (1, 1, 1),
               (0, 1, 1)]
    hexes = np.stack([vid(ci + a, cj + b, ck + c) for a, b, c in corners], axis=1)
    return pts, hexes.astype(np.int64)


def main():
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--tets", type=int, default=1_000_000,
                        help="about how many tets meshhaze splits the hexahedra into")
    parser.add_argument("--jitter", type=float, default=0.15)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("-o", "--output", default="target/bench-data/dipole_hex_L.vtk")
    args = parser.parse_args()
    pts, hexes = build(args.tets, args.jitter, args.seed)
    e = dipole_field(pts)
    os.makedirs(os.path.dirname(os.path.abspath(args.output)), exist_ok=True)
    meshio.write(args.output,
                 meshio.Mesh(pts, [("hexahedron", hexes)],
                             point_data={"E": e, "E_magnitude": np.linalg.norm(e, axis=1)}),
                 binary=True)
    print(f"{args.output}: {len(pts)} points, {len(hexes)} hexahedra "
          f"(~{12 * len(hexes)} tets), box [{BOX_MIN}, {BOX_MAX}]^3")


if __name__ == "__main__":
    main()
