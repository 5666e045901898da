/// @file hf_bench.h
/// Tiny shared benchmark harness for the tests/bench/bench_*.c|cpp programs (protocol:
/// tests/bench/README.md). Header-only: a program fills a table of hf_bench_case_t and ends with
/// HF_BENCH_MAIN(table). The harness gives every program the same command line:
///
///   prog --list                          a "case" line per case (name, description) followed
///                                        by its "cmp" lines (baseline, metric, target, value)
///   prog --case NAME --iters N           set-up, warm-up, then N calls in a fixed number of
///                                        batches; prints the median ns/call of the batches
///   prog --case NAME --auto [--budget-ms T] the same, N chosen so the timed part takes ~T ms
///   (both also take --warmup W and --batches B; defaults HF_BENCH_WARMUP, HF_BENCH_BATCHES)
///   prog --check NAME                    set-up then the case's own correctness check
///   prog --check-all                     every case's check in turn (CTest runs this)
///
/// The warm-up count and the batch count do not depend on N, so under valgrind --tool=callgrind
/// the instruction count Ir(N) = a + b N exactly (for input tables whose size divides N) and
/// b = (Ir(N2) - Ir(N1)) / (N2 - N1) is the cost of one call, set-up cancelled. tools/bench does
/// that and prints the table.
/// Every program also has a built-in case "<program>.nop" (see hf_bench_main).
///
/// Output lines are tab-separated, first field the record kind ("case", "result", "check").
#ifndef HF_BENCH_H
#define HF_BENCH_H

#include <inttypes.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#ifdef __cplusplus
extern "C" {
#endif

/// What a target compares.
typedef enum {
    HF_BENCH_METRIC_IR = 0, ///< instructions per call (callgrind, repeatable)
    HF_BENCH_METRIC_NS = 1  ///< nanoseconds per call (native, CLOCK_MONOTONIC, median)
} hf_bench_metric_t;

/// How a target is judged.
typedef enum {
    HF_BENCH_TARGET_NONE = 0,    ///< informative row (a baseline, a reference)
    HF_BENCH_TARGET_RATIO_MAX,   ///< metric(case) / metric(baseline) <= value  ("<= 2x dense")
    HF_BENCH_TARGET_SPEEDUP_MIN, ///< metric(baseline) / metric(case) >= value  (">= 20x faster")
    HF_BENCH_TARGET_ABS_MAX      ///< metric(case) <= value (ns or instructions per call)
} hf_bench_target_t;

/// One comparison of a case: against a baseline case (by name, may live in another program)
/// and/or a target. A case has up to HF_BENCH_MAX_CMP of them; each is one row of the table.
typedef struct {
    const char *baseline;     ///< name of the case compared against, NULL for none
    hf_bench_target_t target; ///< how the row is judged (NONE: the ratio is informative)
    hf_bench_metric_t metric; ///< which metric the target is about
    double target_value;      ///< the x in "<= x", ">= x"
} hf_bench_cmp_t;

/// Comparisons per case.
#define HF_BENCH_MAX_CMP 2

/// One benchmark case. All callbacks get the case's ctx. Cases live in static tables; their
/// state is the program's static data (bench programs may use the heap and stdio freely, but
/// the code under test should be called exactly as the firmware calls it).
typedef struct {
    /// Unique over ALL bench programs, [a-z0-9_.]+, e.g. "walsh4.f64.healthy". Put the real
    /// type tag (HF_BENCH_REAL, "f64"/"f32") in names of cases that depend on hf_real_t.
    const char *name;
    /// One line for the table's notes ("X layout, 64 random tau, thruster 3 failed").
    const char *desc;
    /// Called once before warm-up; returns 0 on success (anything else: the case is skipped with
    /// an error). NULL = nothing to do.
    int (*setup)(void *ctx);
    /// One call of the code under test. i is the call index (0, 1, 2, ...): cycle through an
    /// input table with i % K, K a power of two <= 64, so callgrind's difference is exact.
    void (*run)(void *ctx, uint32_t i);
    /// Optional correctness check after setup: writes a short note (e.g. "max|dT f|=3e-12",
    /// "cost rel diff 2e-9") and returns 0 when it passes. NULL = no check.
    int (*check)(void *ctx, char *note, size_t cap);
    void *ctx;
    /// Comparisons (rows of the table); unused entries have baseline NULL and target NONE.
    hf_bench_cmp_t cmp[HF_BENCH_MAX_CMP];
} hf_bench_case_t;

/// Real type tag of this translation unit: "f32" when the float core is used, else "f64".
#if defined(HF_REAL_IS_FLOAT) && HF_REAL_IS_FLOAT
#define HF_BENCH_REAL "f32"
#else
#define HF_BENCH_REAL "f64"
#endif

/// Default calls before timing (fixed, independent of N, so callgrind differences cancel it;
/// --warmup W changes it, e.g. for cases that take milliseconds per call).
#define HF_BENCH_WARMUP 64u
/// Default and largest number of timed batches per run (fixed, see HF_BENCH_WARMUP; --batches
/// B, 1..HF_BENCH_BATCHES); the median batch is reported.
#define HF_BENCH_BATCHES 51u

/// Sink that the compiler cannot remove: run() functions store one result value here so the
/// computation cannot be optimised away.
static volatile double hf_bench_sink;

/// Consume a value (cost: one store).
static inline void hf_bench_consume(double v)
{
    hf_bench_sink = v;
}

static inline uint64_t hf_bench_now_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (uint64_t)ts.tv_sec * 1000000000u + (uint64_t)ts.tv_nsec;
}

static inline void hf_bench_nop_run(void *ctx, uint32_t i)
{
    (void)ctx;
    hf_bench_consume((double)(i & 63u));
}

static inline int hf_bench_cmp_double(const void *a, const void *b)
{
    const double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static inline const char *hf_bench_target_str(hf_bench_target_t t)
{
    switch (t) {
    case HF_BENCH_TARGET_RATIO_MAX:
        return "ratio_max";
    case HF_BENCH_TARGET_SPEEDUP_MIN:
        return "speedup_min";
    case HF_BENCH_TARGET_ABS_MAX:
        return "abs_max";
    case HF_BENCH_TARGET_NONE:
        break;
    }
    return "none";
}

/// Run `warmup` calls, then N calls in `batches` batches (1..HF_BENCH_BATCHES); returns the
/// median ns/call and the batch extremes through lo/hi.
static inline double hf_bench_time(const hf_bench_case_t *c, uint64_t n, uint32_t warmup,
                                   uint32_t batches, double *lo, double *hi)
{
    double per[HF_BENCH_BATCHES] = {0.0};
    uint32_t idx = 0;
    for (uint32_t w = 0; w < warmup; ++w) {
        c->run(c->ctx, idx++);
    }
    for (uint32_t b = 0; b < batches; ++b) {
        const uint64_t nb = n / batches + (b < n % batches ? 1u : 0u);
        const uint64_t t0 = hf_bench_now_ns();
        for (uint64_t k = 0; k < nb; ++k) {
            c->run(c->ctx, idx++);
        }
        const uint64_t t1 = hf_bench_now_ns();
        per[b] = nb ? (double)(t1 - t0) / (double)nb : 0.0;
    }
    qsort(per, batches, sizeof per[0], hf_bench_cmp_double);
    *lo = per[0];
    *hi = per[batches - 1];
    return per[batches / 2];
}

static inline int hf_bench_usage(const char *prog)
{
    fprintf(stderr,
            "usage: %s --list | --check NAME | --check-all |\n"
            "       --case NAME (--iters N | --auto [--budget-ms T]) [--warmup W] [--batches B]\n"
            "  protocol: tests/bench/README.md\n",
            prog);
    return 2;
}

/// Program name used for the built-in overhead case; tests/bench/CMakeLists.txt defines it as
/// the target name ("bench_alloc", "bench_alloc_f32").
#ifndef HF_BENCH_PROGRAM
#define HF_BENCH_PROGRAM "bench"
#endif

/// The harness main. tag names the program: it adds a built-in case "<tag>.nop" (the harness's
/// own per-call overhead: call through the table, input index, one store), which tools/bench
/// subtracts from every other case of the same program.
/// Exit codes: 0 ok, 1 check failed (--check-all: any), 2 usage, 3 unknown case, 4 set-up
/// failed.
static inline int hf_bench_main(int argc, char **argv, const char *tag,
                                const hf_bench_case_t *cases, size_t n_cases)
{
    const char *mode = NULL, *name = NULL;
    uint64_t iters = 0;
    int autom = 0;
    double budget_ms = 200.0;
    unsigned long warmup = HF_BENCH_WARMUP, batches = HF_BENCH_BATCHES;
    for (int a = 1; a < argc; ++a) {
        if (!strcmp(argv[a], "--list")) {
            mode = "list";
        } else if (!strcmp(argv[a], "--case") && a + 1 < argc) {
            mode = "case";
            name = argv[++a];
        } else if (!strcmp(argv[a], "--check-all")) {
            mode = "check-all";
        } else if (!strcmp(argv[a], "--check") && a + 1 < argc) {
            mode = "check";
            name = argv[++a];
        } else if (!strcmp(argv[a], "--iters") && a + 1 < argc) {
            iters = strtoull(argv[++a], NULL, 10);
        } else if (!strcmp(argv[a], "--auto")) {
            autom = 1;
        } else if (!strcmp(argv[a], "--budget-ms") && a + 1 < argc) {
            budget_ms = strtod(argv[++a], NULL);
        } else if (!strcmp(argv[a], "--warmup") && a + 1 < argc) {
            warmup = strtoul(argv[++a], NULL, 10);
        } else if (!strcmp(argv[a], "--batches") && a + 1 < argc) {
            batches = strtoul(argv[++a], NULL, 10);
        } else {
            return hf_bench_usage(argv[0]);
        }
    }
    if (!mode || batches < 1 || batches > HF_BENCH_BATCHES || warmup > 1000000ul) {
        return hf_bench_usage(argv[0]);
    }

    char nop_name[64];
    snprintf(nop_name, sizeof nop_name, "%s.nop", tag);
    hf_bench_case_t nop;
    memset(&nop, 0, sizeof nop);
    nop.name = nop_name;
    nop.desc = "harness overhead per call (subtracted from the other rows)";
    nop.run = hf_bench_nop_run;

    if (!strcmp(mode, "list")) {
        for (size_t k = 0; k <= n_cases; ++k) {
            const hf_bench_case_t *c = k < n_cases ? &cases[k] : &nop;
            printf("case\t%s\t%s\n", c->name, c->desc ? c->desc : "");
            for (size_t q = 0; q < HF_BENCH_MAX_CMP; ++q) {
                const hf_bench_cmp_t *x = &c->cmp[q];
                if (!x->baseline && x->target == HF_BENCH_TARGET_NONE) {
                    continue;
                }
                printf("cmp\t%s\t%s\t%s\t%s\t%.17g\n", c->name, x->baseline ? x->baseline : "-",
                       x->metric == HF_BENCH_METRIC_NS ? "ns" : "ir",
                       hf_bench_target_str(x->target), x->target_value);
            }
        }
        return 0;
    }

    if (!strcmp(mode, "check-all")) {
        int failed = 0;
        for (size_t k = 0; k < n_cases; ++k) {
            const hf_bench_case_t *x = &cases[k];
            char note[256] = "(no check)";
            int rc = x->setup ? x->setup(x->ctx) : 0;
            if (rc != 0) {
                snprintf(note, sizeof note, "set-up failed");
            } else if (x->check) {
                rc = x->check(x->ctx, note, sizeof note);
            }
            printf("check\t%s\t%s\t%s\n", x->name, rc == 0 ? "ok" : "FAIL", note);
            failed += rc != 0;
        }
        printf("%d of %u checks failed\n", failed, (unsigned)n_cases);
        return failed ? 1 : 0;
    }

    const hf_bench_case_t *c = NULL;
    for (size_t k = 0; k <= n_cases && !c; ++k) {
        const hf_bench_case_t *cand = k < n_cases ? &cases[k] : &nop;
        if (!strcmp(cand->name, name)) {
            c = cand;
        }
    }
    if (!c) {
        fprintf(stderr, "%s: unknown case '%s' (try --list)\n", argv[0], name);
        return 3;
    }
    if (c->setup && c->setup(c->ctx) != 0) {
        fprintf(stderr, "%s: set-up of '%s' failed\n", argv[0], name);
        return 4;
    }

    if (!strcmp(mode, "check")) {
        char note[256] = "";
        int rc = c->check ? c->check(c->ctx, note, sizeof note) : 0;
        printf("check\t%s\t%s\t%s\n", c->name, rc == 0 ? "ok" : "FAIL",
               c->check ? note : "(no check)");
        return rc == 0 ? 0 : 1;
    }

    if (autom) {
        // Calibrate: double n until an untimed run of n calls exceeds 1/8 of the budget.
        uint64_t n = 1;
        for (;;) {
            const uint64_t t0 = hf_bench_now_ns();
            for (uint64_t k = 0; k < n; ++k) {
                c->run(c->ctx, (uint32_t)k);
            }
            const double dt_ms = (double)(hf_bench_now_ns() - t0) * 1e-6;
            if (dt_ms * 8.0 >= budget_ms || n >= (1ull << 32)) {
                iters = (uint64_t)((double)n * budget_ms / (dt_ms > 1e-6 ? dt_ms : 1e-6));
                break;
            }
            n *= 2;
        }
        // Long cases (ms per call): at least one call, and no more batches than calls.
        iters = iters < 1 ? 1 : iters;
        batches = batches > iters ? (unsigned long)iters : batches;
    }
    if (iters == 0) {
        return hf_bench_usage(argv[0]);
    }
    double lo = 0.0, hi = 0.0;
    const double med = hf_bench_time(c, iters, (uint32_t)warmup, (uint32_t)batches, &lo, &hi);
    printf("result\t%s\tns_per_call=%.3f\titers=%" PRIu64 "\tbatch_min=%.3f\tbatch_max=%.3f\n",
           c->name, med, iters, lo, hi);
    return 0;
}

/// Define main() for a bench program: HF_BENCH_MAIN(my_cases), my_cases a static array.
#define HF_BENCH_MAIN(table)                                                                       \
    int main(int argc, char **argv)                                                                \
    {                                                                                              \
        return hf_bench_main(argc, argv, HF_BENCH_PROGRAM, table,                                  \
                             sizeof(table) / sizeof((table)[0]));                                  \
    }

#ifdef __cplusplus
}
#endif
#endif
