// hf_rt (firmware/port/hf_rt.h): the latency histogram's quantiles against the exact order
// statistics of the same samples, and the periodic release's overrun accounting. No timing
// window is asserted: only inequalities that hold however slow the machine is.
#include <errno.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <cmocka.h>

#include "hf_rt.h"

static uint64_t g_rng = 0x9E3779B97F4A7C15ull;
static uint32_t rnd(void)
{
    g_rng ^= g_rng << 13;
    g_rng ^= g_rng >> 7;
    g_rng ^= g_rng << 17;
    return (uint32_t)(g_rng >> 16);
}

static int cmp_i64(const void *a, const void *b)
{
    const int64_t x = *(const int64_t *)a, y = *(const int64_t *)b;
    return (x > y) - (x < y);
}

static hf_rt_hist_t g_h;
static int64_t g_s[20000];

/// Exact p-quantile: the ceil(p n)-th smallest.
static int64_t exact_quantile(size_t n, double p)
{
    size_t rank = (size_t)(p * (double)n);
    if ((double)rank < p * (double)n) {
        rank++;
    }
    if (rank == 0) {
        rank = 1;
    }
    return g_s[rank - 1];
}

static void test_rt__histogram_quantiles_bound_the_exact_ones(void **state)
{
    (void)state;
    const double ps[] = {0.0, 0.1, 0.5, 0.9, 0.99, 0.999, 1.0};
    for (int trial = 0; trial < 20; ++trial) {
        hf_rt_hist_reset(&g_h);
        const size_t n = 1 + rnd() % 20000U;
        for (size_t i = 0; i < n; ++i) {
            /* a heavy tail: mostly tens of us, some ms, a few beyond 100 ms */
            const uint32_t u = rnd() % 1000U;
            int64_t v = (int64_t)(rnd() % 80U);
            if (u > 900U) {
                v = (int64_t)(rnd() % 20000U);
            }
            if (u > 995U) {
                v = 100000 + (int64_t)(rnd() % 500000U);
            }
            g_s[i] = v;
            hf_rt_hist_add(&g_h, v);
        }
        qsort(g_s, n, sizeof(g_s[0]), cmp_i64);
        assert_int_equal(g_h.n, n);
        assert_int_equal(g_h.max_us, (uint32_t)g_s[n - 1]);
        for (size_t k = 0; k < sizeof(ps) / sizeof(ps[0]); ++k) {
            const int64_t ex = exact_quantile(n, ps[k]);
            const int64_t q = (int64_t)hf_rt_hist_quantile_us(&g_h, ps[k]);
            /* never below the true value; above it by at most the bin width */
            assert_true(q >= ex);
            /* above the top bin the quantile is the exact maximum (documented) */
            const int64_t width =
                ex < HF_RT_HIST_FINE_US ? 1 : (ex < HF_RT_HIST_MAX_US ? 100 : INT64_MAX);
            assert_true(q - ex <= width);
        }
    }
    hf_rt_hist_reset(&g_h);
    assert_int_equal(hf_rt_hist_quantile_us(&g_h, 0.5), 0);
    hf_rt_hist_add(&g_h, -5); /* negative latency counts as 0 */
    assert_int_equal(hf_rt_hist_quantile_us(&g_h, 1.0), 0);
}

static void test_rt__period_counts_an_overrun_and_skips_missed_releases(void **state)
{
    (void)state;
    static hf_rt_period_t p;
    assert_int_equal(hf_rt_period_start(&p, 0), -EINVAL);
    assert_int_equal(hf_rt_period_start(&p, 5000000), 0); /* 5 ms */
    assert_int_equal(hf_rt_period_wait(&p), 0);
    assert_int_equal(p.releases, 1);
    const int64_t next = p.next_ns;
    /* work for 30 ms: past at least 5 release instants */
    const struct timespec ts = {0, 30000000};
    while (nanosleep(&ts, NULL) != 0) {
    }
    assert_int_equal(hf_rt_period_wait(&p), 0);
    assert_int_equal(p.overruns, 1);
    assert_true(p.skipped >= 5);
    assert_int_equal(p.releases, 2);
    /* releases stay on the original grid (absolute time, no drift) */
    assert_int_equal((p.next_ns - next) % 5000000, 0);
    assert_true(p.hist.n == 2);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_rt__histogram_quantiles_bound_the_exact_ones),
        cmocka_unit_test(test_rt__period_counts_an_overrun_and_skips_missed_releases),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
