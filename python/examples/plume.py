"""A solver's output read through PyVista and rendered in colour over a floor.

    python python/examples/plume.py [OUT_DIR]

No solver output can be shipped, so the script first writes one: a warm plume rising from
a vent, the temperature sampled on the nodes of an unstructured tetrahedral mesh of the box
above the floor, saved as a .vtu as a CFD code's VTK export would be. Then, as a user does
with a real case, it reads the file with PyVista, renders the temperature as haze coloured
by value ("Inferno", PyVista's sigmoid opacity so that the cool air stays clear) over the
repository's floor, lit by a low sun and the sky, and writes
plume.png and the run's report. Two more views come from the same pass 1.
"""

import json
import pathlib
import sys

import numpy as np
import pyvista as pv

import meshhaze

ROOT = pathlib.Path(__file__).resolve().parents[2]


def write_case(path: pathlib.Path) -> None:
    """A plume's temperature (K) on a Delaunay tetrahedral mesh of [-1, 1]^2 x [0, 1.6]."""
    rng = np.random.default_rng(3)
    inside = rng.uniform([-1, -1, 0.0], [1, 1, 1.6], size=(6000, 3))
    corners = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (0, 1.6)])
    mesh = pv.PolyData(np.vstack([corners, inside])).delaunay_3d()
    x, y, z = mesh.points.T
    # The plume widens and cools as it rises, and leans with a light wind along x.
    width = 0.12 + 0.25 * z
    r2 = (x - 0.3 * z**1.5) ** 2 + y**2
    mesh.point_data["T"] = 293.0 + 60.0 * np.exp(-r2 / (2 * width**2)) * np.exp(-0.6 * z)
    mesh.save(path)


def main() -> None:
    out = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else ".")
    out.mkdir(parents=True, exist_ok=True)
    case = out / "plume.vtu"
    write_case(case)

    field = pv.read(case)
    renderer = meshhaze.Renderer(
        field,
        [ROOT / "meshes" / "floor.obj"],
        scalars="T",
        clim=(296, 340),
        cmap="inferno",
        opacity="sigmoid",
        sigma=25,
        suns=[(0.6, 0.3, -0.5, 3.0, "#fff2dd")],
        sky=(0.15, "#9bbcff"),
        camera_position=(3.2, -3.0, 1.6),
        focal_point=(0.2, 0.0, 0.6),
        view_up=(0, 0, 1),
        size=(640, 480),
        rays=400_000,
        legend=True,
    )
    image = renderer.render()
    meshhaze.save(image, out / "plume.png")
    (out / "plume_report.json").write_text(json.dumps(image.report, indent=2))
    for name, position in [("plume_side.png", (0.0, -4.2, 0.9)), ("plume_above.png", (2.0, -1.5, 3.8))]:
        meshhaze.save(renderer.render(camera_position=position), out / name)
    timings = image.report["timings"]
    print(f"wrote {out / 'plume.png'}: pass 1 {timings['pass1']:.2f} s, pass 2 {timings['pass2']:.2f} s")


if __name__ == "__main__":
    main()
