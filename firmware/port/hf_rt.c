/// @file hf_rt.c
/// Real-time loop helpers (see hf_rt.h).
#include "hf_rt.h"

#include <errno.h>
#include <sched.h>
#include <string.h>
#include <sys/mman.h>
#include <time.h>

void hf_rt_hist_reset(hf_rt_hist_t *h)
{
    memset(h, 0, sizeof(*h));
}

static uint32_t hist_bin(int64_t us)
{
    if (us < HF_RT_HIST_FINE_US) {
        return (uint32_t)us;
    }
    if (us < HF_RT_HIST_MAX_US) {
        return (uint32_t)(HF_RT_HIST_FINE_US + (us - HF_RT_HIST_FINE_US) / 100);
    }
    return HF_RT_HIST_BINS - 1U;
}

/// Upper edge of bin b, us.
static uint32_t hist_upper_us(uint32_t b)
{
    if (b < HF_RT_HIST_FINE_US) {
        return b + 1U;
    }
    return HF_RT_HIST_FINE_US + (b - HF_RT_HIST_FINE_US + 1U) * 100U;
}

void hf_rt_hist_add(hf_rt_hist_t *h, int64_t us)
{
    if (us < 0) {
        us = 0;
    }
    h->bin[hist_bin(us)]++;
    h->n++;
    const uint32_t u = us > (int64_t)UINT32_MAX ? UINT32_MAX : (uint32_t)us;
    if (u > h->max_us) {
        h->max_us = u;
    }
}

uint32_t hf_rt_hist_quantile_us(const hf_rt_hist_t *h, double p)
{
    if (h->n == 0U) {
        return 0U;
    }
    if (!(p < 1.0)) { /* also NaN */
        return h->max_us;
    }
    if (p < 0.0) {
        p = 0.0;
    }
    /* rank of the wanted sample, 1-based: ceil(p n), at least 1 */
    uint64_t rank = (uint64_t)(p * (double)h->n);
    if ((double)rank < p * (double)h->n) {
        rank++;
    }
    if (rank == 0U) {
        rank = 1U;
    }
    uint64_t cum = 0;
    for (uint32_t b = 0; b < HF_RT_HIST_BINS; ++b) {
        cum += h->bin[b];
        if (cum >= rank) {
            if (b == HF_RT_HIST_BINS - 1U) {
                return h->max_us;
            }
            const uint32_t up = hist_upper_us(b);
            return up < h->max_us ? up : h->max_us;
        }
    }
    return h->max_us;
}

int64_t hf_rt_mono_ns(void)
{
    struct timespec ts;
    (void)clock_gettime(CLOCK_MONOTONIC, &ts);
    return (int64_t)ts.tv_sec * 1000000000 + (int64_t)ts.tv_nsec;
}

int64_t hf_rt_wall_us(void)
{
    struct timespec ts;
    (void)clock_gettime(CLOCK_REALTIME, &ts);
    return (int64_t)ts.tv_sec * 1000000 + (int64_t)ts.tv_nsec / 1000;
}

int hf_rt_period_start(hf_rt_period_t *p, int64_t period_ns)
{
    if (p == NULL || period_ns <= 0) {
        return -EINVAL;
    }
    memset(p, 0, sizeof(*p));
    p->period_ns = period_ns;
    p->next_ns = hf_rt_mono_ns() + period_ns;
    return 0;
}

int hf_rt_period_wait(hf_rt_period_t *p)
{
    const int64_t now = hf_rt_mono_ns();
    if (now > p->next_ns) {
        /* The work ended after this release: skip to the first release still ahead. */
        const int64_t late = now - p->next_ns;
        const int64_t k = late / p->period_ns + 1;
        p->overruns++;
        p->skipped += (uint64_t)k;
        p->next_ns += k * p->period_ns;
    }
    struct timespec ts;
    ts.tv_sec = (time_t)(p->next_ns / 1000000000);
    ts.tv_nsec = (long)(p->next_ns % 1000000000);
    const int rc = clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, NULL);
    if (rc != 0) {
        return -rc; /* clock_nanosleep returns the error number, it does not set errno */
    }
    const int64_t lat_us = (hf_rt_mono_ns() - p->next_ns) / 1000;
    p->last_latency_us = lat_us < 0 ? 0 : lat_us;
    hf_rt_hist_add(&p->hist, p->last_latency_us);
    p->releases++;
    p->next_ns += p->period_ns;
    return 0;
}

/// Touch `bytes` of stack so that the pages are mapped (and locked, after mlockall).
static void prefault_stack(size_t bytes)
{
    volatile unsigned char buf[4096];
    for (size_t i = 0; i < sizeof(buf); i += 64) {
        buf[i] = 0;
    }
    if (bytes > sizeof(buf)) {
        prefault_stack(bytes - sizeof(buf));
    }
    buf[0] = buf[sizeof(buf) - 1];
}

hf_rt_setup_t hf_rt_setup(int priority, size_t stack_bytes)
{
    hf_rt_setup_t r;
    memset(&r, 0, sizeof(r));
    const int lo = sched_get_priority_min(SCHED_FIFO), hi = sched_get_priority_max(SCHED_FIFO);
    struct sched_param sp;
    memset(&sp, 0, sizeof(sp));
    sp.sched_priority = priority < lo ? lo : (priority > hi ? hi : priority);
    if (sched_setscheduler(0, SCHED_FIFO, &sp) == 0) {
        r.fifo = true;
    } else {
        r.fifo_errno = errno;
    }
    if (mlockall(MCL_CURRENT | MCL_FUTURE) == 0) {
        r.locked = true;
    } else {
        r.locked_errno = errno;
    }
    prefault_stack(stack_bytes);
    return r;
}
