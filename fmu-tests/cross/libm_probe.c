/* Diagnostic for scripts/cross/check.sh: a hash of the bits of sin, cos, exp, pow, tanh, atan2 and
 * log over 200 000 arguments each, from the platform's C math library (the one Rust's f64 methods
 * call there: glibc's libm on Linux, mingw-w64's and msvcrt's on Windows). Equal hashes on two
 * platforms: the same bits for every argument. */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

static uint64_t bits(double x) {
    uint64_t b;
    memcpy(&b, &x, 8);
    return b;
}

int main(void) {
    static const char *name[] = {"sin", "cos", "exp", "pow", "tanh", "atan2", "log"};
    uint64_t s = 0x12345;
    int f, i;
    for (f = 0; f < 7; f++) {
        uint64_t h = 1469598103934665603ULL;
        for (i = 0; i < 200000; i++) {
            volatile double x;
            double y;
            s = s * 6364136223846793005ULL + 1442695040888963407ULL;
            x = (double)(s >> 11) / 9007199254740992.0 * 8.0 - 4.0;
            switch (f) {
            case 0: y = sin(x); break;
            case 1: y = cos(x); break;
            case 2: y = exp(x); break;
            case 3: y = pow(fabs(x) + 1e-3, 1.5); break;
            case 4: y = tanh(x); break;
            case 5: y = atan2(x, 0.7); break;
            default: y = log(fabs(x) + 1e-3);
            }
            h = (h ^ bits(y)) * 1099511628211ULL;
        }
        printf("%s %08lx%08lx\n", name[f], (unsigned long)(h >> 32), (unsigned long)(h & 0xffffffffu));
    }
    return 0;
}
