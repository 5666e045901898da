/// hf_can_link_dump: the frames hf_can_link writes for pseudo-random thruster commands, for the
/// cantools check of tests/can_port/test_can_link_dbc.py.
///
///   hf_can_link_dump LOG JSONL [TICKS [fd]]
///
/// Runs the link on the fake SocketCAN for TICKS ticks (default 300) at 10 Hz with 6 thrusters
/// and writes LOG: every frame written, as candump -L lines "(t) vcan0 ID#DATA"; JSONL: one
/// object per tick with the command given to the link (thrust_N, rpm, angle_rad: null = NaN;
/// enabled_mask, mode, available_mask) and the number of frames it wrote. With "fd" the link
/// runs with CAN FD (cfg.fd, cfg.brs) on a fake interface of MTU 72: every write must be a whole
/// struct canfd_frame, logged as candump -L prints an FD frame, "ID##F DATA" without the space
/// (F: the flags' hex digit, 5 = FDF | BRS).
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include "fake_can_ops.h"
#include "hf_can_link.h"

#define N_THR 6u

static fake_can_t g_f;
static hf_can_link_t g_link;

static uint32_t g_rng = 0x9E3779B9u;
static uint32_t rnd(void)
{
    g_rng ^= g_rng << 13;
    g_rng ^= g_rng >> 17;
    g_rng ^= g_rng << 5;
    return g_rng;
}
static double uni(double lo, double hi)
{
    return lo + (hi - lo) * (double)rnd() / 4294967295.0; /* off the wire's grid */
}

static void json_num(FILE *f, double v)
{
    if (isnan(v)) {
        (void)fputs("null", f);
    } else {
        (void)fprintf(f, "%.17g", v);
    }
}

static void json_arr(FILE *f, const char *name, const double *v)
{
    (void)fprintf(f, "\"%s\": [", name);
    for (uint32_t i = 0; i < N_THR; ++i) {
        if (i > 0u) {
            (void)fputs(", ", f);
        }
        json_num(f, v[i]);
    }
    (void)fputs("]", f);
}

int main(int argc, char **argv)
{
    if (argc < 3 || argc > 5 || (argc == 5 && strcmp(argv[4], "fd") != 0)) {
        (void)fputs("usage: hf_can_link_dump LOG JSONL [TICKS [fd]]\n", stderr);
        return 2;
    }
    long ticks = 300;
    if (argc >= 4 && (sscanf(argv[3], "%ld", &ticks) != 1 || ticks < 1 || ticks > 500)) {
        (void)fputs("hf_can_link_dump: TICKS must be 1..500\n", stderr);
        return 2;
    }
    const bool fd = argc == 5;
    FILE *log = fopen(argv[1], "w");
    FILE *js = fopen(argv[2], "w");
    if (log == NULL || js == NULL) {
        (void)fputs("hf_can_link_dump: cannot write the outputs\n", stderr);
        return 1;
    }
    fake_can_init(&g_f, "vcan0");
    if (fd) {
        g_f.mtu = (unsigned)CANFD_MTU;
    }
    const hf_can_ops_t ops = fake_can_ops(&g_f);
    hf_can_link_config_t cfg = hf_can_link_default_config("vcan0", N_THR);
    cfg.fd = fd;
    cfg.brs = fd;
    if (hf_can_link_open(&g_link, &cfg, &ops) != HF_CAN_SOCK_OK) {
        (void)fputs("hf_can_link_dump: link open failed\n", stderr);
        return 1;
    }
    for (long k = 0; k < ticks; ++k) {
        holdfast_thruster_command_t c;
        memset(&c, 0, sizeof c);
        c.n_thrusters = (int32_t)N_THR;
        c.mode = (int8_t)(rnd() % 4u);
        c.enabled_mask = (int32_t)(rnd() & 0x3Fu);
        for (uint32_t i = 0; i < N_THR; ++i) {
            const uint32_t r = rnd() % 10u;
            c.thrust_N[i] = r == 0u ? (double)NAN : uni(-2e6, 2e6);
            c.rpm[i] = r < 4u ? (double)NAN : uni(-4000.0, 4000.0);
            c.angle_rad[i] = (rnd() % 6u) == 0u ? (double)NAN : uni(-3.1416, 3.1416);
        }
        if (k == ticks - 1) { /* the all-stop at exit */
            memset(&c, 0, sizeof c);
            c.n_thrusters = (int32_t)N_THR;
        }
        const uint32_t avail = rnd() & 0x3Fu;
        const uint32_t first = g_f.n_log;
        const int64_t now_us = (int64_t)k * 100000;
        const uint32_t n = hf_can_link_send(&g_link, &c, avail, now_us, now_us);
        for (uint32_t j = first; j < g_f.n_log; ++j) {
            (void)fprintf(log, "(%ld.%06ld) vcan0 %03X#", 1700000000L + (long)(now_us / 1000000),
                          (long)(now_us % 1000000), (unsigned)g_f.log[j].can_id);
            if (g_f.log_mtu[j] == CANFD_MTU) {
                (void)fprintf(log, "#%X", (unsigned)(g_f.log_flags[j] & 0x0Fu));
            } else if (fd) {
                (void)fputs("hf_can_link_dump: a classic write in FD mode\n", stderr);
                return 1;
            }
            for (unsigned b = 0; b < g_f.log[j].can_dlc; ++b) {
                (void)fprintf(log, "%02X", g_f.log[j].data[b]);
            }
            (void)fputs("\n", log);
        }
        double th[N_THR], rpm[N_THR], ang[N_THR];
        for (uint32_t i = 0; i < N_THR; ++i) {
            th[i] = c.thrust_N[i];
            rpm[i] = c.rpm[i];
            ang[i] = c.angle_rad[i];
        }
        (void)fprintf(js,
                      "{\"tick\": %ld, \"frames\": %u, \"mode\": %d, \"enabled_mask\": %d, "
                      "\"available_mask\": %u, ",
                      k, n, (int)c.mode, (int)c.enabled_mask, avail);
        json_arr(js, "thrust_N", th);
        (void)fputs(", ", js);
        json_arr(js, "rpm", rpm);
        (void)fputs(", ", js);
        json_arr(js, "angle_rad", ang);
        (void)fputs("}\n", js);
    }
    hf_can_link_close(&g_link);
    const int bad = fclose(log) != 0 || fclose(js) != 0 || g_link.count.tx_invalid != 0u;
    return bad ? 1 : 0;
}
