#!/usr/bin/env python3
"""The reference scene set of docs/accuracy.md: scenes beyond the dipole, most of them with
haze up to the mesh's boundary, each measured against the path tracer.

    python3 tools/reference_set.py make [--out target/reference-set]
    python3 tools/reference_set.py run  [--out target/reference-set] [--meshhaze BIN]
                                         [--only NAME,...] [--label LABEL] [--sweep]

`make` writes every scene's mesh (gmsh 4.15, meshio; tools/requirements.txt) and its scene
file (TOML, read by `meshhaze --scene` and `meshhaze converge --scene`) into OUT. The two real
results are VTK's own test data, committed in tests/data/public (BSD-3, VTK-Copyright.txt
there): post.vtk (CFD pressure of VTK's LOX-post flow on 8,750 tets) and
CylinderQuadratic.vtk (an FE pipe flow on 1,522 quadratic tets, R. McGregor, ETHZ).

`run` measures each scene with `meshhaze converge`: the reference is path-traced once in two
independent halves (REFERENCE_SPP paths per pixel in all) and kept in OUT/NAME/; later runs
(another binary, --label) reuse it. The two-pass points are the defaults (500,000 photons,
the optical voxels chosen for them) and `--rays 4000000` (the voxels chosen for that many),
each rendered twice (--split-noise) at 4 samples per pixel, so every row gives
the relative RMSE against the reference (its noise taken out), the noise and the bias, and
the image mean against the reference's. --sweep adds the photons' sweep of error against
time. The table goes to OUT/LABEL.md and OUT/LABEL.csv.
"""

import argparse
import csv
import math
import os
import shutil
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PUBLIC = ROOT / "tests" / "data" / "public"
SIZE = "96x96"
SPP = 4
REFERENCE_SPP = 1024
SUN = [0.4, 0.3, -1.0]
SWEEP_RAYS = "20000,80000,320000,1280000,4000000"

# name: (mesh, what it tests, scene entries). Meshes named *.vtu are made here.
SCENES = {
    "box": ("box.vtu", "uniform cube, tau 2 across, boundary on the optical grid's planes",
            {"range": [0.0, 1.0], "sigma": 0.8, "kappa": 0.2}),
    "ball": ("ball.vtu", "uniform ball, tau 2 across, a curved boundary through the voxels",
             {"range": [0.0, 1.0], "sigma": 0.8, "kappa": 0.2}),
    "gradient": ("cylinder.vtu", "density linear in z inside a cylinder",
                 {"range": [0.0, 2.0], "sigma": 1.6, "kappa": 0.4}),
    "slab": ("slab.vtu", "a thin slab (tau 1 through its thickness), oblique sun",
             {"range": [0.0, 1.0], "sigma": 4.0, "kappa": 1.0}),
    "front": ("front.vtu", "a sharp internal front (tanh over 0.04 m) in a cube",
              {"range": [0.0, 1.0], "sigma": 1.6, "kappa": 0.4}),
    "thin": ("ball.vtu", "optically thin ball, tau 0.1 across",
             {"range": [0.0, 1.0], "sigma": 0.04, "kappa": 0.01}),
    "thick": ("ball.vtu", "optically thick ball, tau 20 across",
              {"range": [0.0, 1.0], "sigma": 8.0, "kappa": 2.0}),
    "forward": ("ball.vtu", "strongly forward scattering (HG 0.9) over a floor",
                {"range": [0.0, 1.0], "sigma": 0.8, "kappa": 0.2, "phase": "hg:0.9",
                 "surfaces": ["floor.obj"]}),
    "colour": ("cylinder.vtu", "the gradient with the viridis colour map",
               {"range": [0.0, 2.0], "sigma": 1.6, "kappa": 0.4, "colormap": "viridis"}),
    "post": (str(PUBLIC / "post.vtk"), "real CFD: pressure on 8,750 tets (VTK's LOX post)", {}),
    "quadratic": (str(PUBLIC / "CylinderQuadratic.vtk"),
                  "real FE: pipe-flow pressure on 1,522 quadratic tets",
                  {"array": "pressure@point"}),
}


def gmsh_volume(kind, size, value):
    """Tets of a gmsh solid (`kind`) of mesh size `size`, with point values value(x, y, z)."""
    import gmsh
    import numpy as np

    gmsh.initialize()
    gmsh.option.setNumber("General.Verbosity", 0)
    gmsh.option.setNumber("Mesh.RandomSeed", 1)
    occ = gmsh.model.occ
    if kind == "box":
        occ.addBox(-1, -1, -1, 2, 2, 2)
    elif kind == "ball":
        occ.addSphere(0, 0, 0, 1.0)
    elif kind == "cylinder":
        occ.addCylinder(0, 0, -1, 0, 0, 2, 0.6)
    elif kind == "slab":
        occ.addBox(-1, -1, -0.1, 2, 2, 0.2)
    occ.synchronize()
    gmsh.option.setNumber("Mesh.MeshSizeMax", size)
    gmsh.model.mesh.generate(3)
    _, coords, _ = gmsh.model.mesh.getNodes()
    points = coords.reshape(-1, 3)
    types, _, nodes = gmsh.model.mesh.getElements(3)
    tets = nodes[list(types).index(4)].reshape(-1, 4).astype(np.int64) - 1
    gmsh.finalize()
    used = np.unique(tets)
    renumber = -np.ones(len(points), np.int64)
    renumber[used] = np.arange(len(used))
    points, tets = points[used], renumber[tets]
    return points, tets, value(points[:, 0], points[:, 1], points[:, 2])


def write_floor(path):
    """A 8 m square floor 0.3 m below the unit ball, two triangles."""
    z = -1.3
    path.write_text(
        "# floor under the reference ball\n"
        f"v -4 -4 {z}\nv 4 -4 {z}\nv 4 4 {z}\nv -4 4 {z}\n"
        "f 1 2 3\nf 1 3 4\n"
    )


def toml_value(v):
    if isinstance(v, str):
        return '"' + v + '"'
    if isinstance(v, list):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    return repr(float(v)) if isinstance(v, float) else str(v)


def make(out):
    import meshio
    import numpy as np

    out.mkdir(parents=True, exist_ok=True)
    ones = lambda x, y, z: np.ones_like(x)
    meshes = {
        "box.vtu": ("box", 0.11, ones),
        "ball.vtu": ("ball", 0.1, ones),
        "cylinder.vtu": ("cylinder", 0.07, lambda x, y, z: z + 1.0),
        "slab.vtu": ("slab", 0.06, ones),
        "front.vtu": ("box", 0.11, lambda x, y, z: 0.5 * (1 + np.tanh((x - 0.2) / 0.02))),
    }
    for name, (kind, size, value) in meshes.items():
        points, tets, values = gmsh_volume(kind, size, value)
        meshio.write(out / name, meshio.Mesh(points, [("tetra", tets)],
                                             point_data={"value": values}))
        print(f"{name}: {len(points)} nodes, {len(tets)} tets")
    write_floor(out / "floor.obj")
    for name, (mesh, what, entries) in SCENES.items():
        lines = [f"# {what}", f"field = {toml_value(mesh)}"]
        for key, value in entries.items():
            lines.append(f"{key} = {toml_value(value)}")
        lines += ["colormap = \"none\"" if "colormap" not in entries else "",
                  f"size = [{SIZE.replace('x', ', ')}]", f"spp = {SPP}",
                  "", "[[lights]]", 'kind = "sun"', f"direction = {toml_value(SUN)}",
                  "irradiance = 1.0", ""]
        (out / f"{name}.toml").write_text("\n".join(l for l in lines if l is not None) + "\n")
    print(f"wrote {len(SCENES)} scenes in {out}")


def run(out, meshhaze, only, label, sweep):
    rows = []
    for name, (_, what, entries) in SCENES.items():
        if only and name not in only:
            continue
        scene = out / f"{name}.toml"
        work = out / name
        work.mkdir(exist_ok=True)
        reference = [work / "reference_a.exr", work / "reference_b.exr"]
        points = out / f"{name}-{label}"
        # The defaults (500,000 photons and the optical voxels chosen for them, with the
        # sweep if asked), then 4,000,000 photons as `--rays 4000000` sets them up (the
        # voxels chosen for that many).
        runs = [("", ["--sweep-rays", SWEEP_RAYS if sweep else "500000", "--sweep-spp", "16"]),
                ("-4M", ["--rays", "4000000", "--sweep-rays", "4000000", "--sweep-spp", "4"])]
        for suffix, extra in runs:
            args = [meshhaze, "converge", "--scene", str(scene), "--out-dir",
                    f"{points}{suffix}", "--split-noise", *extra]
            if all(r.exists() for r in reference):
                args += ["--reference", ",".join(map(str, reference))]
            else:
                args += ["--reference-spp", str(REFERENCE_SPP)]
            print(" ".join(args), flush=True)
            subprocess.run(args, check=True, cwd=out)
            if not all(r.exists() for r in reference):
                for r in reference:
                    shutil.copy(Path(f"{points}{suffix}") / r.name, r)
            with open(Path(f"{points}{suffix}") / "converge.csv") as f:
                for row in csv.DictReader(f):
                    if row["method"] != "twopass":
                        continue
                    rows.append({"scene": name, **row})
    with open(out / f"{label}.csv", "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0].keys()))
        writer.writeheader()
        writer.writerows(rows)
    lines = ["| scene | photons | optical | seconds | rel. RMSE | noise | bias | mean / reference |",
             "|---|---:|---|---:|---:|---:|---:|---:|"]
    pct = lambda v: f"{100 * float(v):.2f} %" if v not in ("", None) else ""
    for r in rows:
        lines.append(f"| {r['scene']} | {int(r['rays']):,} | {r['optical']} | {float(r['seconds']):.1f} | "
                     f"{pct(r['rel_rmse'])} | {pct(r['rel_noise'])} | {pct(r['rel_bias'])} | "
                     f"{float(r['mean_ratio']):.4f} |")
    (out / f"{label}.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("command", choices=["make", "run"])
    parser.add_argument("--out", type=Path, default=ROOT / "target" / "reference-set")
    parser.add_argument("--meshhaze", default=str(ROOT / "target" / "release" / "meshhaze"))
    parser.add_argument("--only", default="")
    parser.add_argument("--label", default="current")
    parser.add_argument("--sweep", action="store_true")
    a = parser.parse_args()
    if a.command == "make":
        make(a.out)
    else:
        run(a.out.resolve(), os.path.abspath(a.meshhaze),
            [n for n in a.only.split(",") if n], a.label, a.sweep)


if __name__ == "__main__":
    sys.exit(main())
