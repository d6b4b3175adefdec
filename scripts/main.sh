#!/usr/bin/env bash
# The main job: build and package touchdown.fmu, then simulate the paper's reference cases with the
# embedded default vehicle, writing CSVs, summary.md and the paper's figures to out/.
# Usage: bash scripts/main.sh [OUT_DIR]
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
cd "$root"
out="${1:-out}"
cargo build --release --workspace  # the FMU cdylib and the touchdown CLI (one feature set: no rebuilds between scripts)
./target/release/touchdown package  # target/fmu/touchdown.fmu
# Each case with its own model (case 1 rigid, 2-6 flexible) plus the N = 1/3/10 mode study of case 2.
./target/release/touchdown cases --out-dir "$out"
echo "FMU: target/fmu/touchdown.fmu   results: $out/"
