#!/usr/bin/env bash
# Build the release cdylib, package target/fmu/touchdown.fmu and run the fmpy harness.
# Extra arguments go to pytest (e.g. -k state, -m "not physics").
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
cd "$root"
bash fmu-tests/setup.sh
cargo build --release --workspace  # same package set as scripts/test.sh: no feature-set rebuild
./target/release/touchdown package  # target/fmu/touchdown.fmu (the CLI packages; the FMU links no zip)
exec "$root/.venv/bin/python" -m pytest "$root/fmu-tests" "$@"
