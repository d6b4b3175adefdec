#!/usr/bin/env bash
# Build touchdown's FMI binary for three platforms and package ONE FMU with all of them:
#   binaries/linux64/touchdown.so        x86-64 Linux, glibc >= 2.17 (cargo-zigbuild, rustup's std)
#   binaries/aarch64-linux/touchdown.so  aarch64 Linux, glibc >= 2.17 (cargo-zigbuild, -Z build-std
#                                        with Debian's rustc 1.96 and its std source)
#   binaries/win64/touchdown.dll         Windows x64 (x86_64-pc-windows-gnu, -Z build-std, mingw-w64
#                                        linker, +crt-static: the GCC unwinder and winpthreads linked in)
# Output: target/cross/touchdown.fmu (and the binaries in target/cross/stage/). Release profile
# without debug info and symbols. The cargo artifacts (build-std's std too) stay in
# target/<triple>/, so a second run rebuilds nothing that did not change.
# Usage: bash scripts/cross/build.sh
set -euo pipefail
source "$(dirname "$0")/env.sh"
cd "$root"
# for the three cross builds only (exported, it would also rebuild target/release for the packager)
nodebug=(env CARGO_PROFILE_RELEASE_DEBUG=0 CARGO_PROFILE_RELEASE_STRIP=symbols)
stage="$cross/stage"
rm -rf "$stage"
mkdir -p "$stage/linux64" "$stage/aarch64-linux" "$stage/win64"
t0=$SECONDS

echo "== linux64: x86_64-unknown-linux-gnu.2.17 (cargo-zigbuild, $(cargo --version))"
PATH="$venv/bin:$PATH" "${nodebug[@]}" cargo-zigbuild build --release -p touchdown --lib --target x86_64-unknown-linux-gnu.2.17
cp target/x86_64-unknown-linux-gnu/release/libtouchdown.so "$stage/linux64/touchdown.so"
t1=$SECONDS

echo "== aarch64-linux: aarch64-unknown-linux-gnu.2.17 (cargo-zigbuild, -Z build-std, $(/usr/bin/rustc --version))"
PATH="$venv/bin:/usr/bin:$PATH" RUSTC=/usr/bin/rustc RUSTC_BOOTSTRAP=1 \
    "${nodebug[@]}" cargo-zigbuild build --release -p touchdown --lib --target aarch64-unknown-linux-gnu.2.17 \
    -Z build-std=std,panic_unwind
cp target/aarch64-unknown-linux-gnu/release/libtouchdown.so "$stage/aarch64-linux/touchdown.so"
t2=$SECONDS

echo "== win64: x86_64-pc-windows-gnu (-Z build-std, $(x86_64-w64-mingw32-gcc --version | head -1))"
"${nodebug[@]}" RUSTC=/usr/bin/rustc RUSTC_BOOTSTRAP=1 \
    CARGO_TARGET_X86_64_PC_WINDOWS_GNU_LINKER=x86_64-w64-mingw32-gcc \
    CARGO_TARGET_X86_64_PC_WINDOWS_GNU_RUSTFLAGS="-C target-feature=+crt-static" \
    /usr/bin/cargo build --release -p touchdown --lib --target x86_64-pc-windows-gnu -Z build-std=std,panic_unwind
cp target/x86_64-pc-windows-gnu/release/touchdown.dll "$stage/win64/touchdown.dll"
t3=$SECONDS

echo "== package target/cross/touchdown.fmu"
cargo build --release --quiet --workspace --bin touchdown  # the packager (touchdown package), one feature set
./target/release/touchdown package --out "$cross/touchdown.fmu" \
    --binary "linux64=$stage/linux64/touchdown.so" \
    --binary "aarch64-linux=$stage/aarch64-linux/touchdown.so" \
    --binary "win64=$stage/win64/touchdown.dll"
t4=$SECONDS
ls -l "$stage"/*/touchdown.* "$cross/touchdown.fmu"
echo "cross build times (s): linux64 $((t1 - t0)), aarch64-linux $((t2 - t1)), win64 $((t3 - t2)), package $((t4 - t3)), total $((t4 - t0))"
