/// @file hf_controller_main.c
/// hf-controller: the controller process (docs/controller.md). Loads the vessel file, runs the
/// core on LCM (hf_lcm_bridge) in lockstep with hf-plant or in a real-time periodic loop, and
/// allocates nothing after start-up. With --can IFACE the thruster commands also go to the drives
/// over SocketCAN and the thruster feedback comes from them (hf_can_link; docs/can.md).
#include <errno.h>
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "hf_can_link.h"
#include "hf_controller_app.h"
#include "hf_lcm_bridge.h"
#include "hf_rt.h"
#include "hf_vessel_load.h"

/// Exit codes.
enum {
    EXIT_OK = 0,    ///< run ended (duration, signal)
    EXIT_SETUP = 1, ///< bad vessel file, core init error, LCM could not be opened
    EXIT_USAGE = 2  ///< bad command line
};

/// Real-time default when --rate-hz is not given (vessel files carry no control rate).
#define DEFAULT_RATE_HZ 10.0
/// Largest accepted --rate-hz.
#define MAX_RATE_HZ 10000.0
/// SCHED_FIFO priority of the real-time loop.
#define RT_PRIORITY 40
/// Stack pre-faulted before the loop.
#define RT_STACK_BYTES ((size_t)256U * 1024U)
/// Messages handled at most per real-time tick (the rest wait for the next tick).
#define MAX_RX_PER_TICK 256

#ifdef HF_CTL_HEAP_COUNT
/// Heap calls (malloc, calloc, realloc, free, memalign family) of the whole process so far:
/// provided by the counting allocator of the test build (tests/controller_app).
unsigned long long hf_heap_calls(void);
/// Ticks before the counting window starts (environment HF_HEAP_WARMUP_TICKS overrides: in real
/// time the first ticks may come before the plant's traffic), and the window's length
/// (HF_HEAP_WINDOW_TICKS overrides: a shorter run, e.g. the CAN VM's, completes its window).
#define HEAP_WARMUP_TICKS 100U
#define HEAP_WINDOW_TICKS 10000U
static uint32_t g_heap_warmup = HEAP_WARMUP_TICKS;
static uint32_t g_heap_window = HEAP_WINDOW_TICKS;
#endif

typedef struct {
    const char *vessel;
    bool lockstep;
    double rate_hz; ///< 0 = not given
    const char *lcm_url;
    double duration_s; ///< 0 = until a signal
    long status_every; ///< 0 = never
    bool quiet;
    bool help;
    const char *can_iface;  ///< NULL = no CAN
    long can_timeout_ms;    ///< drive feedback timeout
    bool can_latency;       ///< measure tick-to-wire latency
    bool can_fd;            ///< CAN FD frames (with bit-rate switch)
    const char *state_file; ///< NULL = the mission is not kept across a restart
} options_t;

static volatile sig_atomic_t g_stop = 0;
static const char *g_state_file = NULL; ///< --state-file
static bool g_state_warned = false;

static void on_signal(int sig)
{
    g_stop = sig;
}

static const char k_usage[] =
    "usage: hf-controller --vessel FILE [--lockstep | --rate-hz F] [--lcm-url URL]\n"
    "                     [--duration S] [--status-every N] [--quiet]\n"
    "                     [--can IFACE [--can-timeout-ms N] [--can-latency] [--can-fd]]\n"
    "                     [--state-file PATH] [--help]\n"
    "  --vessel FILE     vessel file (config/vessels/*.toml, docs/vessel-file.md)\n"
    "  --lockstep        one tick per HF_MEAS, answered with its seq (hf-plant --lockstep);\n"
    "                    the tick period is the measurements' sim-time spacing\n"
    "  --rate-hz F       real time: periodic loop at F Hz on the newest measurement\n"
    "                    (default 10 Hz; 0 < F <= 10000)\n"
    "  --lcm-url URL     LCM provider (default: $LCM_DEFAULT_URL, else\n"
    "                    udpm://239.255.76.67:7667?ttl=0)\n"
    "  --duration S      stop after S s of simulated time (lockstep) or wall time\n"
    "  --status-every N  one status line on stderr every N ticks (default 0 = none)\n"
    "  --quiet           no start-up notes or status lines (warnings and the summary stay)\n"
    "  --state-file PATH keep the mission across a restart: the accepted DP target / track is\n"
    "                    written to PATH (atomically) when it changes and every 10 s, and read\n"
    "                    back at start if it is this vessel's and at most 120 s old; it is\n"
    "                    then applied with the usual limit checks (docs/safety.md)\n"
    "  --can IFACE       thruster drives on SocketCAN interface IFACE (can0, vcan0): each\n"
    "                    tick's commands are written to CAN before HF_CMD is published, and\n"
    "                    the thruster feedback comes from the drives' frames (HF_THR_FB on\n"
    "                    LCM is ignored); LCM still carries measurements, set points, status\n"
    "  --can-timeout-ms N  a drive silent longer than N ms (tick clock: simulated time in\n"
    "                    lockstep) is reported failed and allocated away (default 500)\n"
    "  --can-latency     also receive the own command frames with socket timestamps and\n"
    "                    report the tick-to-wire latency in the summary\n"
    "  --can-fd          CAN FD frames (the same 8-byte frames, bit-rate switch on; the\n"
    "                    interface needs MTU 72) instead of classic CAN; the drives too\n"
    "exit status: 0 ok (also after SIGINT/SIGTERM), 1 bad vessel file or set-up error\n"
    "(also: the CAN interface cannot be opened), 2 usage error. Behaviour and limits:\n"
    "docs/controller.md, CAN: docs/can.md\n";

static int usage_error(const char *fmt, const char *arg)
{
    (void)fputs("hf-controller: ", stderr);
    (void)fprintf(stderr, fmt, arg);
    (void)fputs(" (see --help)\n", stderr);
    return EXIT_USAGE;
}

static bool parse_number(const char *s, double *out)
{
    char *end = NULL;
    errno = 0;
    const double v = strtod(s, &end);
    if (end == s || *end != '\0' || errno != 0 || !isfinite(v)) {
        return false;
    }
    *out = v;
    return true;
}

/// Returns 0 or EXIT_USAGE (message printed).
static int parse_cli(int argc, char **argv, options_t *o)
{
    memset(o, 0, sizeof(*o));
    bool seen_vessel = false, seen_rate = false, seen_url = false, seen_dur = false,
         seen_status = false, seen_can = false, seen_can_to = false, seen_state = false;
    o->can_timeout_ms = HF_CAN_LINK_TIMEOUT_US_DEFAULT / 1000;
    for (int i = 1; i < argc; ++i) {
        const char *a = argv[i];
        if (strcmp(a, "--help") == 0 || strcmp(a, "-h") == 0) {
            o->help = true;
            continue;
        }
        if (strcmp(a, "--lockstep") == 0) {
            if (o->lockstep) {
                return usage_error("option '%s' given twice", a);
            }
            o->lockstep = true;
            continue;
        }
        if (strcmp(a, "--quiet") == 0) {
            o->quiet = true;
            continue;
        }
        if (strcmp(a, "--can-latency") == 0) {
            o->can_latency = true;
            continue;
        }
        if (strcmp(a, "--can-fd") == 0) {
            o->can_fd = true;
            continue;
        }
        bool *seen = NULL;
        if (strcmp(a, "--vessel") == 0) {
            seen = &seen_vessel;
        } else if (strcmp(a, "--rate-hz") == 0) {
            seen = &seen_rate;
        } else if (strcmp(a, "--lcm-url") == 0) {
            seen = &seen_url;
        } else if (strcmp(a, "--duration") == 0) {
            seen = &seen_dur;
        } else if (strcmp(a, "--status-every") == 0) {
            seen = &seen_status;
        } else if (strcmp(a, "--can") == 0) {
            seen = &seen_can;
        } else if (strcmp(a, "--can-timeout-ms") == 0) {
            seen = &seen_can_to;
        } else if (strcmp(a, "--state-file") == 0) {
            seen = &seen_state;
        } else if (a[0] == '-') {
            return usage_error("unknown option '%s'", a);
        } else {
            return usage_error("unexpected argument '%s'", a);
        }
        if (*seen) {
            return usage_error("option '%s' given twice", a);
        }
        *seen = true;
        if (i + 1 >= argc) {
            return usage_error("option '%s' needs a value", a);
        }
        const char *v = argv[++i];
        double d = 0.0;
        if (seen == &seen_vessel) {
            o->vessel = v;
        } else if (seen == &seen_can) {
            if (v[0] == '\0' || strlen(v) >= HF_CAN_SOCKET_IFNAME) {
                return usage_error("option '--can' needs an interface name of 1..15 characters, "
                                   "got '%s'",
                                   v);
            }
            o->can_iface = v;
        } else if (seen == &seen_can_to) {
            if (!parse_number(v, &d) || d < 1.0 || d != floor(d) || d > 3600000.0) {
                return usage_error("option '--can-timeout-ms' must be an integer in "
                                   "[1, 3600000], got '%s'",
                                   v);
            }
            o->can_timeout_ms = (long)d;
        } else if (seen == &seen_state) {
            if (v[0] == '\0') {
                return usage_error("option '%s' needs a non-empty path", a);
            }
            o->state_file = v;
        } else if (seen == &seen_url) {
            if (v[0] == '\0') {
                return usage_error("option '%s' needs a non-empty URL", a);
            }
            o->lcm_url = v;
        } else if (seen == &seen_rate) {
            if (!parse_number(v, &d) || d <= 0.0 || d > MAX_RATE_HZ) {
                (void)fprintf(stderr,
                              "hf-controller: option '--rate-hz' must be a number in (0, %g], "
                              "got '%s' (see --help)\n",
                              MAX_RATE_HZ, v);
                return EXIT_USAGE;
            }
            o->rate_hz = d;
        } else if (seen == &seen_dur) {
            if (!parse_number(v, &d) || d <= 0.0) {
                return usage_error("option '--duration' must be a number > 0, got '%s'", v);
            }
            o->duration_s = d;
        } else {
            if (!parse_number(v, &d) || d < 0.0 || d != floor(d) || d > 2147483647.0) {
                return usage_error("option '--status-every' must be an integer >= 0, got '%s'", v);
            }
            o->status_every = (long)d;
        }
    }
    if (o->help) {
        return 0;
    }
    if (o->lockstep && seen_rate) {
        return usage_error("%s", "--lockstep and --rate-hz exclude each other");
    }
    if (!seen_vessel) {
        return usage_error("%s", "--vessel FILE is required");
    }
    if ((seen_can_to || o->can_latency || o->can_fd) && !seen_can) {
        return usage_error("%s", "--can-timeout-ms, --can-latency and --can-fd need --can IFACE");
    }
    return 0;
}

/* Everything the loop touches lives here, allocated once (no heap, not on the stack). */
static hf_ctlapp_t g_app;
static hf_lcm_bridge_t g_bridge;
static hf_rt_period_t g_period;
static hf_rt_hist_t g_tick_hist;
static holdfast_thruster_command_t g_cmd;
static holdfast_controller_status_t g_status;
static hf_can_link_t g_can;
static bool g_use_can;
static uint32_t g_lcm_fb_ignored; ///< HF_THR_FB messages ignored because of --can

/// The LCM receive callback: the app's, except that with --can HF_THR_FB is not used (the
/// feedback comes from the drives over CAN).
static void on_lcm_rx(void *user, hf_bridge_rx_t chan, const void *data, size_t len)
{
    if (g_use_can && chan == HF_BRIDGE_RX_FEEDBACK) {
        if (g_lcm_fb_ignored != UINT32_MAX) {
            g_lcm_fb_ignored++;
        }
        return;
    }
    hf_ctlapp_rx(user, chan, data, len);
}

/// The tick clock of the CAN link: the measurement's simulated time in lockstep, else the
/// monotonic clock.
static int64_t can_now_us(bool lockstep)
{
    return lockstep ? g_app.meas.sim_time_us : hf_rt_mono_ns() / 1000;
}

/// Counts of refusals / drops already reported on stderr (the first of each kind is).
typedef struct {
    uint32_t refused, dropped;
} reported_t;

static void report_new_problems(reported_t *r)
{
    const hf_ctlapp_counters_t *c = &g_app.count;
    const uint32_t refused = c->sp_refused + c->wp_refused;
    uint32_t dropped = c->fb_nonfinite + c->meas_bad;
    for (unsigned k = 0; k < HF_BRIDGE_RX_COUNT; ++k) {
        dropped += c->dropped[k];
    }
    if (refused > r->refused && r->refused == 0U) {
        (void)fprintf(stderr, "hf-controller: refused: %s (further refusals are counted)\n",
                      g_app.refusal != NULL ? g_app.refusal : "?");
    }
    if (dropped > r->dropped && r->dropped == 0U) {
        (void)fprintf(stderr,
                      "hf-controller: dropped an input message (wrong size or type, NaN where a "
                      "value is required, or a wrong thruster count); further drops are counted\n");
    }
    r->refused = refused;
    r->dropped = dropped;
}

static const char *mode_name(hf_bridge_mode_t m)
{
    switch (m) {
    case HF_BRIDGE_MODE_IDLE:
        return "IDLE";
    case HF_BRIDGE_MODE_DP:
        return "DP";
    case HF_BRIDGE_MODE_TRACK:
        return "TRACK";
    case HF_BRIDGE_MODE_MANUAL:
        return "MANUAL";
    }
    return "?";
}

/// CAN errors of both sockets summed: frames not sent, error frames, down events.
static uint32_t can_tx_lost(void)
{
    const hf_can_socket_counters_t *t = &g_can.tx.counters;
    return t->tx_dropped + t->tx_short + t->tx_down + t->tx_errors;
}

static void status_line(void)
{
    const holdfast_controller_status_t *s = &g_status;
    char can[200] = "";
    if (g_use_can) {
        const hf_can_link_counters_t *c = &g_can.count;
        const hf_can_socket_counters_t *r = &g_can.rx.counters;
        (void)snprintf(can, sizeof can,
                       "  can tx %u lost %u  rx fb %u  bad crc %u ctr %u  errframes %u "
                       "busoff %u  down %u reopen %u  timeouts %u",
                       c->tx_cmd + c->tx_heartbeat, can_tx_lost(), c->rx_fb, c->rx_bad_crc,
                       c->rx_bad_counter, r->err_frames, r->err_bus_off,
                       g_can.tx.counters.down + r->down, g_can.tx.counters.reopens + r->reopens,
                       c->drive_timeouts);
    }
    (void)fprintf(stderr,
                  "hf-controller: tick %u  t_sim %.1f s  mode %s  cp_dist %.2f m  tau [%.3g %.3g "
                  "%.3g]  avail 0x%x  refused %d  dropped %d  overruns %d%s\n",
                  g_app.count.ticks, (double)s->meas_sim_time_us * 1e-6, mode_name(g_app.mode),
                  s->cp_distance_m, s->tau_alloc[0], s->tau_alloc[1], s->tau_alloc[2],
                  (unsigned)s->available_mask, s->n_refused, s->n_dropped, s->n_overruns, can);
}

/// Run one tick and publish its command and status. Returns the tick time, us.
static int64_t tick_and_publish(bool lockstep)
{
    hf_ctlapp_tick_in_t ti;
    memset(&ti, 0, sizeof(ti));
    ti.now_us = hf_rt_wall_us();
    ti.lockstep = lockstep;
    if (!lockstep) {
        ti.jitter_us = (int32_t)g_period.last_latency_us;
        ti.jitter_max_us = (int32_t)g_period.hist.max_us;
        ti.overruns = (uint32_t)g_period.overruns;
    }
    const int64_t t0 = hf_rt_mono_ns();
    const int64_t can_now = can_now_us(lockstep);
    if (g_use_can) {
        /* the drives' frames waiting now, checked, as this tick's thruster feedback */
        (void)hf_can_link_poll(&g_can, can_now);
        (void)hf_can_link_deliver(&g_can, can_now, ti.now_us, hf_ctlapp_rx, &g_app);
    }
    hf_ctlapp_tick(&g_app, &ti, &g_cmd, &g_status);
    if (g_use_can) {
        /* commands on CAN first: HF_CMD is the plant's tick barrier (lockstep over CAN) */
        (void)hf_can_link_send(&g_can, &g_cmd, (uint32_t)g_status.available_mask, can_now,
                               ti.now_us);
    }
    const int64_t dt_us = (hf_rt_mono_ns() - t0) / 1000;
    g_status.tick_time_us = (int32_t)dt_us;
    hf_rt_hist_add(&g_tick_hist, dt_us);
    (void)hf_lcm_bridge_publish_cmd(&g_bridge, &g_cmd);
    (void)hf_lcm_bridge_publish_status(&g_bridge, &g_status);
    if (g_state_file != NULL && hf_ctlapp_state_due(&g_app, ti.now_us)) {
        /* after the command is out: the mission in force, when it changed and every 10 s */
        const int r = hf_ctlapp_state_save(&g_app, g_state_file, ti.now_us);
        if (r != 0 && !g_state_warned) {
            (void)fprintf(stderr, "hf-controller: cannot write the state file '%s' (%s)\n",
                          g_state_file, strerror(-r));
            g_state_warned = true;
        }
    }
    return dt_us;
}

static void print_summary(const options_t *o, const char *vessel_name, double run_s,
                          unsigned long long heap_calls, uint32_t heap_ticks, bool heap_done)
{
    const hf_ctlapp_counters_t *c = &g_app.count;
    FILE *f = stdout;
    (void)fprintf(f, "hf-controller summary: vessel %s (%s)\n", vessel_name, o->vessel);
    if (o->lockstep) {
        (void)fprintf(f, "  mode              lockstep, tick period %.6g s, LCM %s\n",
                      (double)g_app.dt_s, g_bridge.url);
        (void)fprintf(f, "  ran               %.3f s of simulated time\n", run_s);
    } else {
        (void)fprintf(f, "  mode              real time %.6g Hz, LCM %s\n",
                      1.0 / (double)g_app.dt_s, g_bridge.url);
        (void)fprintf(f, "  ran               %.3f s wall time\n", run_s);
    }
    (void)fprintf(f, "  ticks             %u (core %u), final mode %s, core %s\n", c->ticks,
                  c->core_ticks, mode_name(g_app.mode),
                  g_app.core_ok ? "ok" : hf_status_str(g_app.core_status));
    (void)fprintf(f, "  received          meas %u, feedback %u, set points %u, waypoints %u\n",
                  c->rx[HF_BRIDGE_RX_MEAS], c->rx[HF_BRIDGE_RX_FEEDBACK],
                  c->rx[HF_BRIDGE_RX_SETPOINT], c->rx[HF_BRIDGE_RX_WAYPOINTS]);
    (void)fprintf(f,
                  "  dropped           meas %u, feedback %u, set points %u, waypoints %u; meas "
                  "with NaN channels %u, feedback with NaN %u\n",
                  c->dropped[HF_BRIDGE_RX_MEAS], c->dropped[HF_BRIDGE_RX_FEEDBACK],
                  c->dropped[HF_BRIDGE_RX_SETPOINT], c->dropped[HF_BRIDGE_RX_WAYPOINTS],
                  c->meas_bad, c->fb_nonfinite);
    (void)fprintf(f, "  refused inputs    set points %u, waypoints/track %u\n", c->sp_refused,
                  c->wp_refused);
    (void)fprintf(f,
                  "  estimator         measurements rejected %u; saturated ticks %u; "
                  "readiness changes %u\n",
                  c->meas_rejected, c->saturated, c->ready_changes);
    (void)fprintf(f,
                  "  reliability       meas rejected: decode %u, non-finite %u, range %u, seq "
                  "repeated %u, seq backwards %u, time backwards %u, future %u, gated %u, heading "
                  "frozen %u; resyncs %u, rate-limited %u, thruster faults found %u, position "
                  "lost %u, measurements lost %u, clamped %u, catch-up ticks %u\n",
                  c->meas_rej[HOLDFAST_CONTROLLER_STATUS_T_REJ_DECODE],
                  c->meas_rej[HOLDFAST_CONTROLLER_STATUS_T_REJ_NONFINITE],
                  c->meas_rej[HOLDFAST_CONTROLLER_STATUS_T_REJ_RANGE],
                  c->meas_rej[HOLDFAST_CONTROLLER_STATUS_T_REJ_SEQ_REPEATED],
                  c->meas_rej[HOLDFAST_CONTROLLER_STATUS_T_REJ_SEQ_BACKWARDS],
                  c->meas_rej[HOLDFAST_CONTROLLER_STATUS_T_REJ_TIME_BACKWARDS],
                  c->meas_rej[HOLDFAST_CONTROLLER_STATUS_T_REJ_TIME_FUTURE],
                  c->meas_rej[HOLDFAST_CONTROLLER_STATUS_T_REJ_GATED],
                  c->meas_rej[HOLDFAST_CONTROLLER_STATUS_T_REJ_HEADING_FROZEN], c->resyncs,
                  c->rate_limited, c->thr_faults, c->pos_lost, c->meas_lost, c->clamped,
                  c->catchup_ticks);
    if (o->lockstep) {
        (void)fprintf(f,
                      "  lockstep          zero replies before the period was known %u, "
                      "period mismatches %u, new runs %u\n",
                      c->before_period, c->period_mismatch, c->restarts);
    }
    /* lockstep has no periodic release: the counters stay 0 (printed for a uniform summary) */
    (void)fprintf(f, "  overruns          %llu (releases skipped %llu)%s\n",
                  (unsigned long long)g_period.overruns, (unsigned long long)g_period.skipped,
                  o->lockstep ? " (lockstep: ticks follow the measurements)" : "");
    (void)fprintf(f,
                  "  jitter            p50 %u us, p99 %u us, max %u us (release latency, "
                  "%llu releases)\n",
                  hf_rt_hist_quantile_us(&g_period.hist, 0.5),
                  hf_rt_hist_quantile_us(&g_period.hist, 0.99), g_period.hist.max_us,
                  (unsigned long long)g_period.hist.n);
    (void)fprintf(f, "  tick time         p50 %u us, p99 %u us, max %u us\n",
                  hf_rt_hist_quantile_us(&g_tick_hist, 0.5),
                  hf_rt_hist_quantile_us(&g_tick_hist, 0.99), g_tick_hist.max_us);
    (void)fprintf(f, "  publish errors    %u\n", g_bridge.publish_errors);
    if (g_use_can) {
        const hf_can_link_counters_t *k = &g_can.count;
        const hf_can_socket_counters_t *t = &g_can.tx.counters, *r = &g_can.rx.counters;
        (void)fprintf(
            f, "  can               %s, %s, drive timeout %.0f ms; HF_THR_FB on LCM ignored %u\n",
            o->can_iface, g_can.cfg.fd ? "CAN FD (BRS)" : "classic CAN",
            (double)g_can.cfg.timeout_us * 1e-3, g_lcm_fb_ignored);
        (void)fprintf(f,
                      "  can tx            frames %u (commands %u, heartbeats %u); dropped %u "
                      "(queue full), short %u, down %u, errors %u; invalid set points %u\n",
                      t->tx_frames, k->tx_cmd, k->tx_heartbeat, t->tx_dropped, t->tx_short,
                      t->tx_down, t->tx_errors, k->tx_invalid);
        (void)fprintf(f,
                      "  can rx            frames %u (FD %u), feedback %u, status %u; refused bad "
                      "crc %u, bad counter %u, bad frame %u; other %u; short reads %u, FD "
                      "frames above 8 bytes %u, errors %u\n",
                      r->rx_frames, r->rx_fd, k->rx_fb, k->rx_status, k->rx_bad_crc,
                      k->rx_bad_counter, k->rx_bad_frame, k->rx_other, r->rx_short, r->rx_long,
                      r->rx_errors);
        (void)fprintf(f,
                      "  can bus           error frames %u (bus-off %u, restarted %u, controller "
                      "%u, passive %u, overflow %u, protocol %u, no ack %u, bus error %u, tx "
                      "timeout %u, lost arbitration %u, transceiver %u)\n",
                      r->err_frames, r->err_bus_off, r->err_restarted, r->err_ctrl, r->err_passive,
                      r->err_overflow, r->err_prot, r->err_ack, r->err_bus_error, r->err_tx_timeout,
                      r->err_lost_arb, r->err_trx);
        (void)fprintf(f,
                      "  can link          interface down %u, reopens %u, reopen failures %u; "
                      "drive timeouts %u, resyncs %u, drive faults %u; feedback to the app %u\n",
                      t->down + r->down, t->reopens + r->reopens, t->reopen_fails + r->reopen_fails,
                      k->drive_timeouts, k->rx_resync, k->drive_faults, k->delivered);
        if (g_can.cfg.latency) {
            (void)fprintf(f,
                          "  can latency       tick to wire p50 %u us, p99 %u us, max %u us (%llu "
                          "own frames, socket timestamps %s)\n",
                          hf_rt_hist_quantile_us(&g_can.latency, 0.5),
                          hf_rt_hist_quantile_us(&g_can.latency, 0.99), g_can.latency.max_us,
                          (unsigned long long)g_can.latency.n, g_can.rx.timestamps ? "on" : "off");
        }
    }
#ifdef HF_CTL_HEAP_COUNT
    (void)fprintf(f,
                  "  heap calls        %llu in %u steady-state ticks (%s; ticks %u..%u); %llu "
                  "since start\n",
                  heap_calls, heap_ticks, heap_done ? "window complete" : "window incomplete",
                  g_heap_warmup + 1U, g_heap_warmup + heap_ticks, hf_heap_calls());
#else
    (void)heap_calls;
    (void)heap_ticks;
    (void)heap_done;
#endif
}

int main(int argc, char **argv)
{
    options_t o;
    const int pr = parse_cli(argc, argv, &o);
    if (pr != 0) {
        return pr;
    }
    if (o.help) {
        (void)fputs(k_usage, stdout);
        return EXIT_OK;
    }

    static hf_vessel_t vessel;
    char err[512];
    if (hf_vessel_load(o.vessel, &vessel, err, sizeof err) != HF_PORT_OK) {
        (void)fprintf(stderr, "hf-controller: %s\n", err);
        return EXIT_SETUP;
    }
    const double rate_hz = o.rate_hz > 0.0 ? o.rate_hz : DEFAULT_RATE_HZ;
    const hf_real_t dt_s = o.lockstep ? HF_R(0.0) : (hf_real_t)(1.0 / rate_hz);
    const hf_status_t ist = hf_ctlapp_init(&g_app, &vessel, dt_s);
    if (ist != HF_OK) {
        (void)fprintf(stderr, "hf-controller: %s: controller set-up failed: %s\n", o.vessel,
                      hf_status_str(ist));
        return EXIT_SETUP;
    }
    if (o.state_file != NULL) {
        g_state_file = o.state_file;
        const int r = hf_ctlapp_state_load(&g_app, o.state_file, hf_rt_wall_us());
        if (!o.quiet || (r < 0 && r != -ENOENT)) {
            (void)fprintf(stderr, "hf-controller: state file %s: %s\n", o.state_file,
                          hf_ctlapp_state_strerror(r));
        }
    }
    if (o.can_iface != NULL) {
        hf_can_link_config_t cc = hf_can_link_default_config(o.can_iface, vessel.n_thrusters);
        cc.timeout_us = (int64_t)o.can_timeout_ms * 1000;
        cc.latency = o.can_latency;
        cc.fd = o.can_fd;
        cc.brs = o.can_fd;
        const hf_can_sock_status_t cs = hf_can_link_open(&g_can, &cc, NULL);
        if (cs != HF_CAN_SOCK_OK) {
            const int e = g_can.tx.last_errno != 0 ? g_can.tx.last_errno : g_can.rx.last_errno;
            (void)fprintf(stderr,
                          "hf-controller: cannot open CAN interface '%s' (%s%s%s; is it there? "
                          "ip link show %s; see docs/can.md)\n",
                          o.can_iface, hf_can_sock_status_name(cs), e != 0 ? ": " : "",
                          e != 0 ? strerror(e) : "", o.can_iface);
            return EXIT_SETUP;
        }
        g_use_can = true;
    }
    const int br = hf_lcm_bridge_open(&g_bridge, o.lcm_url, on_lcm_rx, &g_app);
    if (br != 0) {
        (void)fprintf(stderr,
                      "hf-controller: cannot open LCM at '%s' (%s; for udpm: is there a "
                      "multicast route? see docs/lcm.md)\n",
                      hf_lcm_bridge_url(o.lcm_url), strerror(-br));
        return EXIT_SETUP;
    }

    struct sigaction sa;
    memset(&sa, 0, sizeof(sa));
    sa.sa_handler = on_signal;
    (void)sigemptyset(&sa.sa_mask);
    sa.sa_flags = 0; /* no SA_RESTART: the wait returns EINTR */
    (void)sigaction(SIGINT, &sa, NULL);
    (void)sigaction(SIGTERM, &sa, NULL);

    if (!o.quiet) {
        (void)fprintf(stderr, "hf-controller: vessel %s, %u thrusters; %s; LCM %s%s%s\n",
                      vessel.name, vessel.n_thrusters, o.lockstep ? "lockstep" : "real time",
                      g_bridge.url, g_use_can ? "; thrusters on CAN " : "",
                      g_use_can ? o.can_iface : "");
    }
    if (!o.lockstep) {
        const hf_rt_setup_t rt = hf_rt_setup(RT_PRIORITY, RT_STACK_BYTES);
        if (!rt.fifo || !rt.locked) {
            /* one line; strerror's buffer is used once per snprintf */
            char what[160] = "";
            size_t n = 0;
            if (!rt.fifo) {
                n += (size_t)snprintf(what, sizeof what, "SCHED_FIFO not permitted (%s)",
                                      strerror(rt.fifo_errno));
            }
            if (!rt.locked && n < sizeof what) {
                (void)snprintf(what + n, sizeof what - n, "%smemory not locked (mlockall: %s)",
                               n > 0 ? ", " : "", strerror(rt.locked_errno));
            }
            (void)fprintf(stderr,
                          "hf-controller: real time: %s; running anyway (timing is best effort, "
                          "see docs/controller.md)\n",
                          what);
        }
    }

#ifdef HF_CTL_HEAP_COUNT
    const char *warm = getenv("HF_HEAP_WARMUP_TICKS");
    if (warm != NULL && atol(warm) > 0) {
        g_heap_warmup = (uint32_t)atol(warm);
    }
    const char *win = getenv("HF_HEAP_WINDOW_TICKS");
    if (win != NULL && atol(win) > 0) {
        g_heap_window = (uint32_t)atol(win);
    }
#endif
    reported_t rep = {0U, 0U};
    unsigned long long heap0 = 0ULL, heap_calls = 0ULL;
    uint32_t heap_ticks = 0U;
    bool heap_done = false;
    (void)heap0;
    int exit_code = EXIT_OK;
    const int64_t wall0 = hf_rt_mono_ns();
    int64_t sim0 = -1;
    double run_s = 0.0;

    if (!o.lockstep) {
        (void)hf_rt_period_start(&g_period, (int64_t)llround(1e9 / rate_hz));
    }
    while (!g_stop) {
        if (o.lockstep) {
            const int r = hf_lcm_bridge_handle(&g_bridge, 200);
            if (r == -EIO) {
                (void)fprintf(stderr, "hf-controller: LCM receive failed; stopping\n");
                exit_code = EXIT_SETUP;
                break;
            }
            if (!g_app.meas_new) {
                report_new_problems(&rep);
                continue;
            }
        } else {
            const int r = hf_rt_period_wait(&g_period);
            if (r != 0) {
                if (r == -EINTR) {
                    continue;
                }
                (void)fprintf(stderr, "hf-controller: clock_nanosleep failed (%s); stopping\n",
                              strerror(-r));
                exit_code = EXIT_SETUP;
                break;
            }
            for (int k = 0; k < MAX_RX_PER_TICK; ++k) {
                const int h = hf_lcm_bridge_handle(&g_bridge, 0);
                if (h <= 0) {
                    break;
                }
            }
        }
        const bool fresh = g_app.meas_new;
        const int64_t meas_sim = g_app.meas.sim_time_us;
        (void)tick_and_publish(o.lockstep);
        if (g_app.core_status != HF_OK) {
            /* lockstep: the period learned from the measurements does not suit the vessel */
            (void)fprintf(stderr,
                          "hf-controller: %s: controller set-up failed for the tick "
                          "period %.6g s: %s\n",
                          o.vessel, (double)g_app.dt_s, hf_status_str(g_app.core_status));
            exit_code = EXIT_SETUP;
            break;
        }
        report_new_problems(&rep);
        if (!o.quiet && o.status_every > 0 && g_app.count.ticks % (uint32_t)o.status_every == 0U) {
            status_line();
        }
#ifdef HF_CTL_HEAP_COUNT
        if (g_app.count.ticks == g_heap_warmup) {
            heap0 = hf_heap_calls();
        } else if (g_app.count.ticks > g_heap_warmup && !heap_done) {
            heap_ticks = g_app.count.ticks - g_heap_warmup;
            heap_calls = hf_heap_calls() - heap0;
            heap_done = heap_ticks >= g_heap_window;
        }
#endif
        if (o.lockstep) {
            if (fresh) {
                if (sim0 < 0) {
                    sim0 = meas_sim;
                }
                run_s = (double)(meas_sim - sim0) * 1e-6;
            }
        } else {
            run_s = (double)(hf_rt_mono_ns() - wall0) * 1e-9;
        }
        if (o.duration_s > 0.0 && run_s >= o.duration_s - 1e-9) {
            break;
        }
    }

    /* All stop, then the summary. */
    hf_ctlapp_stop_cmd(&g_app, hf_rt_wall_us(), &g_cmd);
    if (g_use_can) {
        (void)hf_can_link_send(&g_can, &g_cmd, 0U, can_now_us(o.lockstep), g_cmd.timestamp_us);
    }
    (void)hf_lcm_bridge_publish_cmd(&g_bridge, &g_cmd);
    if (g_stop && !o.quiet) {
        (void)fprintf(stderr, "hf-controller: %s: published the all-stop command, exiting\n",
                      g_stop == SIGINT ? "SIGINT" : "SIGTERM");
    }
    print_summary(&o, vessel.name, run_s, heap_calls, heap_ticks, heap_done);
    (void)fflush(stdout);
    hf_lcm_bridge_close(&g_bridge);
    if (g_use_can) {
        hf_can_link_close(&g_can);
    }
    return exit_code;
}
