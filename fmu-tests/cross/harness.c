/* A C importer of touchdown's FMI 2.0 binary, built for each platform of the FMU (natively, with
 * aarch64-linux-gnu-gcc for qemu-aarch64, with x86_64-w64-mingw32-gcc for wine); scripts/cross/check.sh
 * runs it. It uses the official FMI 2.0 headers (fmpy ships them) for every function type.
 *
 *   harness run    CONFIG LIB URI OUT [STATES]
 *                                          case 4 rigid, 2 s at 1 ms, with FMU state get/set and
 *                                          serialize/deserialize; writes the outputs' bit patterns
 *                                          (and the serialized state every 0.2 s to STATES)
 *   harness replay CONFIG LIB URI STATES OUT
 *                                          10 steps from each state of STATES (another platform's)
 *   harness panic  CONFIG LIB URI          provokes a panic inside an export; the host must survive
 *   harness unload CONFIG LIB URI N MODE [panic|nopanic]
 *                                          N x (load, run, [caught panic,] unload); MODE "main" calls
 *                                          from the main thread, "threads" from a thread that exits
 *                                          after the unload
 *
 * CONFIG (written by scripts/cross/harness_config.py from modelDescription.xml) has lines
 *   guid G | int VR VALUE (set before initialisation) | string VR (a String parameter) | out VR NAME
 * Exit status 0 = as expected; 1 = a check failed (the reason on stderr); 2 = usage or I/O error.
 */
#ifndef _WIN32
#define _GNU_SOURCE /* RTLD_NEXT, RTLD_NOLOAD */
#endif
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"

#ifdef _WIN32
#include <windows.h>
typedef HMODULE lib_t;
static lib_t lib_open(const char *p) { return LoadLibraryA(p); }
static void *lib_sym(lib_t l, const char *n) { return (void *)GetProcAddress(l, n); }
static int lib_close(lib_t l) { return FreeLibrary(l) ? 0 : -1; }
static int lib_resident(const char *p) { return GetModuleHandleA(p) != NULL; }
static const char *lib_error(void) {
    static char b[64];
    snprintf(b, sizeof b, "Windows error %lu", (unsigned long)GetLastError());
    return b;
}
#else
#include <dlfcn.h>
#include <pthread.h>
typedef void *lib_t;
static lib_t lib_open(const char *p) { return dlopen(p, RTLD_NOW | RTLD_LOCAL); }
static void *lib_sym(lib_t l, const char *n) { return dlsym(l, n); }
static int lib_close(lib_t l) { return dlclose(l); }
static const char *lib_error(void) { const char *e = dlerror(); return e ? e : "?"; }
/* 1 if the library is still mapped after its last dlclose (glibc keeps a library whose thread-local
 * destructors are pending: __cxa_thread_atexit_impl takes a reference). */
static int lib_resident(const char *p) {
    void *h = dlopen(p, RTLD_NOW | RTLD_NOLOAD);
    if (h) { dlclose(h); return 1; }
    return 0;
}

/* Counts the thread-local destructors the library registers: the executable (linked with
 * -rdynamic) defines __cxa_thread_atexit_impl, so the library's weak reference binds here. The call
 * goes on to glibc's, which also pins the library until the thread's destructors have run (glibc
 * 2.18 and later). With HARNESS_TLS_NO_PIN=1 it instead keeps the destructors itself and runs them
 * at thread exit without pinning the library: what Rust's std does on glibc 2.17, which has no
 * __cxa_thread_atexit_impl (rust-lang/rust#91979: a thread exiting after dlclose then calls into
 * the unmapped library, unless the library is never unmapped, -z nodelete). */
typedef struct Dtor { void (*f)(void *); void *obj; struct Dtor *next; } Dtor;
static int n_tls_dtors;
static pthread_key_t dtor_key;
static pthread_once_t dtor_once = PTHREAD_ONCE_INIT;
static void run_dtors(void *p) {
    Dtor *d = (Dtor *)p, *next;
    for (; d; d = next) { next = d->next; d->f(d->obj); free(d); }
}
static void make_dtor_key(void) { pthread_key_create(&dtor_key, run_dtors); }
int __cxa_thread_atexit_impl(void (*dtor)(void *), void *obj, void *dso);
int __cxa_thread_atexit_impl(void (*dtor)(void *), void *obj, void *dso) {
    typedef int real_t(void (*)(void *), void *, void *);
    static real_t *real;
    const char *np = getenv("HARNESS_TLS_NO_PIN");
    __atomic_add_fetch(&n_tls_dtors, 1, __ATOMIC_SEQ_CST);
    if (np && *np == '1') {
        Dtor *d = malloc(sizeof *d);
        pthread_once(&dtor_once, make_dtor_key);
        d->f = dtor; d->obj = obj; d->next = (Dtor *)pthread_getspecific(dtor_key);
        pthread_setspecific(dtor_key, d);
        return 0;
    }
    if (!real) *(void **)(&real) = dlsym(RTLD_NEXT, "__cxa_thread_atexit_impl");
    return real ? real(dtor, obj, dso) : 0;
}
#endif

/* ------------------------------------------------------------------ configuration */
#define MAXV 512
typedef struct {
    char guid[128];
    int n_int, int_vr[16], int_val[16];
    int string_vr;
    int n_out;
    fmi2ValueReference out_vr[MAXV];
    char out_name[MAXV][64];
} Config;

static int read_config(const char *path, Config *c) {
    FILE *f = fopen(path, "r");
    char line[512];
    memset(c, 0, sizeof *c);
    c->string_vr = -1;
    if (!f) { fprintf(stderr, "cannot open %s\n", path); return -1; }
    while (fgets(line, sizeof line, f)) {
        unsigned vr; int v; char name[64];
        if (sscanf(line, "guid %127s", c->guid) == 1) continue;
        if (sscanf(line, "int %u %d", &vr, &v) == 2 && c->n_int < 16) { c->int_vr[c->n_int] = (int)vr; c->int_val[c->n_int++] = v; continue; }
        if (sscanf(line, "string %u", &vr) == 1) { c->string_vr = (int)vr; continue; }
        if (sscanf(line, "out %u %63s", &vr, name) == 2 && c->n_out < MAXV) {
            c->out_vr[c->n_out] = vr; strcpy(c->out_name[c->n_out++], name); continue;
        }
    }
    fclose(f);
    if (!c->guid[0] || !c->n_out) { fprintf(stderr, "%s: no guid or no outputs\n", path); return -1; }
    return 0;
}

/* ------------------------------------------------------------------ the library's functions */
typedef struct {
    lib_t lib;
    fmi2InstantiateTYPE *Instantiate;
    fmi2FreeInstanceTYPE *FreeInstance;
    fmi2SetupExperimentTYPE *SetupExperiment;
    fmi2EnterInitializationModeTYPE *EnterInitializationMode;
    fmi2ExitInitializationModeTYPE *ExitInitializationMode;
    fmi2TerminateTYPE *Terminate;
    fmi2SetIntegerTYPE *SetInteger;
    fmi2SetStringTYPE *SetString;
    fmi2GetRealTYPE *GetReal;
    fmi2DoStepTYPE *DoStep;
    fmi2GetFMUstateTYPE *GetFMUstate;
    fmi2SetFMUstateTYPE *SetFMUstate;
    fmi2FreeFMUstateTYPE *FreeFMUstate;
    fmi2SerializedFMUstateSizeTYPE *SerializedFMUstateSize;
    fmi2SerializeFMUstateTYPE *SerializeFMUstate;
    fmi2DeSerializeFMUstateTYPE *DeSerializeFMUstate;
} Fmu;

#define SYM(f, name)                                                              \
    do {                                                                          \
        *(void **)(&f->name) = lib_sym(f->lib, "fmi2" #name);                     \
        if (!f->name) { fprintf(stderr, "missing export fmi2" #name "\n"); return -1; } \
    } while (0)

static int load(const char *path, Fmu *f) {
    memset(f, 0, sizeof *f);
    f->lib = lib_open(path);
    if (!f->lib) { fprintf(stderr, "cannot load %s: %s\n", path, lib_error()); return -1; }
    SYM(f, Instantiate); SYM(f, FreeInstance); SYM(f, SetupExperiment);
    SYM(f, EnterInitializationMode); SYM(f, ExitInitializationMode); SYM(f, Terminate);
    SYM(f, SetInteger); SYM(f, SetString); SYM(f, GetReal); SYM(f, DoStep);
    SYM(f, GetFMUstate); SYM(f, SetFMUstate); SYM(f, FreeFMUstate);
    SYM(f, SerializedFMUstateSize); SYM(f, SerializeFMUstate); SYM(f, DeSerializeFMUstate);
    return 0;
}

/* ------------------------------------------------------------------ logger */
typedef struct {
    int quiet;
    int n_fatal;          /* messages with status fmi2Fatal */
    int n_warn;           /* messages with status fmi2Warning or worse */
    char last[1024];      /* the last message */
} Env;

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status, fmi2String cat,
                   fmi2String fmt, ...) {
    Env *e = (Env *)env;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(e->last, sizeof e->last, fmt, ap);
    va_end(ap);
    if (status == fmi2Fatal) e->n_fatal++;
    if (status >= fmi2Warning) e->n_warn++;
    if (!e->quiet) fprintf(stderr, "[%s %d %s] %s\n", name ? name : "?", (int)status, cat ? cat : "?", e->last);
}

static fmi2Component instantiate(Fmu *f, const Config *c, const char *uri, Env *env, fmi2CallbackFunctions *cb) {
    cb->logger = logger;
    cb->allocateMemory = calloc;
    cb->freeMemory = free;
    cb->stepFinished = NULL;
    cb->componentEnvironment = env;
    return f->Instantiate("harness", fmi2CoSimulation, c->guid, uri, cb, fmi2False, fmi2False);
}

/* The experiment's tolerance (HARNESS_TOLERANCE; none: the FMU's default). */
static double tolerance;

/* Instantiate, set the int parameters, initialise at t = 0. */
static fmi2Component start(Fmu *f, const Config *c, const char *uri, Env *env, fmi2CallbackFunctions *cb) {
    fmi2Component m = instantiate(f, c, uri, env, cb);
    int i;
    if (!m) { fprintf(stderr, "fmi2Instantiate failed: %s\n", env->last); return NULL; }
    for (i = 0; i < c->n_int; i++) {
        fmi2ValueReference vr = (fmi2ValueReference)c->int_vr[i];
        fmi2Integer v = c->int_val[i];
        if (f->SetInteger(m, &vr, 1, &v) != fmi2OK) { fprintf(stderr, "fmi2SetInteger(%u): %s\n", vr, env->last); return NULL; }
    }
    if (f->SetupExperiment(m, tolerance > 0, tolerance, 0.0, fmi2False, 0.0) != fmi2OK ||
        f->EnterInitializationMode(m) != fmi2OK || f->ExitInitializationMode(m) != fmi2OK) {
        fprintf(stderr, "initialisation failed: %s\n", env->last);
        return NULL;
    }
    return m;
}

#define H 1e-3
#define NSTEP 2000

static int step_to(Fmu *f, fmi2Component m, Env *env, int k) {
    fmi2Status s = f->DoStep(m, (k - 1) * H, H, fmi2True);
    if (s != fmi2OK) { fprintf(stderr, "fmi2DoStep to step %d: status %d: %s\n", k, (int)s, env->last); return -1; }
    return 0;
}

static int get_row(Fmu *f, fmi2Component m, const Config *c, Env *env, double *row) {
    if (f->GetReal(m, c->out_vr, (size_t)c->n_out, row) != fmi2OK) { fprintf(stderr, "fmi2GetReal: %s\n", env->last); return -1; }
    return 0;
}

/* ------------------------------------------------------------------ run */
static int write_u64(FILE *f, uint64_t v) {
    unsigned char b[8];
    int i;
    for (i = 0; i < 8; i++) b[i] = (unsigned char)(v >> (8 * i));
    return fwrite(b, 1, 8, f) == 8 ? 0 : -1;
}

static int read_u64(FILE *f, uint64_t *v) {
    unsigned char b[8];
    int i;
    if (fread(b, 1, 8, f) != 8) return -1;
    for (*v = 0, i = 0; i < 8; i++) *v |= (uint64_t)b[i] << (8 * i);
    return 0;
}

/* Append (step, size, serialized state) to `f`. */
static int save_state(Fmu *f, fmi2Component m, Env *env, int k, FILE *out) {
    fmi2FMUstate s = NULL;
    size_t size = 0;
    char *buf;
    if (f->GetFMUstate(m, &s) != fmi2OK || f->SerializedFMUstateSize(m, s, &size) != fmi2OK) { fprintf(stderr, "state: %s\n", env->last); return -1; }
    buf = malloc(size);
    if (f->SerializeFMUstate(m, s, (fmi2Byte *)buf, size) != fmi2OK) { fprintf(stderr, "serialize: %s\n", env->last); return -1; }
    f->FreeFMUstate(m, &s);
    if (write_u64(out, (uint64_t)k) || write_u64(out, (uint64_t)size) || fwrite(buf, 1, size, out) != size) return -1;
    free(buf);
    return 0;
}

static void write_row(FILE *out, const char *label, const double *row, int n) {
    int j;
    fprintf(out, "%s", label);
    for (j = 0; j < n; j++) {
        /* bit patterns: exact, and free of any C library's number formatting */
        uint64_t b;
        memcpy(&b, row + j, 8);
        fprintf(out, " %08lx%08lx", (unsigned long)(b >> 32), (unsigned long)(b & 0xffffffffu));
    }
    fprintf(out, "\n");
}

static int cmd_run(const Config *c, const char *libpath, const char *uri, const char *outpath, const char *statespath) {
    Fmu f;
    Env env = {0};
    fmi2CallbackFunctions cb;
    fmi2Component m;
    fmi2FMUstate s_half = NULL, s_one = NULL, s_back = NULL;
    size_t n = (size_t)c->n_out, size = 0;
    double *rows = malloc(sizeof(double) * n * (NSTEP + 1));
    double *row = malloc(sizeof(double) * n);
    char *buf = NULL;
    int k, j, mismatches = 0;
    FILE *out, *states = NULL;
    if (statespath && !(states = fopen(statespath, "wb"))) { fprintf(stderr, "cannot write %s\n", statespath); return 2; }
    if (load(libpath, &f) || !(m = start(&f, c, uri, &env, &cb))) return 1;
    if (get_row(&f, m, c, &env, rows)) return 1;
    for (k = 1; k <= NSTEP; k++) {
        if (step_to(&f, m, &env, k) || get_row(&f, m, c, &env, rows + n * k)) return 1;
        if (k == 500) {
            /* t = 0.5 s: serialize the state, then free it (only the bytes are kept) */
            if (f.GetFMUstate(m, &s_half) != fmi2OK || f.SerializedFMUstateSize(m, s_half, &size) != fmi2OK) {
                fprintf(stderr, "get/size state: %s\n", env.last); return 1;
            }
            buf = malloc(size);
            if (f.SerializeFMUstate(m, s_half, (fmi2Byte *)buf, size) != fmi2OK || f.FreeFMUstate(m, &s_half) != fmi2OK) {
                fprintf(stderr, "serialize: %s\n", env.last); return 1;
            }
        }
        if (k == 1000) {
            /* t = 1 s: keep the state in memory, go back to 0.5 s through the bytes, redo 0.5..1 s
             * (it must repeat bit for bit), then set the kept state and go on */
            if (f.GetFMUstate(m, &s_one) != fmi2OK) { fprintf(stderr, "get state: %s\n", env.last); return 1; }
            if (f.DeSerializeFMUstate(m, (const fmi2Byte *)buf, size, &s_back) != fmi2OK || f.SetFMUstate(m, s_back) != fmi2OK) {
                fprintf(stderr, "deserialize/set: %s\n", env.last); return 1;
            }
            if (get_row(&f, m, c, &env, row)) return 1;
            if (memcmp(row, rows + n * 500, sizeof(double) * n)) { fprintf(stderr, "outputs after deserialize differ from t = 0.5 s\n"); mismatches++; }
            for (j = 501; j <= 1000; j++) {
                if (step_to(&f, m, &env, j) || get_row(&f, m, c, &env, row)) return 1;
                if (memcmp(row, rows + n * j, sizeof(double) * n)) mismatches++;
            }
            if (f.SetFMUstate(m, s_one) != fmi2OK || get_row(&f, m, c, &env, row)) { fprintf(stderr, "set state: %s\n", env.last); return 1; }
            if (memcmp(row, rows + n * 1000, sizeof(double) * n)) { fprintf(stderr, "outputs after set state differ from t = 1 s\n"); mismatches++; }
            f.FreeFMUstate(m, &s_one);
            f.FreeFMUstate(m, &s_back);
        }
        if (states && k % 200 == 0 && k < NSTEP && save_state(&f, m, &env, k, states)) return 1;
    }
    if (states) fclose(states);
    f.Terminate(m);
    f.FreeInstance(m);
    if (lib_close(f.lib)) { fprintf(stderr, "unload failed: %s\n", lib_error()); return 1; }
    if (env.n_warn) {
        /* e.g. "resources/vehicle.toml not found: using the built-in reference vehicle" */
        fprintf(stderr, "%d warning(s) or errors logged, the last: %s\n", env.n_warn, env.last);
        return 1;
    }
    out = fopen(outpath, "w");
    if (!out) { fprintf(stderr, "cannot write %s\n", outpath); return 2; }
    fprintf(out, "time");
    for (j = 0; j < c->n_out; j++) fprintf(out, " %s", c->out_name[j]);
    fprintf(out, "\n");
    for (k = 0; k <= NSTEP; k++) {
        char label[16];
        snprintf(label, sizeof label, "%d", k);
        write_row(out, label, rows + n * k, c->n_out);
    }
    fclose(out);
    printf("run: %d steps of %g s, %d outputs, state of %lu bytes; re-run 0.5..1 s after deserialize: %d rows differ\n",
           NSTEP, H, c->n_out, (unsigned long)size, mismatches);
    free(rows); free(row); free(buf);
    return mismatches ? 1 : 0;
}

/* ------------------------------------------------------------------ replay */
/* From each state of STATES (written by `run` on the reference platform), on a fresh instance:
 * deserialize, set, 10 steps of 1 ms; writes the outputs at the state and after each step. Same
 * state in, so the platforms' outputs differ only by the arithmetic of these 10 ms. */
static int cmd_replay(const Config *c, const char *libpath, const char *uri, const char *statespath, const char *outpath) {
    Fmu f;
    Env env = {0};
    fmi2CallbackFunctions cb;
    fmi2Component m;
    FILE *in = fopen(statespath, "rb"), *out = fopen(outpath, "w");
    double *row = malloc(sizeof(double) * (size_t)c->n_out);
    uint64_t k0, size;
    int n_states = 0, j;
    if (!in || !out) { fprintf(stderr, "cannot open %s or %s\n", statespath, outpath); return 2; }
    if (load(libpath, &f)) return 1;
    fprintf(out, "state/step");
    for (j = 0; j < c->n_out; j++) fprintf(out, " %s", c->out_name[j]);
    fprintf(out, "\n");
    while (read_u64(in, &k0) == 0 && read_u64(in, &size) == 0) {
        char *buf = malloc((size_t)size), label[32];
        fmi2FMUstate s = NULL;
        int k;
        if (fread(buf, 1, (size_t)size, in) != size) { fprintf(stderr, "%s: truncated\n", statespath); return 2; }
        if (!(m = start(&f, c, uri, &env, &cb))) return 1;
        if (f.DeSerializeFMUstate(m, (const fmi2Byte *)buf, (size_t)size, &s) != fmi2OK || f.SetFMUstate(m, s) != fmi2OK) {
            fprintf(stderr, "state of step %lu: %s\n", (unsigned long)k0, env.last); return 1;
        }
        for (k = (int)k0; k <= (int)k0 + 10; k++) {
            if (k > (int)k0 && step_to(&f, m, &env, k)) return 1;
            if (get_row(&f, m, c, &env, row)) return 1;
            snprintf(label, sizeof label, "%lu/%d", (unsigned long)k0, k);
            write_row(out, label, row, c->n_out);
        }
        f.FreeFMUstate(m, &s);
        f.FreeInstance(m);
        free(buf);
        n_states++;
    }
    fclose(in);
    fclose(out);
    if (lib_close(f.lib)) { fprintf(stderr, "unload failed\n"); return 1; }
    if (env.n_warn) { fprintf(stderr, "%d warning(s) or errors logged, the last: %s\n", env.n_warn, env.last); return 1; }
    printf("replay: %d states (serialized by the reference run), 10 steps of %g s from each\n", n_states, H);
    free(row);
    return n_states ? 0 : 1;
}

/* ------------------------------------------------------------------ panic */
/* fmi2SetString with nvr = 2^59 (a contract violation: far more value references than exist):
 * the arrays pass the pointer checks, then Vec::with_capacity(2^59) of Strings overflows and
 * panics ("capacity overflow") before any element is read. The guard must turn it into fmi2Fatal. */
static int provoke_panic(Fmu *f, const Config *c, const char *uri, int quiet, int *fatal_logged) {
    Env env = {0};
    fmi2CallbackFunctions cb;
    fmi2Component m;
    fmi2ValueReference vr[1];
    fmi2String val[1] = {""};
    fmi2Status s;
    env.quiet = quiet;
    m = instantiate(f, c, uri, &env, &cb);
    if (!m) { fprintf(stderr, "fmi2Instantiate failed: %s\n", env.last); return -1; }
    vr[0] = (fmi2ValueReference)c->string_vr;
    s = f->SetString(m, vr, (size_t)1 << 59, val);
    *fatal_logged = env.n_fatal == 1 && strstr(env.last, "panic") != NULL;
    if (!quiet) printf("panic: fmi2SetString returned %d, logged: %s\n", (int)s, env.last);
    f->FreeInstance(m);
    return (int)s;
}

static int cmd_panic(const Config *c, const char *libpath, const char *uri) {
    Fmu f;
    Env env = {0};
    fmi2CallbackFunctions cb;
    fmi2Component m;
    int fatal_logged = 0, s, k;
    if (c->string_vr < 0) { fprintf(stderr, "config has no String parameter\n"); return 2; }
    if (load(libpath, &f)) return 1;
    s = provoke_panic(&f, c, uri, 0, &fatal_logged);
    if (s != fmi2Fatal || !fatal_logged) {
        fprintf(stderr, "expected fmi2Fatal (4) with one fatal message naming the panic; got status %d%s\n", s,
                fatal_logged ? "" : " and no such message (if no panic is reached any more, find another panic path)");
        return 1;
    }
    /* the library still works: a new instance runs */
    if (!(m = start(&f, c, uri, &env, &cb))) return 1;
    for (k = 1; k <= 10; k++) if (step_to(&f, m, &env, k)) return 1;
    f.FreeInstance(m);
    if (lib_close(f.lib)) { fprintf(stderr, "unload failed\n"); return 1; }
    printf("panic: the host survived; a new instance ran 10 steps afterwards\n");
    return 0;
}

/* ------------------------------------------------------------------ unload loop */
typedef struct {
    Fmu *f;
    const Config *c;
    const char *uri;
    int panic;
    int ok;
    int phase; /* 0 running, 1 done calling the library, 2 library unloaded */
#ifdef _WIN32
    HANDLE done, unloaded;
#else
    pthread_mutex_t mu;
    pthread_cond_t cv;
#endif
} Job;

/* A short run and (with `panic`) a provoked panic: the panic machinery asks for the thread's handle,
 * which makes the library's std register a thread-local destructor for this thread. */
static int use_library(Fmu *f, const Config *c, const char *uri, int panic) {
    Env env = {0};
    fmi2CallbackFunctions cb;
    fmi2Component m;
    int fatal_logged = 0, k;
    env.quiet = 1;
    if (!(m = start(f, c, uri, &env, &cb))) return -1;
    for (k = 1; k <= 5; k++) if (step_to(f, m, &env, k)) return -1;
    f->FreeInstance(m);
    if (panic && (provoke_panic(f, c, uri, 1, &fatal_logged) != fmi2Fatal || !fatal_logged)) { fprintf(stderr, "panic not caught\n"); return -1; }
    return 0;
}

static volatile double sink;
static void unrelated_work(void) {
    double s = 0;
    int i;
    char *p = malloc(1 << 16);
    for (i = 0; i < 1 << 16; i++) { p[i] = (char)i; s += p[i]; }
    free(p);
    sink = s;
}

#ifdef _WIN32
static DWORD WINAPI job_main(LPVOID arg) {
    Job *j = (Job *)arg;
    j->ok = use_library(j->f, j->c, j->uri, j->panic) == 0;
    SetEvent(j->done);
    WaitForSingleObject(j->unloaded, INFINITE);
    unrelated_work();
    return 0; /* the thread exits after the library was unloaded */
}
#else
static void *job_main(void *arg) {
    Job *j = (Job *)arg;
    j->ok = use_library(j->f, j->c, j->uri, j->panic) == 0;
    pthread_mutex_lock(&j->mu);
    j->phase = 1;
    pthread_cond_broadcast(&j->cv);
    while (j->phase != 2) pthread_cond_wait(&j->cv, &j->mu);
    pthread_mutex_unlock(&j->mu);
    unrelated_work();
    return NULL; /* the thread exits after the library was unloaded */
}
#endif

static int cmd_unload(const Config *c, const char *libpath, const char *uri, int n, int threads, int panic) {
    int i, resident = 0;
    for (i = 0; i < n; i++) {
        Fmu f;
        if (load(libpath, &f)) { fprintf(stderr, "iteration %d\n", i); return 1; }
        if (!threads) {
            if (use_library(&f, c, uri, panic)) { fprintf(stderr, "iteration %d\n", i); return 1; }
            if (lib_close(f.lib)) { fprintf(stderr, "unload failed at iteration %d\n", i); return 1; }
        } else {
            Job j;
            memset(&j, 0, sizeof j);
            j.f = &f; j.c = c; j.uri = uri; j.panic = panic;
#ifdef _WIN32
            HANDLE t;
            j.done = CreateEventA(NULL, TRUE, FALSE, NULL);
            j.unloaded = CreateEventA(NULL, TRUE, FALSE, NULL);
            t = CreateThread(NULL, 0, job_main, &j, 0, NULL);
            if (!t) { fprintf(stderr, "CreateThread failed\n"); return 2; }
            WaitForSingleObject(j.done, INFINITE);
            if (lib_close(f.lib)) { fprintf(stderr, "unload failed at iteration %d\n", i); return 1; }
            SetEvent(j.unloaded);
            WaitForSingleObject(t, INFINITE);
            CloseHandle(t); CloseHandle(j.done); CloseHandle(j.unloaded);
#else
            pthread_t t;
            pthread_mutex_init(&j.mu, NULL);
            pthread_cond_init(&j.cv, NULL);
            if (pthread_create(&t, NULL, job_main, &j)) { fprintf(stderr, "pthread_create failed\n"); return 2; }
            pthread_mutex_lock(&j.mu);
            while (j.phase != 1) pthread_cond_wait(&j.cv, &j.mu);
            pthread_mutex_unlock(&j.mu);
            if (lib_close(f.lib)) { fprintf(stderr, "unload failed at iteration %d\n", i); return 1; }
            pthread_mutex_lock(&j.mu);
            j.phase = 2;
            pthread_cond_broadcast(&j.cv);
            pthread_mutex_unlock(&j.mu);
            pthread_join(t, NULL);
            pthread_mutex_destroy(&j.mu);
            pthread_cond_destroy(&j.cv);
#endif
            if (!j.ok) { fprintf(stderr, "iteration %d failed in its thread\n", i); return 1; }
        }
        resident += lib_resident(libpath);
    }
    printf("unload: %d iterations (%s), each: load, run 5 steps%s, unload; "
           "library still mapped after its unload in %d of them",
           n, threads ? "calls from a thread that exits after the unload" : "calls from the main thread",
           panic ? ", a caught panic" : "", resident);
#ifndef _WIN32
    printf("; thread-local destructors registered: %d", n_tls_dtors);
#endif
    printf("\n");
    return 0;
}

int main(int argc, char **argv) {
    Config c;
    setvbuf(stdout, NULL, _IONBF, 0);
    if (getenv("HARNESS_TOLERANCE")) tolerance = atof(getenv("HARNESS_TOLERANCE"));
    if (argc < 5) {
        fprintf(stderr, "usage: harness run CONFIG LIB URI OUT [STATES] | replay CONFIG LIB URI STATES OUT | panic CONFIG LIB URI | unload CONFIG LIB URI N main|threads [panic|nopanic]\n");
        return 2;
    }
    if (read_config(argv[2], &c)) return 2;
    if (!strcmp(argv[1], "run") && (argc == 6 || argc == 7)) return cmd_run(&c, argv[3], argv[4], argv[5], argc == 7 ? argv[6] : NULL);
    if (!strcmp(argv[1], "replay") && argc == 7) return cmd_replay(&c, argv[3], argv[4], argv[5], argv[6]);
    if (!strcmp(argv[1], "panic") && argc == 5) return cmd_panic(&c, argv[3], argv[4]);
    if (!strcmp(argv[1], "unload") && (argc == 7 || argc == 8))
        return cmd_unload(&c, argv[3], argv[4], atoi(argv[5]), !strcmp(argv[6], "threads"), argc == 7 || strcmp(argv[7], "nopanic"));
    fprintf(stderr, "bad arguments\n");
    return 2;
}
