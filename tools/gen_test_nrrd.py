"""Writes NRRD test volumes with pynrrd (an independent writer, from PyPI) for meshhaze's
NRRD reader: the same 5 x 4 x 3 grid as tests/data/grids (values
1.5 x - 2 y + 0.25 z + 3 at the points, x fastest), as an attached raw .nrrd (float64,
little-endian, spacings), a detached .nhdr + .raw (float32, big-endian, space directions and
space origin), a gzip-compressed .nrrd, and a cell-centred one (the 4 x 3 x 2 cell centres).

    python3 tools/gen_test_nrrd.py [--out tests/data/grids]
"""
import argparse
import os

import nrrd
import numpy as np

ORIGIN = np.array([-1.0, 0.5, 2.0])
SPACING = np.array([0.5, 0.25, 1.0])


def field(points):
    return 1.5 * points[..., 0] - 2.0 * points[..., 1] + 0.25 * points[..., 2] + 3.0


def lattice(shape, origin):
    # index order (x, y, z) so that NRRD's fastest axis is x (pynrrd writes Fortran order).
    i, j, k = np.meshgrid(*(np.arange(n) for n in shape), indexing="ij")
    points = origin + SPACING * np.stack([i, j, k], axis=-1)
    return field(points)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default=os.path.join("tests", "data", "grids"))
    out = parser.parse_args().out
    os.makedirs(out, exist_ok=True)
    points = lattice((5, 4, 3), ORIGIN)
    nrrd.write(os.path.join(out, "attached.nrrd"), points.astype("<f8"),
               {"spacings": SPACING.tolist(), "encoding": "raw", "endian": "little"},
               index_order="F")
    header = {"space": "right-anterior-superior", "space directions": np.diag(SPACING),
              "space origin": ORIGIN, "encoding": "raw", "endian": "big"}
    nrrd.write(os.path.join(out, "detached.nhdr"), points.astype(">f4"), header,
               detached_header=True, index_order="F")
    nrrd.write(os.path.join(out, "gzip.nrrd"), points,
               {"spacings": SPACING.tolist(), "encoding": "gzip"}, index_order="F")
    centres = lattice((4, 3, 2), ORIGIN + 0.5 * SPACING)
    nrrd.write(os.path.join(out, "cells.nrrd"), centres,
               {"spacings": SPACING.tolist(), "centerings": ["cell"] * 3, "encoding": "raw",
                "space origin": (ORIGIN + 0.5 * SPACING).tolist()}, index_order="F")
    for name in sorted(os.listdir(out)):
        if name.endswith((".nrrd", ".nhdr", ".raw")):
            print(name, os.path.getsize(os.path.join(out, name)), "bytes")


if __name__ == "__main__":
    main()
