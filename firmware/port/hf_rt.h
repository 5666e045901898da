/// @file hf_rt.h
/// Real-time loop helpers for Linux (POSIX, C99): clocks, an absolute-time periodic release
/// (clock_nanosleep TIMER_ABSTIME on CLOCK_MONOTONIC) with overrun and release-latency
/// accounting, a fixed-size latency histogram with percentiles (no heap), and the usual
/// process set-up for a control loop (SCHED_FIFO, mlockall, stack pre-fault).
///
/// Release latency ("jitter") is the time from the scheduled release instant to the moment the
/// loop is running again after clock_nanosleep, in microseconds (>= 0). An overrun is a period
/// whose work ended after the next release instant; the loop then skips the releases it missed
/// (no burst of catch-up ticks) and counts them.
#ifndef HF_RT_H
#define HF_RT_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/// Histogram resolution: 1 us bins below HF_RT_HIST_FINE_US, 100 us bins up to
/// HF_RT_HIST_MAX_US, one overflow bin above.
#define HF_RT_HIST_FINE_US 1000
#define HF_RT_HIST_MAX_US  100000
#define HF_RT_HIST_BINS    (HF_RT_HIST_FINE_US + (HF_RT_HIST_MAX_US - HF_RT_HIST_FINE_US) / 100 + 1)

/// Latency histogram (caller-owned, about 8 kB). Zero-initialise or hf_rt_hist_reset.
typedef struct {
    uint32_t bin[HF_RT_HIST_BINS];
    uint64_t n;      ///< samples recorded
    uint32_t max_us; ///< largest sample, exact (saturated at UINT32_MAX)
} hf_rt_hist_t;

/// Clear the histogram.
void hf_rt_hist_reset(hf_rt_hist_t *h);

/// Record one sample, us (negative values count as 0). O(1).
void hf_rt_hist_add(hf_rt_hist_t *h, int64_t us);

/// The p-quantile (0 <= p <= 1) of the recorded samples, us: the upper edge of the bin holding
/// the ceil(p n)-th smallest sample (so never below the true quantile; exact to 1 us below
/// 1 ms, to 100 us below 100 ms); the exact maximum for p = 1 or for samples in the overflow
/// bin. 0 when empty. O(HF_RT_HIST_BINS).
uint32_t hf_rt_hist_quantile_us(const hf_rt_hist_t *h, double p);

/// CLOCK_MONOTONIC, nanoseconds.
int64_t hf_rt_mono_ns(void);

/// CLOCK_REALTIME, microseconds since the Unix epoch.
int64_t hf_rt_wall_us(void);

/// Periodic release state (caller-owned).
typedef struct {
    int64_t period_ns; ///< > 0
    int64_t next_ns;   ///< next release instant, CLOCK_MONOTONIC ns
    uint64_t releases; ///< releases so far
    uint64_t overruns; ///< periods whose work ended after the next release
    uint64_t skipped;  ///< releases skipped because of overruns
    int64_t last_latency_us;
    hf_rt_hist_t hist; ///< release latencies
} hf_rt_period_t;

/// Start a periodic release with the first release one period from now. -EINVAL when
/// period_ns <= 0 or p is NULL, else 0.
int hf_rt_period_start(hf_rt_period_t *p, int64_t period_ns);

/// Sleep until the next release instant (absolute, so errors do not accumulate), then record
/// the release latency and advance the release by one period. If the release instant has
/// already passed when this is called (the work overran), count an overrun, move the release to
/// the next instant still in the future (counting the skipped ones) and sleep until that one.
/// Returns 0 after a release, -EINTR when a signal interrupted the sleep (the release is not
/// consumed; call again), another negative errno from clock_nanosleep otherwise.
int hf_rt_period_wait(hf_rt_period_t *p);

/// What hf_rt_setup achieved.
typedef struct {
    bool fifo;        ///< SCHED_FIFO set
    bool locked;      ///< mlockall(MCL_CURRENT | MCL_FUTURE) succeeded
    int fifo_errno;   ///< errno of sched_setscheduler when it failed, else 0
    int locked_errno; ///< errno of mlockall when it failed, else 0
} hf_rt_setup_t;

/// Real-time set-up of the calling process: SCHED_FIFO at `priority` (1..99; clamped to the
/// system's range), mlockall(MCL_CURRENT | MCL_FUTURE), and pre-faulting `stack_bytes` of
/// stack so the loop takes no page fault there later. Either may be refused (no
/// CAP_SYS_NICE / CAP_IPC_LOCK, RLIMIT_RTPRIO / RLIMIT_MEMLOCK): the result says which and why;
/// the caller decides how to report it. Never fails as a whole.
hf_rt_setup_t hf_rt_setup(int priority, size_t stack_bytes);

#ifdef __cplusplus
}
#endif
#endif
