"""ParaView camera files by PyVista, an independent writer and reader of them.

Writes tests/data/pyvista_camera.pvcc with pyvista.Camera.to_paraview_pvcc (the camera the
tests expect: position (0.5, -4, 1.5), focal point (0, 0.1, 0), view up (0, 0, 1), view
angle 28, perspective). With --check FILE, reads a camera file meshhaze wrote with
pyvista.Camera.from_paraview_pvcc and prints what PyVista makes of it.

    python tools/pvcc_oracle.py
    python tools/pvcc_oracle.py --check view.pvcc
"""

import argparse
import pathlib

import pyvista as pv

HERE = pathlib.Path(__file__).resolve().parent.parent


def write_oracle(path: pathlib.Path) -> None:
    camera = pv.Camera()
    camera.position = (0.5, -4.0, 1.5)
    camera.focal_point = (0.0, 0.1, 0.0)
    camera.up = (0.0, 0.0, 1.0)
    camera.view_angle = 28.0
    camera.parallel_projection = False
    camera.to_paraview_pvcc(path)
    print(f"wrote {path}")


def check(path: pathlib.Path) -> None:
    camera = pv.Camera.from_paraview_pvcc(path)
    print(f"position {tuple(camera.position)}")
    print(f"focal_point {tuple(camera.focal_point)}")
    print(f"up {tuple(camera.up)}")
    print(f"view_angle {camera.view_angle}")
    print(f"parallel_projection {bool(camera.parallel_projection)}")
    print(f"parallel_scale {camera.parallel_scale}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", type=pathlib.Path)
    args = parser.parse_args()
    if args.check:
        check(args.check)
    else:
        write_oracle(HERE / "tests" / "data" / "pyvista_camera.pvcc")


if __name__ == "__main__":
    main()
