/// @file loop_lcm.c
/// LCM round-trip probe for the closed-loop benchmarks (docs/benchmarks-loop.md). Two roles:
///
///   loop_lcm client --thrusters K [--url U] [--period-s T] [--n N] [--warmup W]
///       plays hf-plant's lockstep role against a controller (the real hf-controller
///       --lockstep, or `loop_lcm echo`): per round it publishes HF_THR_FB (K thrusters, all
///       ready), then HF_MEAS with seq k and sim time k T (a body origin a few metres off the
///       DP set point, so the controller's core does real work), and waits for the
///       HF_CMD with the same seq. The DP set point (HF_SETPOINT) goes out with every
///       measurement until the first command arrives, as hf-plant publishes its mission. Each
///       round is timed from just before the HF_MEAS publication to the arrival of its HF_CMD
///       (CLOCK_MONOTONIC; hf-plant's reply wait is measured the same way).
///       Prints one line:
///         result lcm n=N wall_s= p50_us= p99_us= max_us= mean_us= cmds_seen=
///                bytes_fb= bytes_meas= bytes_cmd= bytes_status=
///       (bytes_*: the UDP payload LCM sends for each message, its header included; the raw
///       UDP probe loop_udp uses these sizes).
///
///   loop_lcm echo --thrusters K [--url U]
///       a trivial controller: answers every HF_MEAS with an all-zero HF_CMD (K thrusters,
///       all enabled, the measurement's seq) and a zeroed HF_STATUS, as hf-controller
///       publishes both. Runs until SIGINT / SIGTERM, then prints how many it answered.
///
///   loop_lcm sizes
///       prints the bytes_* part of the client's line only (no LCM needed).
///
/// Both print "ready" on stderr once subscribed. Exit status 0, 1 on an LCM error or a round
/// without an answer within 2 s (5 tries for the first), 2 on a usage error. Only for use
/// inside `unshare -n` with the loopback multicast route (tools/bench_loop.py does this).
#define _GNU_SOURCE
#include <errno.h>
#include <math.h>
#include <poll.h>
#include <signal.h>
#include <stdbool.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <lcm/lcm.h>

#include "hf_lcm_channels.h"
#include "holdfast_controller_status_t.h"
#include "holdfast_measurement_t.h"
#include "holdfast_setpoint_t.h"
#include "holdfast_thruster_command_t.h"
#include "holdfast_thruster_feedback_t.h"

/// Encode buffer, bytes (every holdfast message is below 1.5 kB).
#define TX_BYTES 4096
/// LCM's short-message header on the wire: magic (4), sequence number (4), channel, NUL.
#define LCM_HDR_BYTES(ch) (8 + (int)strlen(ch) + 1)

static volatile sig_atomic_t g_stop = 0;

static void on_signal(int sig)
{
    g_stop = sig;
}

static int64_t mono_ns(void)
{
    struct timespec ts;
    (void)clock_gettime(CLOCK_MONOTONIC, &ts);
    return (int64_t)ts.tv_sec * 1000000000 + (int64_t)ts.tv_nsec;
}

static int64_t wall_us(void)
{
    struct timespec ts;
    (void)clock_gettime(CLOCK_REALTIME, &ts);
    return (int64_t)ts.tv_sec * 1000000 + (int64_t)ts.tv_nsec / 1000;
}

typedef struct {
    lcm_t *lcm;
    int thrusters;
    int64_t want_seq; ///< client: the seq being waited for
    bool got;         ///< client: its HF_CMD arrived
    long n_cmd;       ///< client: HF_CMD received (any seq)
    long answered;    ///< echo: measurements answered
    int errors;
    uint8_t tx[TX_BYTES];
} ctx_t;

/// Wait up to timeout_ms for traffic and dispatch it; 0, -1 on an LCM error.
static int pump(ctx_t *c, int timeout_ms)
{
    struct pollfd p = {lcm_get_fileno(c->lcm), POLLIN, 0};
    const int r = poll(&p, 1, timeout_ms);
    if (r < 0) {
        return errno == EINTR ? 0 : -1;
    }
    if (r > 0 && (p.revents & POLLIN)) {
        return lcm_handle(c->lcm) == 0 ? 0 : -1;
    }
    return 0;
}

/* ---- echo: a trivial controller ----------------------------------------------------------- */

static void on_meas(const lcm_recv_buf_t *rb, const char *ch, void *user)
{
    (void)ch;
    ctx_t *c = user;
    holdfast_measurement_t m;
    if (holdfast_measurement_t_decode(rb->data, 0, (int)rb->data_size, &m) < 0) {
        c->errors++;
        return;
    }
    holdfast_thruster_command_t cmd;
    memset(&cmd, 0, sizeof cmd);
    cmd.timestamp_us = wall_us();
    cmd.meas_sim_time_us = m.sim_time_us;
    cmd.seq = m.seq;
    cmd.n_thrusters = c->thrusters;
    cmd.mode = HOLDFAST_THRUSTER_COMMAND_T_MODE_DP;
    cmd.enabled_mask = (int32_t)((1U << (unsigned)c->thrusters) - 1U);
    int n = holdfast_thruster_command_t_encode(c->tx, 0, TX_BYTES, &cmd);
    if (n < 0 || lcm_publish(c->lcm, HF_LCM_CHAN_CMD, c->tx, (unsigned)n) != 0) {
        c->errors++;
        return;
    }
    holdfast_controller_status_t st;
    memset(&st, 0, sizeof st);
    st.timestamp_us = cmd.timestamp_us;
    n = holdfast_controller_status_t_encode(c->tx, 0, TX_BYTES, &st);
    if (n < 0 || lcm_publish(c->lcm, HF_LCM_CHAN_STATUS, c->tx, (unsigned)n) != 0) {
        c->errors++;
        return;
    }
    c->answered++;
}

static int run_echo(ctx_t *c)
{
    if (lcm_subscribe(c->lcm, HF_LCM_CHAN_MEAS, on_meas, c) == NULL) {
        (void)fprintf(stderr, "loop_lcm echo: subscribe failed\n");
        return 1;
    }
    (void)fprintf(stderr, "loop_lcm echo: ready\n");
    while (!g_stop) {
        if (pump(c, 200) != 0) {
            (void)fprintf(stderr, "loop_lcm echo: LCM receive failed\n");
            return 1;
        }
    }
    (void)fprintf(stderr, "loop_lcm echo: answered %ld, errors %d\n", c->answered, c->errors);
    return c->errors != 0;
}

/* ---- client: hf-plant's side ------------------------------------------------------------- */

static void on_cmd(const lcm_recv_buf_t *rb, const char *ch, void *user)
{
    (void)ch;
    ctx_t *c = user;
    holdfast_thruster_command_t cmd;
    if (holdfast_thruster_command_t_decode(rb->data, 0, (int)rb->data_size, &cmd) < 0) {
        c->errors++;
        return;
    }
    c->n_cmd++;
    if (cmd.seq == c->want_seq) {
        c->got = true;
    }
}

static int publish(ctx_t *c, const char *ch, int n)
{
    if (n < 0 || lcm_publish(c->lcm, ch, c->tx, (unsigned)n) != 0) {
        (void)fprintf(stderr, "loop_lcm client: publish on %s failed\n", ch);
        return -1;
    }
    return 0;
}

static double wrap_pi(double a)
{
    a = fmod(a + M_PI, 2.0 * M_PI);
    return (a < 0.0 ? a + 2.0 * M_PI : a) - M_PI;
}

/// One round: HF_THR_FB, (HF_SETPOINT until answered), HF_MEAS seq; wait for HF_CMD seq.
/// Returns the round trip in ns, -1 when none came within 2 s, -2 on an LCM error.
static int64_t round_trip(ctx_t *c, int64_t seq, double period_s, bool mission)
{
    holdfast_thruster_feedback_t fb;
    memset(&fb, 0, sizeof fb);
    fb.timestamp_us = wall_us();
    fb.sim_time_us = llround((double)seq * period_s * 1e6);
    fb.n_thrusters = c->thrusters;
    if (publish(c, HF_LCM_CHAN_FEEDBACK,
                holdfast_thruster_feedback_t_encode(c->tx, 0, TX_BYTES, &fb)) != 0) {
        return -2;
    }
    if (mission) {
        holdfast_setpoint_t sp;
        memset(&sp, 0, sizeof sp);
        sp.timestamp_us = wall_us();
        sp.mode = HOLDFAST_SETPOINT_T_MODE_DP;
        sp.pos_ned_m[0] = 0.0;
        sp.pos_ned_m[1] = 0.0;
        sp.heading_rad = M_PI;
        sp.depth_m = NAN;
        sp.max_speed[0] = sp.max_speed[1] = sp.max_speed[2] = NAN;
        if (publish(c, HF_LCM_CHAN_SETPOINT, holdfast_setpoint_t_encode(c->tx, 0, TX_BYTES, &sp)) !=
            0) {
            return -2;
        }
    }
    /* Body origin 5 m north and 3 m east of where the BLS is on target (120 m north of it,
     * heading 180 deg, as in tanker_env1_all.toml), heading 0.01 rad off, each moving by a
     * little (1 m, 0.005 rad): a standing error, so the controller's core computes and
     * allocates real thrust; larger swings (3 m) make the estimator reject fixes. */
    const double k = (double)seq;
    holdfast_measurement_t m;
    memset(&m, 0, sizeof m);
    m.sim_time_us = llround(k * period_s * 1e6);
    m.seq = seq;
    m.pos_ned_m[0] = 125.0 + 1.0 * sin(2.0 * M_PI * k / 400.0);
    m.pos_ned_m[1] = 3.0 + 1.0 * sin(2.0 * M_PI * k / 300.0);
    m.heading_rad = wrap_pi(M_PI + 0.01 + 0.005 * sin(2.0 * M_PI * k / 500.0));
    m.depth_m = NAN;
    m.wind_speed_m_s = NAN;
    m.wind_from_body_rad = NAN;
    m.valid = HOLDFAST_MEASUREMENT_T_VALID_POS | HOLDFAST_MEASUREMENT_T_VALID_HEADING |
              HOLDFAST_MEASUREMENT_T_VALID_VEL | HOLDFAST_MEASUREMENT_T_VALID_YAW_RATE;
    /* position at 1 Hz under 2 Hz measurements, as hf-plant's tanker sensors */
    m.fresh = m.valid & ~((seq % 2) ? HOLDFAST_MEASUREMENT_T_VALID_POS : 0);
    c->want_seq = seq;
    c->got = false;
    const int64_t t0 = mono_ns();
    m.timestamp_us = wall_us();
    if (publish(c, HF_LCM_CHAN_MEAS, holdfast_measurement_t_encode(c->tx, 0, TX_BYTES, &m)) != 0) {
        return -2;
    }
    const int64_t deadline = t0 + 2000000000LL;
    while (!c->got && !g_stop) {
        const int64_t left_ms = (deadline - mono_ns()) / 1000000;
        if (left_ms <= 0) {
            return -1;
        }
        if (pump(c, (int)left_ms) != 0) {
            return -2;
        }
    }
    return c->got ? mono_ns() - t0 : -1;
}

/// The UDP payload LCM sends for each message of one round (header included), one line.
static void print_sizes(void)
{
    holdfast_measurement_t m0;
    holdfast_thruster_feedback_t f0;
    holdfast_thruster_command_t c0;
    holdfast_controller_status_t s0;
    memset(&m0, 0, sizeof m0);
    memset(&f0, 0, sizeof f0);
    memset(&c0, 0, sizeof c0);
    memset(&s0, 0, sizeof s0);
    (void)printf(
        "bytes_fb=%d bytes_meas=%d bytes_cmd=%d bytes_status=%d\n",
        LCM_HDR_BYTES(HF_LCM_CHAN_FEEDBACK) + holdfast_thruster_feedback_t_encoded_size(&f0),
        LCM_HDR_BYTES(HF_LCM_CHAN_MEAS) + holdfast_measurement_t_encoded_size(&m0),
        LCM_HDR_BYTES(HF_LCM_CHAN_CMD) + holdfast_thruster_command_t_encoded_size(&c0),
        LCM_HDR_BYTES(HF_LCM_CHAN_STATUS) + holdfast_controller_status_t_encoded_size(&s0));
}

static int cmp_i64(const void *a, const void *b)
{
    const int64_t x = *(const int64_t *)a, y = *(const int64_t *)b;
    return (x > y) - (x < y);
}

static int run_client(ctx_t *c, double period_s, long n, long warmup)
{
    if (lcm_subscribe(c->lcm, HF_LCM_CHAN_CMD, on_cmd, c) == NULL) {
        (void)fprintf(stderr, "loop_lcm client: subscribe failed\n");
        return 1;
    }
    (void)fprintf(stderr, "loop_lcm client: ready\n");
    int64_t *rt = malloc(sizeof(int64_t) * (size_t)n);
    if (rt == NULL) {
        return 1;
    }
    int64_t r = -1;
    for (int k = 0; k < 5 && r == -1 && !g_stop; ++k) {
        r = round_trip(c, 0, period_s, true); /* the controller may still be starting */
    }
    if (r < 0) {
        (void)fprintf(stderr, "loop_lcm client: no HF_CMD answered measurement 0\n");
        free(rt);
        return 1;
    }
    int64_t seq = 0, sum = 0;
    for (long k = 0; k < warmup + n && !g_stop; ++k) {
        r = round_trip(c, ++seq, period_s, false);
        if (r < 0) {
            (void)fprintf(stderr, "loop_lcm client: seq %lld: %s\n", (long long)seq,
                          r == -1 ? "no HF_CMD within 2 s" : "LCM error");
            free(rt);
            return 1;
        }
        if (k >= warmup) {
            rt[k - warmup] = r;
            sum += r;
        }
    }
    if (g_stop) {
        free(rt);
        return 1;
    }
    qsort(rt, (size_t)n, sizeof rt[0], cmp_i64);
    const size_t i50 = (size_t)((n + 1) / 2) - 1U;
    const size_t i99 = (size_t)((99 * n + 99) / 100) - 1U;
    (void)printf("result lcm n=%ld wall_s=%.6f p50_us=%.3f p99_us=%.3f max_us=%.3f mean_us=%.3f "
                 "cmds_seen=%ld ",
                 n, (double)sum * 1e-9, (double)rt[i50] * 1e-3, (double)rt[i99] * 1e-3,
                 (double)rt[n - 1] * 1e-3, (double)sum * 1e-3 / (double)n, c->n_cmd);
    print_sizes();
    free(rt);
    return c->errors != 0;
}

int main(int argc, char **argv)
{
    static const char usage[] =
        "usage: loop_lcm client|echo --thrusters K [--url U] [--period-s T] [--n N] "
        "[--warmup W]\n"
        "       loop_lcm sizes\n";
    if (argc == 2 && strcmp(argv[1], "sizes") == 0) {
        print_sizes();
        return 0;
    }
    if (argc < 2 || (strcmp(argv[1], "echo") != 0 && strcmp(argv[1], "client") != 0)) {
        (void)fputs(usage, stderr);
        return 2;
    }
    const char *url = HF_LCM_DEFAULT_URL;
    double period_s = 0.5;
    long n = 21600, warmup = 200, thrusters = 0;
    for (int i = 2; i < argc; ++i) {
        if (i + 1 >= argc) {
            (void)fputs(usage, stderr);
            return 2;
        }
        const char *k = argv[i], *v = argv[++i];
        bool bad = false;
        if (strcmp(k, "--url") == 0) {
            url = v;
        } else if (strcmp(k, "--thrusters") == 0) {
            thrusters = atol(v);
            bad = thrusters < 1 || thrusters > HOLDFAST_THRUSTER_COMMAND_T_MAX_THRUSTERS;
        } else if (strcmp(k, "--period-s") == 0) {
            period_s = atof(v);
            bad = !(period_s > 0.0);
        } else if (strcmp(k, "--n") == 0) {
            n = atol(v);
            bad = n <= 0;
        } else if (strcmp(k, "--warmup") == 0) {
            warmup = atol(v);
            bad = warmup < 0;
        } else {
            bad = true;
        }
        if (bad) {
            (void)fprintf(stderr, "loop_lcm: bad option %s %s\n%s", k, v, usage);
            return 2;
        }
    }
    if (thrusters == 0) {
        (void)fprintf(stderr, "loop_lcm: --thrusters K is required\n%s", usage);
        return 2;
    }
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;
    (void)sigemptyset(&sa.sa_mask);
    (void)sigaction(SIGINT, &sa, NULL);
    (void)sigaction(SIGTERM, &sa, NULL);

    static ctx_t c;
    c.thrusters = (int)thrusters;
    c.lcm = lcm_create(url);
    if (c.lcm == NULL) {
        (void)fprintf(stderr, "loop_lcm: cannot open LCM at '%s'\n", url);
        return 1;
    }
    const int rc =
        strcmp(argv[1], "echo") == 0 ? run_echo(&c) : run_client(&c, period_s, n, warmup);
    lcm_destroy(c.lcm);
    return rc;
}
