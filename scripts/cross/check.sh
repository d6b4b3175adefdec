#!/usr/bin/env bash
# Checks of the multi-platform FMU (scripts/cross/build.sh), on the binaries inside it:
#  1. Linux binaries: no GLIBC_ symbol version above 2.17 (objdump -T); needed libraries only the C
#     library's (no libgcc_s); DF_1_NODELETE set (see build.rs).
#  2. every platform exports exactly the 34 FMI 2.0 co-simulation functions (nm -D; the DLL's
#     export table from x86_64-w64-mingw32-objdump -p); the DLL imports only Windows system DLLs.
#  3. the C harness (fmu-tests/cross/harness.c), built for each platform, runs case 4 rigid for 2 s
#     at 1 ms with FMU state get/set and serialize/deserialize (a re-run from a deserialized state
#     repeats bit for bit) natively (linux64), under qemu-aarch64 and under wine; compare.py compares
#     aarch64 and win64 with linux64: 10 ms from the same (linux64-serialized) states to 1e-9
#     relative, the whole 2 s to 1e-3 (see below why not 1e-9).
#  4. a panic provoked inside an export is caught on every platform: fmi2Fatal, the host survives.
#  5. load / run / unload in one process: 2000 times natively (main thread; a thread per load that
#     exits after the unload; the same with a glibc-2.17-like thread-local destructor registry,
#     HARNESS_TLS_NO_PIN=1) and under wine (UNLOAD_WINE), from the main thread and with threads;
#     200 times (UNLOAD_EMULATED) under qemu (0.3 s an iteration there).
# Usage: bash scripts/cross/check.sh [FMU]   (default target/cross/touchdown.fmu)
set -euo pipefail
source "$(dirname "$0")/env.sh"
cd "$root"
fmu="${1:-$cross/touchdown.fmu}"
unload_native="${UNLOAD_NATIVE:-2000}"
unload_emulated="${UNLOAD_EMULATED:-200}"
# The DLL pins itself at its first fmi2Instantiate (crates/fmi2 pin_module): before, every reload
# took a new Windows TLS index for Rust's thread-locals, and 2000 reloads aborted the process
# ("fatal runtime error: out of TLS indexes").
unload_wine="${UNLOAD_WINE:-2000}"
bash fmu-tests/setup.sh >/dev/null
headers="$(fmi2_headers)"
work="$cross/check"
rm -rf "$work"
mkdir -p "$work/fmu"
(cd "$work/fmu" && python3 -m zipfile -e "$fmu" .)
lin="$work/fmu/binaries/linux64/touchdown.so"
arm="$work/fmu/binaries/aarch64-linux/touchdown.so"
win="$work/fmu/binaries/win64/touchdown.dll"
failed=0
pass=0
ok() { echo "ok   $*"; pass=$((pass + 1)); }
bad() { echo "FAIL $*"; failed=$((failed + 1)); }
for f in "$lin" "$arm" "$win"; do
    [ -f "$f" ] || { echo "FAIL ${f#"$work/fmu/"} is not in $fmu"; exit 1; }
done

fmi2=(fmi2GetTypesPlatform fmi2GetVersion fmi2SetDebugLogging fmi2Instantiate fmi2FreeInstance
      fmi2SetupExperiment fmi2EnterInitializationMode fmi2ExitInitializationMode fmi2Terminate fmi2Reset
      fmi2GetReal fmi2GetInteger fmi2GetBoolean fmi2GetString fmi2SetReal fmi2SetInteger fmi2SetBoolean
      fmi2SetString fmi2GetFMUstate fmi2SetFMUstate fmi2FreeFMUstate fmi2SerializedFMUstateSize
      fmi2SerializeFMUstate fmi2DeSerializeFMUstate fmi2GetDirectionalDerivative
      fmi2SetRealInputDerivatives fmi2GetRealOutputDerivatives fmi2DoStep fmi2CancelStep fmi2GetStatus
      fmi2GetRealStatus fmi2GetIntegerStatus fmi2GetBooleanStatus fmi2GetStringStatus)
expected="$(printf '%s\n' "${fmi2[@]}" | sort)"
check_exports() { # label, sorted list of exported names
    if [ "$2" = "$expected" ]; then
        ok "$1 exports exactly the $(echo "$2" | wc -l) FMI 2.0 functions"
    else
        bad "$1 exports differ from the 34 FMI 2.0 functions:"
        diff <(echo "$expected") <(echo "$2") | sed 's/^/     /' || true
    fi
}

echo "== 0. fmpy on the multi-platform FMU: validate_fmu, contents, documentation"
if TOUCHDOWN_FMU="$fmu" "$root/.venv/bin/python" -m pytest -q -p no:cacheprovider "$root/fmu-tests/test_validate.py" >"$work/pytest.txt" 2>&1; then
    ok "fmpy: $(tail -1 "$work/pytest.txt")"
else
    bad "fmpy: test_validate.py on $fmu"; tail -15 "$work/pytest.txt" | sed 's/^/     /'
fi

echo "== 1-2. binaries"
for pair in "linux64:$lin:nm" "aarch64-linux:$arm:aarch64-linux-gnu-nm"; do
    IFS=: read -r label so nmtool <<<"$pair"
    vmax="$(objdump -T "$so" | grep -o 'GLIBC_[0-9][0-9.]*' | sed 's/GLIBC_//' | sort -uV | tail -1)"
    if [ -n "$vmax" ] && [ "$(printf '%s\n2.17\n' "$vmax" | sort -V | tail -1)" = "2.17" ]; then
        ok "$label: highest GLIBC symbol version $vmax (<= 2.17)"
    else
        bad "$label: highest GLIBC symbol version ${vmax:-none} (> 2.17)"
    fi
    needed="$(objdump -p "$so" | awk '/NEEDED/ {print $2}' | sort | tr '\n' ' ')"
    extra="$(objdump -p "$so" | awk '/NEEDED/ {print $2}' | grep -Ev '^(libc|libm|libpthread|libdl|librt|ld-linux-x86-64|ld-linux-aarch64)\.so\.[0-9]+$' || true)"
    if [ -z "$extra" ]; then ok "$label: needs only $needed"; else bad "$label: needs $extra (beyond the C library)"; fi
    if readelf -d "$so" | grep -q 'FLAGS_1.*NODELETE'; then ok "$label: DF_1_NODELETE"; else bad "$label: no DF_1_NODELETE"; fi
    check_exports "$label" "$("$nmtool" -D --defined-only "$so" | awk '{print $3}' | sort)"
done
objdump_w="$(x86_64-w64-mingw32-objdump -p "$win")"
check_exports "win64" "$(echo "$objdump_w" | awk '/\[Ordinal\/Name Pointer\] Table/ {t=1; next} t && /^[ \t]*\[ *[0-9]+\]/ {print $NF; next} t {t=0}' | sort)"
# Windows' own DLLs, all present on Windows 10 and later: the Win32 API (KERNEL32, ADVAPI32,
# USERENV, WS2_32: std links them), ntdll (std's NtCreateFile etc.), bcryptprimitives (std's
# ProcessPrng), the WaitOnAddress API set, and msvcrt.dll, the C runtime every mingw-w64 (msvcrt
# flavour) binary uses, a part of Windows since Windows 2000.
dlls="$(echo "$objdump_w" | awk '/DLL Name:/ {print $3}' | sort -uf | tr '\n' ' ')"
extra="$(echo "$objdump_w" | awk '/DLL Name:/ {print $3}' | grep -Eiv '^(kernel32|ntdll|msvcrt|advapi32|userenv|ws2_32|bcryptprimitives|api-ms-win-core-synch-l1-2-0)\.dll$' || true)"
if [ -z "$extra" ]; then ok "win64: imports only Windows system DLLs: $dlls"; else bad "win64: imports $(echo $extra) beyond Windows' own DLLs"; fi

echo "== 3. C harness: case 4 rigid, 2 s at 1 ms, state get/set/serialize/deserialize"
src="$root/fmu-tests/cross/harness.c"
cflags=(-O1 -std=c99 -Wall -Wextra -Werror -I"$headers")
gcc "${cflags[@]}" "$src" -o "$work/harness-linux64" -rdynamic -ldl -lpthread
aarch64-linux-gnu-gcc "${cflags[@]}" "$src" -o "$work/harness-aarch64" -rdynamic -ldl -lpthread
x86_64-w64-mingw32-gcc "${cflags[@]}" "$src" -o "$work/harness-win64.exe" -static-libgcc
# wine 8.0 lacks bcryptprimitives.dll (Windows 10 has it): a stand-in next to the harness
x86_64-w64-mingw32-gcc "${cflags[@]}" -shared "$root/fmu-tests/cross/bcryptprimitives_shim.c" \
    -o "$work/bcryptprimitives.dll" -ladvapi32 -static-libgcc
python3 scripts/cross/harness_config.py "$fmu" "$work/config.txt" >/dev/null
export RUST_BACKTRACE=0 WINEPREFIX="$cross/wineprefix" WINEDEBUG=-all WINEDLLOVERRIDES="mscoree,mshtml="
wine_server() { # [kill]: (re)start this prefix's wineserver, persistent until killed
    [ "${1:-}" = kill ] && { wineserver -k 2>/dev/null || true; }
    # (a persistent server left by an interrupted earlier check would never exit: killed)
    timeout 60 wineserver -w 2>/dev/null || { wineserver -k 2>/dev/null || true; }
    wineserver -p
}
uri_unix="file://$work/fmu/resources"
uri_win="file:///$(winepath -w "$work/fmu/resources" 2>/dev/null | tr '\\' '/')"
winlib="$(winepath -w "$win" 2>/dev/null)"
wincfg="$(winepath -w "$work/config.txt" 2>/dev/null)"
# (after the first wine commands: they create the prefix on a fresh clone, and wineserver needs
# it; -w waits for that server to finish and exit)
wine_server
trap 'wineserver -k 2>/dev/null || true' EXIT
h_lin() { "$work/harness-linux64" "$1" "$work/config.txt" "$lin" "$uri_unix" "${@:2}"; }
h_arm() { qemu-aarch64 -L /usr/aarch64-linux-gnu "$work/harness-aarch64" "$1" "$work/config.txt" "$arm" "$uri_unix" "${@:2}"; }
# One wineserver for the whole check (persistent until the trap kills it): a CI run once failed
# with "wine client error:0: recvmsg: Connection reset by peer" from wine itself, before the
# harness printed anything, as a server shut down between two wine processes (6 of 6 local
# repeats of that run passed). If wine's client still loses its server, the run is repeated once
# and says so; a failure of the harness itself is never repeated.
h_win_once() { (cd "$work" && wine harness-win64.exe "$1" "$wincfg" "$winlib" "$uri_win" "${@:2}" </dev/null); }
h_win() {
    local err="$work/h_win.err" rc=0
    h_win_once "$@" 2>"$err" || rc=$?
    if [ "$rc" -ne 0 ] && grep -q '^wine client error' "$err"; then
        echo "note wine lost its server ($(grep -m1 '^wine client error' "$err")): run repeated once" >&2
        wine_server kill
        rc=0
        h_win_once "$@" 2>"$err" || rc=$?
    fi
    cat "$err" >&2
    return "$rc"
}
run() { # label, command...: runs it, prints its stdout and time, counts pass/fail
    local label="$1" t=$SECONDS out
    shift
    if out="$("$@" 2>"$work/$label.err")"; then
        ok "$label ($((SECONDS - t)) s): $out"
        grep '^note wine' "$work/$label.err" || true
    else
        bad "$label (exit $?): $out"
        tail -5 "$work/$label.err" | sed 's/^/     /'
    fi
}
# the reference: linux64, which also serializes its state every 0.2 s for the replays
run run-linux64 h_lin run "$work/out-linux64.txt" "$work/states.bin"
run run-aarch64 h_arm run "$work/out-aarch64.txt"
run run-win64 h_win run out-win64.txt
# Same state in (linux64's, deserialized on each platform), 10 steps of 1 ms: the outputs are
# bit-identical (the bound 0: any difference fails; before the fixed-order LU and core::fmath they
# differed by 9e-15 on aarch64 and 1e-10 on win64).
run replay-linux64 h_lin replay "$work/states.bin" "$work/replay-linux64.txt"
run replay-aarch64 h_arm replay "$work/states.bin" "$work/replay-aarch64.txt"
run replay-win64 h_win replay states.bin replay-win64.txt
cmp() { python3 scripts/cross/compare.py "$work/config.txt" "$work/$1" "$work/$2" "$3" "$4"; }
for p in aarch64 win64; do
    run "compare-replay-$p" cmp replay-linux64.txt "replay-$p.txt" "$p vs linux64, 10 ms from the same states" 0
done
# Over the whole 2 s too, the platforms give the same bits (measured: 176 088 of 176 088 values):
# the hot path's LU is written in a fixed order (faer chose AVX2 or NEON kernels at run time) and
# the transcendental functions come from the libm crate (core::fmath; glibc and msvcrt differ in
# the last bit). Before, the adaptive integrator's step decisions amplified those last bits to
# 3.9e-4 of the unit's scale after 2 s. Bound 0: any difference fails.
for p in aarch64 win64; do
    run "compare-run-$p" cmp out-linux64.txt "out-$p.txt" "$p vs linux64, 2 s" 0
done
if [ -f "$root/target/fmu/touchdown.fmu" ]; then
    # the default package's binary (target/release: the host's glibc and linker) against the 2.17 one
    mkdir -p "$work/default"
    (cd "$work/default" && python3 -m zipfile -e "$root/target/fmu/touchdown.fmu" .)
    if "$work/harness-linux64" run "$work/config.txt" "$work/default/binaries/linux64/touchdown.so" \
        "file://$work/default/resources" "$work/out-default.txt" >/dev/null 2>"$work/default.err"; then
        run compare-default cmp out-linux64.txt out-default.txt \
            "target/fmu/touchdown.fmu's linux64 (host glibc) vs the glibc 2.17 linux64, 2 s" 0
    else
        echo "note target/fmu/touchdown.fmu is from another build (GUID differs): not compared"
    fi
fi

# Why the 2 s runs differ: which C math functions give other bits than linux64's (a diagnostic)
probe="$root/fmu-tests/cross/libm_probe.c"
gcc -O1 -std=c99 "$probe" -o "$work/libm-linux64" -lm
aarch64-linux-gnu-gcc -O1 -std=c99 "$probe" -o "$work/libm-aarch64" -lm
x86_64-w64-mingw32-gcc -O1 -std=c99 "$probe" -o "$work/libm-win64.exe"
"$work/libm-linux64" >"$work/libm-linux64.txt"
qemu-aarch64 -L /usr/aarch64-linux-gnu "$work/libm-aarch64" >"$work/libm-aarch64.txt"
(cd "$work" && wine libm-win64.exe </dev/null | tr -d '\r' >"$work/libm-win64.txt")
for p in aarch64 win64; do
    d="$(paste "$work/libm-linux64.txt" "$work/libm-$p.txt" | awk '$2 != $4 {print $1}' | tr '\n' ' ')"
    echo "note libm of $p vs linux64 (200 000 arguments each): ${d:+other bits from }${d:-the same bits for sin cos exp pow tanh atan2 log}"
done

echo "== 4. panic guard: fmi2SetString with nvr = 2^59 panics inside the export"
run panic-linux64 h_lin panic
run panic-aarch64 h_arm panic
run panic-win64 h_win panic

echo "== 5. load / run / unload in one process"
run "unload-linux64-main" h_lin unload "$unload_native" main
run "unload-linux64-threads" h_lin unload "$unload_native" threads
run "unload-linux64-threads-nopin" env HARNESS_TLS_NO_PIN=1 "$work/harness-linux64" unload "$work/config.txt" "$lin" "$uri_unix" "$unload_native" threads
run "unload-aarch64-main" h_arm unload "$unload_emulated" main
run "unload-aarch64-threads" h_arm unload "$unload_emulated" threads
run "unload-win64-main" h_win unload "$unload_wine" main
run "unload-win64-threads" h_win unload "$unload_wine" threads

echo "$pass passed, $failed failed"
[ "$failed" -eq 0 ]
