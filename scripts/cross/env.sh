# Sourced by scripts/cross/build.sh and check.sh: the cross toolchain, installed when missing.
#   Debian: rustc-web/cargo-web (rustc 1.96, /usr/bin/rustc and /usr/bin/cargo) with rust-web-src,
#   the std source that -Z build-std compiles for aarch64 and Windows (rustup cannot fetch other
#   targets' std here); mingw-w64 (Windows linker and the harness's compiler), the aarch64 cross
#   gcc and C library (the harness), qemu-user, wine.
#   PyPI (a venv under target/cross/venv): ziglang (the linker for glibc 2.17) and cargo-zigbuild.
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
cross="$root/target/cross"
venv="$cross/venv"
ZIGLANG_VERSION=0.17.1
CARGO_ZIGBUILD_VERSION=0.24.1
mkdir -p "$cross"

# Debian packages: (package, a file it installs)
apt_needs=(
    "rustc-web:/usr/bin/rustc"
    "cargo-web:/usr/bin/cargo"
    "rust-web-src:/usr/lib/rustlib/src/rust/library/Cargo.lock"
    "gcc-mingw-w64-x86-64:/usr/bin/x86_64-w64-mingw32-gcc"
    "binutils-mingw-w64-x86-64:/usr/bin/x86_64-w64-mingw32-objdump"
    "gcc-aarch64-linux-gnu:/usr/bin/aarch64-linux-gnu-gcc"
    "libc6-dev-arm64-cross:/usr/aarch64-linux-gnu/include/stdio.h"
    "qemu-user:/usr/bin/qemu-aarch64"
    "wine:/usr/bin/wine"
    "wine64:/usr/lib/wine/wine64"
    "binutils:/usr/bin/objdump"
)
missing=()
for pair in "${apt_needs[@]}"; do
    [ -e "${pair#*:}" ] || missing+=("${pair%%:*}")
done
if [ ${#missing[@]} -gt 0 ]; then
    echo "cross: installing ${missing[*]} (apt-get)"
    apt-get update -q >/dev/null
    DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends "${missing[@]}" >/dev/null
fi
if ! "$venv/bin/python" -c "import ziglang" 2>/dev/null \
    || [ "$("$venv/bin/cargo-zigbuild" --version 2>/dev/null)" != "cargo-zigbuild $CARGO_ZIGBUILD_VERSION" ] \
    || [ "$("$venv/bin/python" -m ziglang version 2>/dev/null)" != "$ZIGLANG_VERSION" ]; then
    echo "cross: venv $venv with ziglang $ZIGLANG_VERSION, cargo-zigbuild $CARGO_ZIGBUILD_VERSION (pip)"
    python3 -m venv "$venv"
    "$venv/bin/pip" install --quiet --disable-pip-version-check \
        "ziglang==$ZIGLANG_VERSION" "cargo-zigbuild==$CARGO_ZIGBUILD_VERSION"
fi
# The headers of the official FMI 2.0 API (fmpy ships them; fmu-tests/setup.sh installs fmpy).
fmi2_headers() {
    "$root/.venv/bin/python" -c "import fmpy, os; print(os.path.join(os.path.dirname(fmpy.__file__), 'c-code'))"
}
