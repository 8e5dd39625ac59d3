#!/usr/bin/env bash
# Runs every reader fuzz target for a bounded time (default 60 s each) on the machine's
# stable toolchain, each corpus seeded from tests/data and fuzz/seeds, and stops at the
# first crash (libFuzzer writes it to fuzz/artifacts/TARGET/).
#
# cargo-fuzz asks rustc for flags of nightly's (-Z); RUSTC_BOOTSTRAP=1 lets the stable
# compiler take them. No sanitizer (-s none: AddressSanitizer needs nightly's std), but
# debug assertions and overflow checks on (--debug-assertions), optimised (-O).
# Needs cargo-fuzz once: `cargo install cargo-fuzz --locked`, and a C++ compiler (libFuzzer
# is built from source by libfuzzer-sys).
# Usage: fuzz/run.sh [SECONDS] [TARGET...]
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-60}
shift || true
targets=("$@")
if [ ${#targets[@]} -eq 0 ]; then
  targets=(vtk_legacy vtu gmsh tetgen samples grids surfaces collections)
fi
export RUSTC_BOOTSTRAP=1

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
seed samples fuzz/seeds/samples/*
seed grids tests/data/grids/*.vti tests/data/grids/*.nrrd tests/data/grids/*.nhdr
seed surfaces fuzz/seeds/surfaces/*
seed collections fuzz/seeds/collections/* tests/data/**/*.pvd tests/data/**/*.pvtu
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
  (cd fuzz && cargo fuzz run --sanitizer none --debug-assertions -O "$target" "corpus/$target" -- \
    -max_total_time="$seconds" -max_len=65536 -timeout=10 -rss_limit_mb=4096 -print_final_stats=1)
done
