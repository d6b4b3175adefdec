/* Test stand-in for Windows' bcryptprimitives.dll under Debian 12's wine 8.0, which lacks it.
 * Rust's std (1.78 and later) imports ProcessPrng from it for HashMap seeds; every Windows 10 and
 * later has the real DLL. scripts/cross/check.sh builds this next to the harness executable (the
 * first place the loader looks); the FMU itself is unchanged. Bytes from RtlGenRandom. */
#include <windows.h>

BOOLEAN WINAPI SystemFunction036(PVOID buffer, ULONG length); /* RtlGenRandom, advapi32 */

__declspec(dllexport) BOOL WINAPI ProcessPrng(PBYTE data, SIZE_T len) {
    while (len > 0) {
        ULONG n = len > 0x10000000 ? 0x10000000 : (ULONG)len;
        if (!SystemFunction036(data, n)) return FALSE;
        data += n;
        len -= n;
    }
    return TRUE;
}
