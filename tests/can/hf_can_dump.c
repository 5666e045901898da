/// hf_can_dump: frames of the C codec for the Python check of tests/can/test_can_dbc.py.
///
///   hf_can_dump layout                  the codec's scaled-signal table, one JSON object a line
///   hf_can_dump decode                  reads "ID#DATA" lines (candump -L's frame field) on
///                                       stdin; per line one JSON object: the hf_can_unpack_*()
///                                       status and, when 0, the values ("out", SI, null = NaN)
///   hf_can_dump frames LOG JSONL [N]    N frames per identifier (default 40) of all 49
///                                       identifiers, packed with a rolling counter per identifier:
///                                       LOG gets candump -L lines "(t) can0 ID#DATA", JSONL one
///                                       object per frame: the values packed ("in") and the values
///                                       hf_can_unpack_*() returns ("out"), SI units, null = NaN.
/// Inputs are pseudo-random (fixed seed) over each signal's valid range, with NaN, zero and the
/// range ends mixed in.
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>

#include "hf_can_codec.h"

static uint32_t rng_state = 0xC0FFEE11u;
static uint32_t rnd(void)
{
    rng_state ^= rng_state << 13;
    rng_state ^= rng_state >> 17;
    rng_state ^= rng_state << 5;
    return rng_state;
}

/* A value of [lo, hi]: 1/10 NaN (if allowed), 1/10 an end, 1/20 zero, else uniform. */
static float pick(float lo, float hi, int nan_ok)
{
    const uint32_t r = rnd() % 20u;
    if (nan_ok && r < 2u) {
        return NAN;
    }
    if (r == 2u) {
        return lo;
    }
    if (r == 3u) {
        return hi;
    }
    if (r == 4u && lo <= 0.0f && hi >= 0.0f) {
        return 0.0f;
    }
    return lo + (hi - lo) * (float)(rnd() >> 8) / 16777215.0f;
}

static void jnum(FILE *f, const char *key, float v, int comma)
{
    if (v != v) {
        fprintf(f, "\"%s\": null", key);
    } else {
        fprintf(f, "\"%s\": %.9g", key, (double)v);
    }
    fputs(comma ? ", " : "", f);
}

static void candump(FILE *f, const hf_can_frame_t *fr, unsigned seq)
{
    fprintf(f, "(%u.%06u) can0 %03X#", 1700000000u + seq / 1000u, (seq % 1000u) * 1000u,
            (unsigned)fr->id);
    for (unsigned i = 0; i < fr->len; ++i) {
        fprintf(f, "%02X", fr->data[i]);
    }
    fputc('\n', f);
}

static int fail(const char *what, int st)
{
    fprintf(stderr, "hf_can_dump: %s: status %d\n", what, st);
    return 1;
}

static void print_cmd(FILE *f, const char *tag, const hf_can_thr_cmd_t *m)
{
    fprintf(f, "\"%s\": {", tag);
    if (m->sp_mode == HF_CAN_SP_THRUST) {
        jnum(f, "ThrustSp", m->thrust_N, 1);
    } else {
        jnum(f, "SpeedSp", m->speed_rps, 1);
    }
    jnum(f, "AngleSp", m->angle_rad, 1);
    fprintf(f, "\"Enable\": %d, \"SpMode\": %u, \"CtrlMode\": %u, \"Counter\": %u}", m->enable,
            m->sp_mode, m->ctrl_mode, m->counter);
}

static void print_fb(FILE *f, const char *tag, const hf_can_thr_fb_t *m)
{
    fprintf(f, "\"%s\": {", tag);
    jnum(f, "ThrustEst", m->thrust_N, 1);
    jnum(f, "Speed", m->speed_rps, 1);
    jnum(f, "Angle", m->angle_rad, 1);
    fprintf(f, "\"Faults\": %u, \"Counter\": %u}", m->faults, m->counter);
}

static void print_st(FILE *f, const char *tag, const hf_can_drv_status_t *m)
{
    fprintf(f, "\"%s\": {\"State\": %u, ", tag, m->state);
    jnum(f, "DcLinkVoltage", m->dc_link_V, 1);
    jnum(f, "MotorTemp", m->motor_temp_degC, 1);
    fprintf(f, "\"Faults\": %u, \"DriveFaults\": %u, \"RxErrors\": %u, \"Counter\": %u}", m->faults,
            m->drive_faults, m->rx_errors, m->counter);
}

static void print_hb(FILE *f, const char *tag, const hf_can_heartbeat_t *m)
{
    fprintf(f,
            "\"%s\": {\"EnabledMask\": %u, \"AvailableMask\": %u, \"CtrlMode\": %u, "
            "\"Health\": %u, \"NThrusters\": %u, \"Counter\": %u}",
            tag, m->enabled_mask, m->available_mask, m->ctrl_mode, m->health, m->n_thrusters,
            m->counter);
}

static int frames(const char *log_path, const char *json_path, unsigned n_per_id)
{
    FILE *log = fopen(log_path, "w");
    FILE *js = fopen(json_path, "w");
    if (!log || !js) {
        perror("hf_can_dump: open");
        return 1;
    }
    uint8_t counter[4][HF_CAN_MAX_THRUSTERS] = {{0}};
    unsigned seq = 0;
    const float rps = 4000.0f / 60.0f;
    for (unsigned k = 0; k < n_per_id; ++k) {
        for (unsigned t = 0; t < HF_CAN_MAX_THRUSTERS; ++t) {
            hf_can_frame_t fr;
            int st;
            /* command */
            hf_can_thr_cmd_t c = {.thruster = (uint8_t)t,
                                  .sp_mode = (uint8_t)(rnd() % 2u),
                                  .thrust_N = pick(-2e6f, 2e6f, 1),
                                  .speed_rps = pick(-rps, rps, 1),
                                  .angle_rad = pick(-3.14159265f, 3.14159265f, 1),
                                  .enable = (rnd() & 1u) != 0u,
                                  .ctrl_mode = (uint8_t)(rnd() % 4u),
                                  .counter = counter[0][t]};
            if (rnd() % 4u == 0u) {
                c.thrust_N = pick(-750.0f, 750.0f, 0); /* ROV-sized values */
            }
            hf_can_thr_cmd_t co;
            if ((st = hf_can_pack_thr_cmd(&c, &fr)) != HF_CAN_OK ||
                (st = hf_can_unpack_thr_cmd(&fr, &co)) != HF_CAN_OK) {
                return fail("ThrCmd", st);
            }
            counter[0][t] = hf_can_counter_next(counter[0][t]);
            candump(log, &fr, seq++);
            fprintf(js, "{\"id\": %u, ", (unsigned)fr.id);
            print_cmd(js, "in", &c);
            fputs(", ", js);
            print_cmd(js, "out", &co);
            fputs("}\n", js);
            /* feedback */
            const hf_can_thr_fb_t b = {.thruster = (uint8_t)t,
                                       .thrust_N = pick(-2e6f, 2e6f, 1),
                                       .speed_rps = pick(-rps, rps, 1),
                                       .angle_rad = pick(-3.14159265f, 3.14159265f, 1),
                                       .faults = (uint8_t)(rnd() & HF_CAN_FAULT_MASK),
                                       .counter = counter[1][t]};
            hf_can_thr_fb_t bo;
            if ((st = hf_can_pack_thr_fb(&b, &fr)) != HF_CAN_OK ||
                (st = hf_can_unpack_thr_fb(&fr, &bo)) != HF_CAN_OK) {
                return fail("ThrFb", st);
            }
            counter[1][t] = hf_can_counter_next(counter[1][t]);
            candump(log, &fr, seq++);
            fprintf(js, "{\"id\": %u, ", (unsigned)fr.id);
            print_fb(js, "in", &b);
            fputs(", ", js);
            print_fb(js, "out", &bo);
            fputs("}\n", js);
            /* drive status */
            const hf_can_drv_status_t s = {.thruster = (uint8_t)t,
                                           .state = (uint8_t)(rnd() % 5u),
                                           .dc_link_V = pick(0.0f, 2000.0f, 1),
                                           .motor_temp_degC = pick(-40.0f, 200.0f, 1),
                                           .faults = (uint8_t)(rnd() & HF_CAN_FAULT_MASK),
                                           .drive_faults = (uint8_t)(rnd() & HF_CAN_DRVF_MASK),
                                           .rx_errors = (uint8_t)rnd(),
                                           .counter = counter[2][t]};
            hf_can_drv_status_t so;
            if ((st = hf_can_pack_drv_status(&s, &fr)) != HF_CAN_OK ||
                (st = hf_can_unpack_drv_status(&fr, &so)) != HF_CAN_OK) {
                return fail("DrvStatus", st);
            }
            counter[2][t] = hf_can_counter_next(counter[2][t]);
            candump(log, &fr, seq++);
            fprintf(js, "{\"id\": %u, ", (unsigned)fr.id);
            print_st(js, "in", &s);
            fputs(", ", js);
            print_st(js, "out", &so);
            fputs("}\n", js);
        }
        /* heartbeat */
        const uint8_t n = (uint8_t)(rnd() % 17u);
        const uint16_t m = (uint16_t)(n == 16u ? 0xFFFFu : (1u << n) - 1u);
        const hf_can_heartbeat_t h = {.enabled_mask = (uint16_t)(rnd() & m),
                                      .available_mask = (uint16_t)(rnd() & m),
                                      .ctrl_mode = (uint8_t)(rnd() % 4u),
                                      .health = (uint8_t)(rnd() % 3u),
                                      .n_thrusters = n,
                                      .counter = counter[3][0]};
        hf_can_heartbeat_t ho;
        hf_can_frame_t fr;
        int st;
        if ((st = hf_can_pack_heartbeat(&h, &fr)) != HF_CAN_OK ||
            (st = hf_can_unpack_heartbeat(&fr, &ho)) != HF_CAN_OK) {
            return fail("CtrlHeartbeat", st);
        }
        counter[3][0] = hf_can_counter_next(counter[3][0]);
        candump(log, &fr, seq++);
        fprintf(js, "{\"id\": %u, ", (unsigned)fr.id);
        print_hb(js, "in", &h);
        fputs(", ", js);
        print_hb(js, "out", &ho);
        fputs("}\n", js);
    }
    if (fclose(log) != 0 || fclose(js) != 0) {
        perror("hf_can_dump: close");
        return 1;
    }
    return 0;
}

static int decode_lines(void)
{
    char line[128];
    while (fgets(line, sizeof line, stdin)) {
        hf_can_frame_t fr = {0};
        char *p = line;
        char *end = NULL;
        fr.id = (uint32_t)strtoul(p, &end, 16);
        if (end == p || *end != '#') {
            fprintf(stderr, "hf_can_dump: bad line: %s", line);
            return 2;
        }
        p = end + 1;
        while (fr.len < 8u && p[0] && p[1] && p[0] != '\n') {
            const char hex[3] = {p[0], p[1], 0};
            fr.data[fr.len++] = (uint8_t)strtoul(hex, NULL, 16);
            p += 2;
        }
        uint8_t t = 0;
        int st;
        printf("{\"id\": %u, ", (unsigned)fr.id);
        switch (hf_can_frame_kind(fr.id, &t)) {
        case HF_CAN_KIND_HEARTBEAT: {
            hf_can_heartbeat_t m;
            st = hf_can_unpack_heartbeat(&fr, &m);
            if (st == HF_CAN_OK) {
                print_hb(stdout, "out", &m);
                fputs(", ", stdout);
            }
            break;
        }
        case HF_CAN_KIND_THR_CMD: {
            hf_can_thr_cmd_t m;
            st = hf_can_unpack_thr_cmd(&fr, &m);
            if (st == HF_CAN_OK) {
                print_cmd(stdout, "out", &m);
                fputs(", ", stdout);
            }
            break;
        }
        case HF_CAN_KIND_THR_FB: {
            hf_can_thr_fb_t m;
            st = hf_can_unpack_thr_fb(&fr, &m);
            if (st == HF_CAN_OK) {
                print_fb(stdout, "out", &m);
                fputs(", ", stdout);
            }
            break;
        }
        case HF_CAN_KIND_DRV_STATUS: {
            hf_can_drv_status_t m;
            st = hf_can_unpack_drv_status(&fr, &m);
            if (st == HF_CAN_OK) {
                print_st(stdout, "out", &m);
                fputs(", ", stdout);
            }
            break;
        }
        default:
            st = 1; /* not a holdfast identifier */
            break;
        }
        printf("\"thruster\": %u, \"status\": %d}\n", t, st);
    }
    return 0;
}

static int layout(void)
{
    uint32_t n = 0;
    const hf_can_signal_t *s = hf_can_signals(&n);
    for (uint32_t i = 0; i < n; ++i) {
        printf("{\"frame\": \"%s\", \"name\": \"%s\", \"start\": %u, \"len\": %u, \"bias\": %ld, "
               "\"scale\": %.9g, \"q_min\": %ld, \"q_max\": %ld, \"wire_per_si\": %.9g, "
               "\"has_invalid\": %s}\n",
               s[i].frame, s[i].name, s[i].start, s[i].len, (long)s[i].bias, (double)s[i].scale,
               (long)s[i].q_min, (long)s[i].q_max, (double)s[i].wire_per_si,
               s[i].has_invalid ? "true" : "false");
    }
    printf("{\"ids\": {\"CtrlHeartbeat\": %u, \"ThrCmd\": %u, \"ThrFb\": %u, \"DrvStatus\": %u}, "
           "\"max_thrusters\": %u}\n",
           HF_CAN_ID_HEARTBEAT, HF_CAN_ID_THR_CMD, HF_CAN_ID_THR_FB, HF_CAN_ID_DRV_STATUS,
           HF_CAN_MAX_THRUSTERS);
    return 0;
}

int main(int argc, char **argv)
{
    if (argc == 2 && argv[1][0] == 'l') {
        return layout();
    }
    if (argc == 2 && argv[1][0] == 'd') {
        return decode_lines();
    }
    if ((argc == 4 || argc == 5) && argv[1][0] == 'f') {
        const long n = argc == 5 ? strtol(argv[4], NULL, 10) : 40;
        if (n < 1 || n > 100000) {
            fprintf(stderr, "hf_can_dump: N must be 1..100000\n");
            return 2;
        }
        return frames(argv[2], argv[3], (unsigned)n);
    }
    fprintf(stderr, "usage: hf_can_dump layout | decode | frames LOG JSONL [N]\n");
    return 2;
}
