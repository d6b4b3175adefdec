#!/usr/bin/env bash
# All tests: rustfmt and clippy checks; Rust unit + integration tests (release-mode build: the
# physics tests integrate seconds of landing; then again with debug assertions), the C-ABI header check against fmpy's fmi2Functions.h, the fmpy harness
# on the packaged FMU, and the multi-platform FMU (scripts/cross: Linux x86-64 and aarch64 for
# glibc 2.17, Windows x64; built here, then checked natively, under qemu-aarch64 and under wine).
# Creates .venv with the pinned fmpy/pytest on first use; the cross build installs its tools.
# TOUCHDOWN_CROSS=0 skips the multi-platform part (from scratch it adds 30 to 45 minutes
# on this 2-core machine: README, Platforms).
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
cd "$root"
bash fmu-tests/setup.sh
# Habits (issue 10 item 6): formatting (rustfmt.toml) and clippy's lints as errors (the
# workspace's [workspace.lints] say which are off and why).
cargo fmt --all --check
cargo clippy --workspace --all-targets --release -- -D warnings
cargo test --workspace --release --all-targets
# The same tests once more in the test profile ([profile.test]: opt-level 2 with debug
# assertions and overflow checks on), so that the debug_asserts execute (about 6 minutes here).
cargo test --workspace --all-targets
bash fmu-tests/run.sh -q
# The envelope's Dask path against the CLI (needs the binary and the FMU built above).
"$root/.venv/bin/python" -m pytest "$root/python/tests" -q
if [ "${TOUCHDOWN_CROSS:-1}" != 0 ]; then
    bash scripts/cross/build.sh
    bash scripts/cross/check.sh
fi
