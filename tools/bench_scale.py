#!/usr/bin/env python3
"""Big meshes on one process and on MPI ranks (issue 36): load time, memory per rank,
pass 1 and pass 2, and whether every rank count wrote the same image.

For each mesh (made by tools/gen_dipole.py --lattice when missing; none is committed), a
dense render (no value window: the data range, so every tet carries haze; --sigma 8
--kappa 2 --phase hg:0.6, the benchmark camera's default framing) runs once without mpirun
and then under `mpirun -np N` for each N of --ranks, each writing an EXR and a JSON report.
The table gives, per run, the report's load, index, pass 1 and pass 2 seconds (rank 0's),
each rank's peak resident memory, pass-1, node-shadow and pass-2 seconds, the whole process's wall
time, and whether the EXR is byte for byte the one of the run without mpirun.

The binary must be built with MPI: cargo build --release --features mpi.

Usage (from the repository root):
    python3 tools/bench_scale.py --tets 10000000 --ranks 1,2,4
    python3 tools/bench_scale.py --tets 50000000 --ranks 1,2 [--rays 200000] [--size 256x256]
"""

import argparse
import json
import os
import subprocess
import sys
import time

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def parse_args():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--tets", type=int, required=True, help="target tet count of the lattice mesh")
    ap.add_argument("--ranks", default="1,2", help="MPI rank counts to run, besides the run without mpirun")
    ap.add_argument("--rays", type=int, default=200_000, help="pass 1 photons (default 200,000)")
    ap.add_argument("--size", default="256x256", help="image size WxH (default 256x256)")
    ap.add_argument("--threads", type=int, default=0,
                    help="threads per rank (default: the cores divided among the ranks, at least 1)")
    ap.add_argument("--meshhaze", default=os.path.join(REPO, "target", "release", "meshhaze"))
    ap.add_argument("--out-dir", default=os.path.join(REPO, "target", "bench-data", "scale"))
    return ap.parse_args()


def mesh_for(tets):
    """The lattice mesh of about `tets` tets, made by tools/gen_dipole.py when missing."""
    path = os.path.join(REPO, "target", "bench-data", f"dipole_lattice_{tets}.vtk")
    if not os.path.exists(path):
        os.makedirs(os.path.dirname(path), exist_ok=True)
        subprocess.run([sys.executable, os.path.join(REPO, "tools", "gen_dipole.py"), "--lattice",
                        "--tets", str(tets), "-o", path], check=True)
    return path


def main():
    args = parse_args()
    os.makedirs(args.out_dir, exist_ok=True)
    mesh = mesh_for(args.tets)
    cores = os.cpu_count() or 1
    print(f"mesh {mesh} ({os.path.getsize(mesh) / 2**20:.0f} MiB), {args.rays} photons, "
          f"{args.size}, {cores} cores")
    base = [mesh, "--array", "E_magnitude", "--sigma", "8", "--kappa", "2", "--phase", "hg:0.6",
            "--rays", str(args.rays), "--size", args.size, "-q"]
    runs = [None] + [int(n) for n in args.ranks.split(",")]
    reference = None
    rows = []
    for ranks in runs:
        name = "alone" if ranks is None else f"np{ranks}"
        image = os.path.join(args.out_dir, f"{name}.exr")
        report_path = os.path.join(args.out_dir, f"{name}.json")
        threads = args.threads or max(1, cores // (ranks or 1))
        command = [args.meshhaze, *base, "--threads", str(threads), "-o", image,
                   "--report", report_path]
        if ranks is not None:
            command = ["mpirun", "--allow-run-as-root", "--oversubscribe", "-np", str(ranks),
                       *command]
        start = time.perf_counter()
        subprocess.run(command, check=True)
        wall = time.perf_counter() - start
        report = json.load(open(report_path))
        data = open(image, "rb").read()
        if reference is None:
            reference = data
        t = report["timings"]
        per_rank = report.get("ranks") or [{
            "rank": 0, "pass1_seconds": t["pass1"], "node_shadows_seconds": t["node_shadows"],
            "pass2_seconds": t["pass2"], "peak_resident": report["memory"]["peak_resident"]}]
        rows.append((name, threads, wall, t, per_rank, data == reference,
                     report["pass1"]["tet_crossings"], report["field"]["cells"]))
    print()
    print("| run | threads/rank | wall s | load s | index s | pass 1 s | node shadows s | pass 2 s "
          "| per rank: peak GB, pass 1 s, shadows s, pass 2 s | same EXR |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for name, threads, wall, t, per_rank, same, crossings, cells in rows:
        ranks_text = "; ".join(
            f"{(r['peak_resident'] or 0) / 1e9:.2f}, {r['pass1_seconds']:.1f}, "
            f"{r['node_shadows_seconds']:.1f}, {r['pass2_seconds']:.1f}"
            for r in per_rank)
        print(f"| {name} | {threads} | {wall:.1f} | {t['load']:.1f} | {t['index']:.2f} | "
              f"{t['pass1']:.1f} | {t['node_shadows']:.1f} | {t['pass2']:.1f} | {ranks_text} | "
              f"{'yes' if same else 'NO'} |")
    print(f"\n{rows[0][7]} tets; pass 1: {rows[0][6]} tet crossings")


if __name__ == "__main__":
    main()
