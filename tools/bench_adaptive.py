#!/usr/bin/env python3
"""Times adaptive sampling (--adaptive TOL) against the full render, and measures its error.

    python3 tools/bench_adaptive.py [--rounds 3] [--tol 0.02,0.05] [--spp 1] [--name NAME] -- ARGS...

ARGS are meshhaze's field, surfaces and options for one scene (e.g. `--scene
scenes/benchmark.toml`), without --spp (this script's own option). Pass 1 runs once (--save-illumination); then each round renders the
same view from that illumination without --adaptive and with each TOL, alternating, in new
processes. Prints one markdown row per setting: the median pass 2 (the report's
timings.pass2) and whole process, the camera rays, the refined and the interpolated pixels,
and the
difference from the full render (relative RMSE over all pixels and channels, the worst
pixel relative to max(its value, 1 % of the image's mean), the share of pixels more than 1 %
off). Needs numpy and OpenEXR (tools/requirements.txt) and the release binary.
"""

import argparse
import json
import pathlib
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np
import OpenEXR

ROOT = pathlib.Path(__file__).resolve().parents[1]


def read_exr(path):
    channels = OpenEXR.File(str(path)).channels()
    if "RGB" in channels:
        return np.asarray(channels["RGB"].pixels, dtype=np.float64)
    return np.stack([np.asarray(channels[c].pixels, dtype=np.float64) for c in "RGB"], -1)


def difference(image, full):
    d = image - full
    scale = np.sqrt((full**2).mean())
    if scale == 0.0:
        sys.exit("the full render is black: no relative difference to take")
    rmse = np.sqrt((d**2).mean()) / scale
    relative = np.abs(d) / np.maximum(full, 0.01 * full.mean())
    return rmse, relative.max(), (relative.max(-1) > 0.01).mean()


def run(cmd):
    start = time.perf_counter()
    done = subprocess.run(cmd, capture_output=True, text=True)
    if done.returncode != 0:
        sys.exit(f"failed ({done.returncode}): {' '.join(cmd)}\n{done.stderr}")
    return time.perf_counter() - start


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--tol", default="0.02,0.05", help="tolerances, comma-separated")
    parser.add_argument("--spp", type=int, default=1)
    parser.add_argument("--name", default=None, help="the scene's name in the table")
    parser.add_argument("--meshhaze", default=str(ROOT / "target/release/meshhaze"))
    parser.add_argument("args", nargs="+", help="meshhaze's field, surfaces and options")
    opts = parser.parse_args()
    if "--spp" in opts.args:
        parser.error("give --spp to this script, before --, not in ARGS")
    tols = [float(t) for t in opts.tol.split(",")]
    name = opts.name or " ".join(opts.args)
    base = [opts.meshhaze, *opts.args, "--spp", str(opts.spp), "-q"]
    with tempfile.TemporaryDirectory() as tmp:
        tmp = pathlib.Path(tmp)
        illumination = tmp / "scene.mhi"
        run(base + ["--save-illumination", str(illumination), "-o", str(tmp / "first.exr")])
        settings = [None, *tols]
        rows = {s: {"pass2": [], "wall": [], "rays": 0, "refined": 0, "interpolated": 0,
                    "error": None}
                for s in settings}
        for round_ in range(opts.rounds):
            for s in settings:
                out, report = tmp / f"{s}.exr", tmp / f"{s}.json"
                extra = [] if s is None else ["--adaptive", str(s)]
                wall = run(base + ["--illumination", str(illumination), *extra,
                                   "-o", str(out), "--report", str(report)])
                r = json.loads(report.read_text())
                row = rows[s]
                row["pass2"].append(r["timings"]["pass2"])
                row["wall"].append(wall)
                row["rays"] = r["pass2"]["camera_rays"]
                row["refined"] = r["pass2"].get("refined_pixels", 0)
                row["interpolated"] = r["pass2"].get("interpolated_pixels", 0)
            full = read_exr(tmp / "None.exr")
            for s in tols:
                rows[s]["error"] = difference(read_exr(tmp / f"{s}.exr"), full)
        print(f"{name}, {opts.spp} spp, {opts.rounds} rounds (medians; ranges in brackets)")
        print("| setting | pass 2 (s) | whole process (s) | camera rays | refined pixels "
              "| interpolated pixels | rel. RMSE from the full render | worst pixel "
              "| pixels > 1 % off |")
        print("| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |")
        for s in settings:
            row = rows[s]
            p2, wall = row["pass2"], row["wall"]
            cells = [
                "full" if s is None else f"--adaptive {s}",
                f"{statistics.median(p2):.3f} [{min(p2):.3f}-{max(p2):.3f}]",
                f"{statistics.median(wall):.3f}",
                f"{row['rays']:,}",
                f"{row['refined']:,}",
                f"{row['interpolated']:,}",
            ]
            if row["error"] is None:
                cells += ["", "", ""]
            else:
                rmse, worst, over = row["error"]
                cells += [f"{100 * rmse:.4f} %", f"{100 * worst:.2f} %", f"{100 * over:.3f} %"]
            print("| " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
