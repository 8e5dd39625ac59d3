#!/usr/bin/env python3
"""Times the Python package against the command line, and the hand-over of big meshes.

    python3 tools/bench_python.py [--runs 3] [MESH ...]

Needs the package installed (pip install ./python) with pyvista and meshio, and the release
binary (cargo build --release). First the sample's first command from Python and from the
command line, alternating; then, for each MESH (by default the benchmark meshes in
target/bench-data, made by the tools in tools/), pyvista.read and meshio.read, the hand-over
of what they read to the native mesh, and a Renderer (load, index, scene; no pass 1) from
the path and from the handed-over mesh. Figures go to docs/performance.md#python.
"""

import argparse
import pathlib
import statistics
import subprocess
import time

import meshio
import pyvista as pv

import meshhaze
from meshhaze._convert import source_of

ROOT = pathlib.Path(__file__).resolve().parents[1]
SAMPLE = [str(ROOT / "meshes/dipole.vtk"), str(ROOT / "meshes/floor.obj")]
DEFAULT_MESHES = ["dipole_L.vtk", "combustor_pressure.vtu", "bracket_von_mises.vtu"]


def timed(call):
    start = time.perf_counter()
    result = call()
    return time.perf_counter() - start, result


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument("meshes", nargs="*")
    args = parser.parse_args()
    binary = ROOT / "target/release/meshhaze"
    python, command = [], []
    for _ in range(args.runs):
        python.append(timed(lambda: meshhaze.render(SAMPLE[0], SAMPLE[1:]))[0])
        command.append(timed(lambda: subprocess.run(
            [str(binary), *SAMPLE, "-o", "/tmp/bench_python.png", "--quiet"], check=True))[0])
    for name, times in (("python", python), ("command line", command)):
        print(f"sample, {name}: {min(times):.2f}-{max(times):.2f} s, median {statistics.median(times):.2f} s")
    meshes = args.meshes or [str(ROOT / "target/bench-data" / m) for m in DEFAULT_MESHES]
    for path in meshes:
        if not pathlib.Path(path).is_file():
            print(f"{path}: missing (made by the tools in tools/), skipped")
            continue
        read, grid = timed(lambda: pv.read(path))
        hand_over, mesh = timed(lambda: source_of(grid, {})[0])
        meshio_read, read_by_meshio = timed(lambda: meshio.read(path))
        meshio_hand_over, _ = timed(lambda: source_of(read_by_meshio, {})[0])
        quick = {"rays": 1, "size": (8, 8)}
        from_path, _ = timed(lambda: meshhaze.Renderer(path, **quick))
        from_mesh, _ = timed(lambda: meshhaze.Renderer(mesh, **quick))
        print(f"{path}: {grid.n_cells} cells; pyvista.read {read:.2f} s, hand-over {hand_over:.2f} s; "
              f"meshio.read {meshio_read:.2f} s, hand-over {meshio_hand_over:.2f} s; "
              f"Renderer from the path {from_path:.2f} s, from the mesh {from_mesh:.2f} s")


if __name__ == "__main__":
    main()
