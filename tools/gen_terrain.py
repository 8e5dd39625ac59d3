#!/usr/bin/env python3
"""A rolling terrain of about 100k triangles under the sample field, for surface benchmarks.

    python3 tools/gen_terrain.py -o target/bench-data/terrain.obj [--cells 224]

A (cells x cells) grid of quads over x, y in [-3, 3], two triangles each (224 -> 100,352
triangles), height z = -1.2 + 0.15 sin(1.7 x) cos(1.3 y) + 0.05 sin(5 x + 3 y), counter-
clockwise seen from above. No third-party packages needed; deterministic output.
"""
import argparse
import math
import os


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("-o", "--output", default="target/bench-data/terrain.obj")
    parser.add_argument("--cells", type=int, default=224)
    args = parser.parse_args()
    n = args.cells
    os.makedirs(os.path.dirname(args.output) or ".", exist_ok=True)
    with open(args.output, "w") as out:
        out.write(f"# terrain: {n}x{n} quads, {2 * n * n} triangles (tools/gen_terrain.py)\no terrain\n")
        for j in range(n + 1):
            for i in range(n + 1):
                x = -3.0 + 6.0 * i / n
                y = -3.0 + 6.0 * j / n
                z = -1.2 + 0.15 * math.sin(1.7 * x) * math.cos(1.3 * y) + 0.05 * math.sin(5 * x + 3 * y)
                out.write(f"v {x:.6f} {y:.6f} {z:.6f}\n")
        for j in range(n):
            for i in range(n):
                a = j * (n + 1) + i + 1
                b, c, d = a + 1, a + n + 2, a + n + 1
                out.write(f"f {a} {b} {c}\nf {a} {c} {d}\n")
    print(f"{args.output}: {2 * n * n} triangles")


if __name__ == "__main__":
    main()
