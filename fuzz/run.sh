#!/usr/bin/env bash
# Runs every reader fuzz target for a bounded time (default 60 s each), its corpus seeded
# from tests/data, and stops at the first crash (libFuzzer writes it to fuzz/artifacts/).
# Needs a nightly toolchain and cargo-fuzz: `cargo install cargo-fuzz --locked`.
# Usage: fuzz/run.sh [SECONDS] [TARGET...]
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-60}
shift || true
targets=("$@")
if [ ${#targets[@]} -eq 0 ]; then
  targets=(vtk_legacy vtu gmsh tetgen samples grids)
fi

seed() { # seed TARGET FILES...
  local dir=fuzz/corpus/$1
  shift
  mkdir -p "$dir"
  for f in "$@"; do
    [ -f "$f" ] && cp "$f" "$dir/$(basename "$f")"
  done
}
shopt -s nullglob globstar
seed vtk_legacy tests/data/**/*.vtk
seed vtu tests/data/**/*.vtu
seed gmsh tests/data/**/*.msh
seed samples tests/data/**/*.csv tests/data/**/*.tsv tests/data/**/*.xyz
seed grids tests/data/grids/*
# TetGen: a .node and its .ele joined by a NUL byte (the target's input format).
mkdir -p fuzz/corpus/tetgen
for node in tests/data/*.node; do
  ele=${node%.node}.ele
  out=fuzz/corpus/tetgen/$(basename "${node%.node}")
  cat "$node" > "$out"
  if [ -f "$ele" ]; then printf '\0' >> "$out"; cat "$ele" >> "$out"; fi
done

for target in "${targets[@]}"; do
  echo "== fuzz $target for ${seconds} s"
  cargo +nightly fuzz run -O "$target" "fuzz/corpus/$target" -- \
    -max_total_time="$seconds" -max_len=65536 -timeout=10 -rss_limit_mb=4096 -print_final_stats=1
done
