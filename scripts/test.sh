#!/usr/bin/env bash
# All tests: Rust unit + integration tests (release-mode build: the physics tests integrate
# seconds of landing), the C-ABI header check against fmpy's fmi2Functions.h, and the fmpy harness
# on the packaged FMU. Creates .venv with the pinned fmpy/pytest on first use.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
cd "$root"
bash fmu-tests/setup.sh
cargo test --workspace --release --all-targets
bash fmu-tests/run.sh -q
# The envelope's Dask path against the CLI (needs the binary and the FMU built above).
"$root/.venv/bin/python" -m pytest "$root/python/tests" -q
