#!/bin/bash
# What colour costs: the same field rendered grey and with a colour map, and with two bands
# grey and coloured (bands change which values are haze, so coloured bands are compared with
# the same bands in grey); each pass's time from the run's report (--report) and the optical
# store's memory, three runs of each interleaved, medians printed. Usage, from the repository root:
#   tools/bench_colour.sh [BINARY] [FIELD ARGS...]
# (default: target/release/meshhaze on target/bench-data/dipole_L.vtk, which
# tools/gen_dipole.py --tets 1000000 makes; see docs/performance.md).
set -euo pipefail
BIN=${1:-target/release/meshhaze}
shift || true
if [ $# -eq 0 ]; then
    set -- target/bench-data/dipole_L.vtk --array E_magnitude --range 2,60 --rays 500000
fi
OUT=$(mktemp -d)
trap 'rm -rf "$OUT"' EXIT
declare -A OPTS=(
    [grey]=""
    [colormap]="--colormap viridis"
    [grey-bands]="--band 2,8 --band 15,60"
    [bands]="--band 2,8,#3060ff --band 15,60,#ff5020"
)
for run in 1 2 3; do
    for kind in grey colormap grey-bands bands; do
        # shellcheck disable=SC2086
        "$BIN" "$@" ${OPTS[$kind]} -q -o "$OUT/$kind.exr" --report "$OUT/$kind.$run.json"
    done
done
python3 - "$OUT" <<'PY'
import json, statistics, sys
out = sys.argv[1]
rows = {}
for kind in ["grey", "colormap", "grey-bands", "bands"]:
    reports = [json.load(open(f"{out}/{kind}.{run}.json")) for run in (1, 2, 3)]
    t = lambda key: statistics.median(r["timings"][key] for r in reports)
    rows[kind] = dict(
        pass1=t("pass1"), density=t("density_integrals"), conversion=t("radiance_conversion"),
        shadows=t("node_shadows"), pass2=t("pass2"),
        store=reports[0]["memory"]["illumination"] / 2**20,
    )
base = {"grey": "grey", "colormap": "grey", "grey-bands": "grey-bands", "bands": "grey-bands"}
print("| scene | pass 1 s | density integrals s | radiance conversion s | node shadows s | pass 2 s | optical store MiB |")
print("|---|---:|---:|---:|---:|---:|---:|")
for kind, r in rows.items():
    grey = rows[base[kind]]
    ratio = lambda k: "" if base[kind] == kind else f" ({r[k] / grey[k]:.2f}x)"
    print(f"| {kind} | {r['pass1']:.3f}{ratio('pass1')} | {r['density']:.3f}{ratio('density')} | "
          f"{r['conversion']:.3f}{ratio('conversion')} | {r['shadows']:.3f} | {r['pass2']:.3f}{ratio('pass2')} | "
          f"{r['store']:.1f}{ratio('store')} |")
PY
