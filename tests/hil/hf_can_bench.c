/// @file hf_can_bench.c
/// Throughput and latency of the holdfast CAN transport on a real SocketCAN interface (vcan),
/// for tools/bench_can.py (docs/benchmarks-can.md). The transport is the code the controller and
/// the plant use: can/hf_can_socket (raw sockets, non-blocking writes, filtered reads with
/// timestamps) and can/hf_can_codec (ThrCmd frames packed with Counter and CRC, unpacked and the
/// counter sequence checked on receipt).
///
///   hf_can_bench IFACE rate N FPS   a sender process writes N ThrCmd frames (16 identifiers in
///                                   turn) at FPS frames/s (0 = as fast as it can); a receiver
///                                   process reads, unpacks and sequence-checks them. One JSON
///                                   line: sent, dropped at the sender (ENOBUFS), received, lost
///                                   (counter gaps + frames never seen), refused, rates.
///   hf_can_bench IFACE rate N FPS fd  the same with CAN FD (the sockets' cfg.fd and cfg.brs:
///                                   struct canfd_frame, FDF + BRS, the same 8-byte frames; the
///                                   interface needs MTU 72). The JSON line has "fd" and the
///                                   payload bytes/s received.
///   hf_can_bench IFACE latency N    one process writes N frames, 1 ms apart, and reads each back
///                                   on its receive socket: latency = the socket's receive
///                                   timestamp - CLOCK_REALTIME just before the write. One JSON
///                                   line: p50, p99, max in microseconds.
/// Exit 0 after a run (the figures are the result), 2 on a usage error, 1 when a socket fails.
#include <errno.h>
#include <math.h>
#include <poll.h>
#include <signal.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "hf_can_codec.h"
#include "hf_can_socket.h"

enum { N_IDS = 16 };

static bool g_fd; ///< CAN FD frames (the trailing "fd" argument)

static int64_t now_ns(clockid_t c)
{
    struct timespec ts;
    (void)clock_gettime(c, &ts);
    return (int64_t)ts.tv_sec * 1000000000 + (int64_t)ts.tv_nsec;
}

static void sleep_until_ns(int64_t t_ns)
{
    for (;;) {
        const int64_t d = t_ns - now_ns(CLOCK_MONOTONIC);
        if (d <= 0) {
            return;
        }
        if (d > 200000) { // coarse sleep, then spin the last 0.2 ms
            struct timespec ts = {0, (long)(d - 100000)};
            (void)nanosleep(&ts, NULL);
        }
    }
}

/// The k-th frame of a run: thruster k mod 16, thrust set point from k, its id's counter.
static int make_frame(uint64_t k, uint8_t counters[N_IDS], hf_can_frame_t *f)
{
    hf_can_thr_cmd_t c;
    memset(&c, 0, sizeof c);
    c.thruster = (uint8_t)(k % N_IDS);
    c.sp_mode = HF_CAN_SP_THRUST;
    c.thrust_N = (float)(k % 100000u) * 0.25f;
    c.speed_rps = NAN;
    c.angle_rad = 0.0f;
    c.enable = true;
    c.ctrl_mode = HF_CAN_MODE_DP;
    c.counter = counters[c.thruster];
    counters[c.thruster] = (uint8_t)((counters[c.thruster] + 1u) & 15u);
    return hf_can_pack_thr_cmd(&c, f) == HF_CAN_OK ? 0 : -1;
}

static int open_pair(const char *ifc, hf_can_socket_t *tx, hf_can_socket_t *rx)
{
    uint32_t ids[N_IDS];
    for (uint32_t i = 0; i < N_IDS; ++i) {
        ids[i] = HF_CAN_ID_THR_CMD + i;
    }
    hf_can_socket_config_t ct = {ifc, false, NULL, 0, false, 0, g_fd, g_fd};
    hf_can_socket_config_t cr = {ifc, true, ids, N_IDS, true, 0, g_fd, g_fd};
    if (tx != NULL && hf_can_socket_open(tx, &ct, NULL) != HF_CAN_SOCK_OK) {
        (void)fprintf(stderr, "hf_can_bench: tx socket on %s: %s\n", ifc, strerror(tx->last_errno));
        return -1;
    }
    if (rx != NULL && hf_can_socket_open(rx, &cr, NULL) != HF_CAN_SOCK_OK) {
        (void)fprintf(stderr, "hf_can_bench: rx socket on %s: %s\n", ifc, strerror(rx->last_errno));
        return -1;
    }
    return 0;
}

typedef struct {
    uint64_t received;
    uint64_t refused;
    uint64_t lost;
    uint64_t repeats;
    uint64_t fd_frames;
    int64_t first_ns;
    int64_t last_ns;
} rx_result_t;

/// The receiver: until 1 s passes without a frame (after the first; 30 s before it).
static void receiver(const char *ifc, int out_fd, int ready_fd)
{
    hf_can_socket_t rx;
    rx_result_t r;
    memset(&r, 0, sizeof r);
    if (open_pair(ifc, NULL, &rx) != 0) {
        _exit(1);
    }
    hf_can_seq_t seq[N_IDS];
    const hf_can_seq_config_t sc = {14, 0};
    for (unsigned i = 0; i < N_IDS; ++i) {
        (void)hf_can_seq_init(&seq[i], &sc);
    }
    const char one = 1;
    (void)!write(ready_fd, &one, 1);
    struct pollfd p = {rx.fd, POLLIN, 0};
    for (;;) {
        const int n = poll(&p, 1, r.received ? 1000 : 30000);
        if (n <= 0) {
            break;
        }
        for (;;) {
            hf_can_frame_t f;
            int64_t ts = -1;
            const hf_can_sock_status_t st = hf_can_socket_recv(&rx, &f, &ts);
            if (st != HF_CAN_SOCK_OK) {
                break;
            }
            hf_can_thr_cmd_t c;
            const int64_t t = now_ns(CLOCK_MONOTONIC);
            r.first_ns = r.received ? r.first_ns : t;
            r.last_ns = t;
            ++r.received;
            r.fd_frames += rx.last_rx_fd ? 1u : 0u;
            if (hf_can_unpack_thr_cmd(&f, &c) != HF_CAN_OK ||
                hf_can_seq_check(&seq[c.thruster], c.counter) != HF_CAN_OK) {
                ++r.refused;
            }
        }
    }
    for (unsigned i = 0; i < N_IDS; ++i) {
        r.lost += seq[i].n_lost;
        r.repeats += seq[i].n_repeat;
    }
    (void)!write(out_fd, &r, sizeof r);
    hf_can_socket_close(&rx);
    _exit(0);
}

static int run_rate(const char *ifc, uint64_t n, double fps)
{
    int res_pipe[2], ready_pipe[2];
    if (pipe(res_pipe) != 0 || pipe(ready_pipe) != 0) {
        return 1;
    }
    const pid_t pid = fork();
    if (pid < 0) {
        return 1;
    }
    if (pid == 0) {
        receiver(ifc, res_pipe[1], ready_pipe[1]);
    }
    char c;
    if (read(ready_pipe[0], &c, 1) != 1) {
        return 1;
    }
    hf_can_socket_t tx;
    if (open_pair(ifc, &tx, NULL) != 0) {
        (void)kill(pid, SIGTERM);
        return 1;
    }
    uint8_t counters[N_IDS] = {0};
    const int64_t t0 = now_ns(CLOCK_MONOTONIC);
    for (uint64_t k = 0; k < n; ++k) {
        hf_can_frame_t f;
        if (make_frame(k, counters, &f) != 0) {
            return 1;
        }
        if (fps > 0.0) {
            sleep_until_ns(t0 + (int64_t)((double)k * 1e9 / fps));
        }
        (void)hf_can_socket_send(&tx, &f);
    }
    const int64_t t1 = now_ns(CLOCK_MONOTONIC);
    rx_result_t r;
    memset(&r, 0, sizeof r);
    const ssize_t got = read(res_pipe[0], &r, sizeof r);
    int status = 0;
    (void)waitpid(pid, &status, 0);
    if (got != (ssize_t)sizeof r) {
        (void)fprintf(stderr, "hf_can_bench: no result from the receiver\n");
        return 1;
    }
    const double tx_s = (double)(t1 - t0) / 1e9;
    const double rx_s = (double)(r.last_ns - r.first_ns) / 1e9;
    const uint64_t sent = tx.counters.tx_frames;
    // frames written but never read: their counters' gaps count only the ones between two
    // received frames, so missing ones are counted from the totals
    const uint64_t missing = sent > r.received ? sent - r.received : 0;
    const double rx_fps = rx_s > 0 ? (double)r.received / rx_s : 0.0;
    (void)printf("{\"mode\": \"rate\", \"fd\": %s, \"frames\": %llu, \"target_fps\": %.0f, "
                 "\"sent\": %llu, \"dropped_at_sender\": %u, \"tx_errors\": %u, \"received\": "
                 "%llu, \"received_fd\": %llu, \"missing\": %llu, \"counter_gaps\": %llu, "
                 "\"refused\": %llu, \"tx_s\": %.6f, \"tx_fps\": %.1f, \"rx_s\": %.6f, "
                 "\"rx_fps\": %.1f, \"rx_payload_bytes_s\": %.0f}\n",
                 g_fd ? "true" : "false", (unsigned long long)n, fps, (unsigned long long)sent,
                 tx.counters.tx_dropped, tx.counters.tx_errors, (unsigned long long)r.received,
                 (unsigned long long)r.fd_frames, (unsigned long long)missing,
                 (unsigned long long)r.lost, (unsigned long long)r.refused, tx_s,
                 tx_s > 0 ? (double)sent / tx_s : 0.0, rx_s, rx_fps, rx_fps * 8.0);
    hf_can_socket_close(&tx);
    return 0;
}

static int cmp_i64(const void *a, const void *b)
{
    const int64_t x = *(const int64_t *)a, y = *(const int64_t *)b;
    return (x > y) - (x < y);
}

static int run_latency(const char *ifc, uint64_t n)
{
    hf_can_socket_t tx, rx;
    if (open_pair(ifc, &tx, &rx) != 0) {
        return 1;
    }
    if (!rx.timestamps) {
        (void)fprintf(stderr, "hf_can_bench: the kernel gives no receive timestamps\n");
        return 1;
    }
    int64_t *lat = calloc((size_t)n, sizeof *lat);
    if (lat == NULL) {
        return 1;
    }
    uint8_t counters[N_IDS] = {0};
    uint64_t m = 0, lost = 0;
    for (uint64_t k = 0; k < n; ++k) {
        hf_can_frame_t f, g;
        if (make_frame(k, counters, &f) != 0) {
            free(lat);
            return 1;
        }
        const int64_t t_tx = now_ns(CLOCK_REALTIME);
        if (hf_can_socket_send(&tx, &f) != HF_CAN_SOCK_OK) {
            ++lost;
            continue;
        }
        struct pollfd p = {rx.fd, POLLIN, 0};
        int64_t ts = -1;
        bool got = false;
        while (!got && poll(&p, 1, 1000) > 0) {
            if (hf_can_socket_recv(&rx, &g, &ts) == HF_CAN_SOCK_OK && g.id == f.id &&
                memcmp(g.data, f.data, 8) == 0) {
                got = true;
            }
        }
        if (!got || ts < 0) {
            ++lost;
            continue;
        }
        lat[m++] = ts - t_tx;
        struct timespec gap = {0, 1000000};
        (void)nanosleep(&gap, NULL);
    }
    qsort(lat, (size_t)m, sizeof *lat, cmp_i64);
    const double nan = (double)NAN;
    const uint64_t i50 = m / 2, i99 = (m * 99) / 100 < m ? (m * 99) / 100 : m - 1;
    const double p50 = m ? (double)lat[i50] / 1e3 : nan;
    const double p99 = m ? (double)lat[i99] / 1e3 : nan;
    const double mx = m ? (double)lat[m - 1] / 1e3 : nan;
    (void)printf("{\"mode\": \"latency\", \"frames\": %llu, \"measured\": %llu, \"lost\": %llu, "
                 "\"p50_us\": %.1f, \"p99_us\": %.1f, \"max_us\": %.1f}\n",
                 (unsigned long long)n, (unsigned long long)m, (unsigned long long)lost, p50, p99,
                 mx);
    free(lat);
    hf_can_socket_close(&tx);
    hf_can_socket_close(&rx);
    return 0;
}

/// A whole decimal number > 0 (and at most 1e9), or -1.
static long long parse_count(const char *s)
{
    char *end = NULL;
    errno = 0;
    const long long v = strtoll(s, &end, 10);
    return (errno != 0 || end == s || *end != '\0' || v <= 0 || v > 1000000000LL) ? -1 : v;
}

int main(int argc, char **argv)
{
    if (argc == 6 && strcmp(argv[5], "fd") == 0) {
        g_fd = true;
        --argc;
    }
    if (argc == 5 && strcmp(argv[2], "rate") == 0) {
        const long long n = parse_count(argv[3]);
        char *end = NULL;
        errno = 0;
        const double fps = strtod(argv[4], &end);
        if (n <= 0 || errno != 0 || end == argv[4] || *end != '\0' || !(fps >= 0.0) || fps > 1e7) {
            (void)fprintf(stderr,
                          "hf_can_bench: rate N FPS: N a whole number > 0, 0 <= FPS <= 1e7\n");
            return 2;
        }
        return run_rate(argv[1], (uint64_t)n, fps);
    }
    if (argc == 4 && strcmp(argv[2], "latency") == 0) {
        const long long n = parse_count(argv[3]);
        if (n <= 0) {
            (void)fprintf(stderr, "hf_can_bench: latency N: N a whole number > 0\n");
            return 2;
        }
        return run_latency(argv[1], (uint64_t)n);
    }
    (void)fprintf(stderr, "usage: hf_can_bench IFACE rate N FPS [fd] | IFACE latency N\n");
    return 2;
}
