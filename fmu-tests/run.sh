#!/usr/bin/env bash
# Build the release cdylibs, package target/fmu/touchdown.fmu and deckmotion.fmu and run the fmpy harness.
# Extra arguments go to pytest (e.g. -k state, -m "not physics").
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
cd "$root"
bash fmu-tests/setup.sh
cargo build --release --workspace  # same package set as scripts/test.sh: no feature-set rebuild
./target/release/touchdown package  # target/fmu/touchdown.fmu (the CLI packages; the FMU links no zip)
# target/fmu/deckmotion.fmu (crates/deckmotion-fmu) and the oracle of test_deckmotion.py
./target/release/touchdown package --table crates/deckmotion/variables.toml \
    --doc crates/deckmotion-fmu/documentation.html --binary linux64=target/release/libdeckmotion.so
cargo build --release -p deckmotion-fmu --example deck_samples
exec "$root/.venv/bin/python" -m pytest "$root/fmu-tests" "$@"
