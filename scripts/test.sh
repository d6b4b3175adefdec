#!/usr/bin/env bash
# All tests: Rust unit + integration tests (release-mode build: the physics tests integrate
# seconds of landing), the C-ABI header check against fmpy's fmi2Functions.h, the fmpy harness
# on the packaged FMU, and the multi-platform FMU (scripts/cross: Linux x86-64 and aarch64 for
# glibc 2.17, Windows x64; built here, then checked natively, under qemu-aarch64 and under wine).
# Creates .venv with the pinned fmpy/pytest on first use; the cross build installs its tools.
# TOUCHDOWN_CROSS=0 skips the multi-platform part (from scratch it adds 30 to 45 minutes
# on this 2-core machine: README, Platforms).
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
cd "$root"
bash fmu-tests/setup.sh
cargo test --workspace --release --all-targets
bash fmu-tests/run.sh -q
# The envelope's Dask path against the CLI (needs the binary and the FMU built above).
"$root/.venv/bin/python" -m pytest "$root/python/tests" -q
if [ "${TOUCHDOWN_CROSS:-1}" != 0 ]; then
    bash scripts/cross/build.sh
    bash scripts/cross/check.sh
fi
