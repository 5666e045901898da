/// @file fuzz_can.c
/// libFuzzer harness: the CAN frame decoder (can/hf_can_codec.c; docs/fuzzing.md) - a sequence
/// of arbitrary frames (identifier, length, 8 data bytes; the CRC byte either as given or made
/// right, so the fuzzer gets past the CRC) through hf_can_frame_kind, every hf_can_unpack_*,
/// and hf_can_seq_check on the counters of the frames that unpack.
///
/// Checks:
///  - an unpack for another kind than hf_can_frame_kind's answers HF_CAN_E_ID (or E_DLC first);
///  - a frame that unpacks has every field within its documented range or NaN (Invalid), the
///    thruster index of its identifier, the counter of bits 52..55, and a wrong CRC never
///    unpacks;
///  - packing what was unpacked succeeds and unpacks to the same values (round trip);
///  - hf_can_seq_check answers as an independent model of its documented rule (first frame
///    accepted; step 1..max_lost+1 accepted; step 0 accepted max_repeat times in a row; any
///    other step refused and the sequence restarted there), with consistent counters.
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fuzz_input.h"
#include "hf_can_codec.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

#define FAIL(...)                                                                                  \
    do {                                                                                           \
        fprintf(stderr, "fuzz invariant violated: " __VA_ARGS__);                                  \
        fputc('\n', stderr);                                                                       \
        abort();                                                                                   \
    } while (0)

/// The model of one receive counter (docs of hf_can_seq_check).
typedef struct {
    bool synced;
    uint8_t last, repeats;
} seq_model_t;

static hf_can_status_t model_check(seq_model_t *m, const hf_can_seq_config_t *cfg, uint8_t c)
{
    if (!m->synced) {
        m->synced = true;
        m->last = c;
        m->repeats = 0;
        return HF_CAN_OK;
    }
    const unsigned step = (unsigned)((c + 16U - m->last) % 16U);
    if (step == 0U) {
        if (m->repeats < cfg->max_repeat) {
            m->repeats++;
            return HF_CAN_OK;
        }
        return HF_CAN_E_REPEAT;
    }
    m->last = c;
    m->repeats = 0;
    return step <= (unsigned)cfg->max_lost + 1U ? HF_CAN_OK : HF_CAN_E_SEQUENCE;
}

static bool same_f(float a, float b)
{
    return (isnan(a) && isnan(b)) || a == b;
}

static void in_range(const char *what, float v, float lo, float hi)
{
    if (!isnan(v) && !(v >= lo && v <= hi)) {
        FAIL("%s = %.9g outside [%g, %g]", what, (double)v, (double)lo, (double)hi);
    }
}

/// One receive counter per frame kind and thruster. A counter is set up from g_fresh (what
/// hf_can_seq_init made of this input's configuration) when an input first uses it: an input
/// touches a few of the 80, and initialising all of them took a seventh of the run time.
static hf_can_seq_t g_seq[5][16];
static seq_model_t g_model[5][16];
static hf_can_seq_t g_fresh;
static uint32_t g_used[5]; /* bit i: g_seq[k][i] set up in this input */

static void seq(hf_can_kind_t k, uint8_t thr, uint8_t counter)
{
    hf_can_seq_t *s = &g_seq[k][thr];
    if (((g_used[k] >> thr) & 1U) == 0U) {
        g_used[k] |= 1U << thr;
        *s = g_fresh;
        memset(&g_model[k][thr], 0, sizeof(g_model[k][thr]));
    }
    const uint32_t before = s->n_ok + s->n_rejected;
    const hf_can_status_t want = model_check(&g_model[k][thr], &s->cfg, counter);
    const hf_can_status_t got = hf_can_seq_check(s, counter);
    if (got != want) {
        FAIL("hf_can_seq_check(counter %u, max_lost %u, max_repeat %u): %d, the rule gives %d",
             counter, s->cfg.max_lost, s->cfg.max_repeat, (int)got, (int)want);
    }
    if (s->n_ok + s->n_rejected != before + 1U) {
        FAIL("hf_can_seq_check: a frame neither accepted nor refused in the counters");
    }
}

static void one_frame(const hf_can_frame_t *fr, bool crc_ok)
{
    uint8_t thr = 0xFF;
    const hf_can_kind_t kind = hf_can_frame_kind(fr->id, &thr);
    if (kind != HF_CAN_KIND_UNKNOWN && kind != HF_CAN_KIND_HEARTBEAT && thr >= 16U) {
        FAIL("hf_can_frame_kind(0x%x): thruster %u", (unsigned)fr->id, thr);
    }
    hf_can_heartbeat_t hb;
    hf_can_thr_cmd_t cmd;
    hf_can_thr_fb_t fb;
    hf_can_drv_status_t ds;
    const hf_can_status_t s[5] = {0, hf_can_unpack_heartbeat(fr, &hb),
                                  hf_can_unpack_thr_cmd(fr, &cmd), hf_can_unpack_thr_fb(fr, &fb),
                                  hf_can_unpack_drv_status(fr, &ds)};
    for (int k = 1; k <= 4; ++k) {
        if (k != (int)kind && s[k] != HF_CAN_E_ID && s[k] != HF_CAN_E_DLC) {
            FAIL("id 0x%x (kind %d) unpacked as kind %d: %d", (unsigned)fr->id, (int)kind, k,
                 (int)s[k]);
        }
        if (s[k] == HF_CAN_OK && !crc_ok) {
            FAIL("id 0x%x: a frame with a wrong CRC unpacked", (unsigned)fr->id);
        }
    }
    if (kind == HF_CAN_KIND_UNKNOWN || s[kind] != HF_CAN_OK) {
        return;
    }
    const uint8_t counter = (uint8_t)(fr->data[6] >> 4);
    hf_can_frame_t re;
    switch (kind) {
    case HF_CAN_KIND_HEARTBEAT: {
        if (hb.counter != counter || hb.ctrl_mode > 3U || hb.health > 2U || hb.n_thrusters > 16U) {
            FAIL("heartbeat out of range");
        }
        hf_can_heartbeat_t b2;
        if (hf_can_pack_heartbeat(&hb, &re) != HF_CAN_OK ||
            hf_can_unpack_heartbeat(&re, &b2) != HF_CAN_OK || memcmp(&hb, &b2, sizeof(hb)) != 0) {
            FAIL("heartbeat round trip");
        }
        break;
    }
    case HF_CAN_KIND_THR_CMD: {
        if (cmd.thruster != thr || cmd.counter != counter || cmd.ctrl_mode > 3U ||
            cmd.sp_mode > 1U) {
            FAIL("thr_cmd header out of range");
        }
        in_range("thr_cmd.thrust_N", cmd.thrust_N, -2e6f, 2e6f);
        in_range("thr_cmd.speed_rps", cmd.speed_rps, -66.67f, 66.67f);
        in_range("thr_cmd.angle_rad", cmd.angle_rad, -3.1416f, 3.1416f);
        if ((cmd.sp_mode == HF_CAN_SP_THRUST && !isnan(cmd.speed_rps)) ||
            (cmd.sp_mode == HF_CAN_SP_SPEED && !isnan(cmd.thrust_N))) {
            FAIL("thr_cmd: the set point sp_mode does not select is not NaN");
        }
        hf_can_thr_cmd_t c2;
        if (hf_can_pack_thr_cmd(&cmd, &re) != HF_CAN_OK ||
            hf_can_unpack_thr_cmd(&re, &c2) != HF_CAN_OK || !same_f(cmd.thrust_N, c2.thrust_N) ||
            !same_f(cmd.speed_rps, c2.speed_rps) || !same_f(cmd.angle_rad, c2.angle_rad) ||
            cmd.enable != c2.enable || cmd.sp_mode != c2.sp_mode || cmd.ctrl_mode != c2.ctrl_mode ||
            cmd.counter != c2.counter) {
            FAIL("thr_cmd round trip: thrust %.9g speed %.9g angle %.9g -> %.9g %.9g %.9g",
                 (double)cmd.thrust_N, (double)cmd.speed_rps, (double)cmd.angle_rad,
                 (double)c2.thrust_N, (double)c2.speed_rps, (double)c2.angle_rad);
        }
        break;
    }
    case HF_CAN_KIND_THR_FB: {
        if (fb.thruster != thr || fb.counter != counter || (fb.faults & ~63U) != 0U) {
            FAIL("thr_fb header out of range");
        }
        in_range("thr_fb.thrust_N", fb.thrust_N, -2e6f, 2e6f);
        in_range("thr_fb.speed_rps", fb.speed_rps, -66.67f, 66.67f);
        in_range("thr_fb.angle_rad", fb.angle_rad, -3.1424f, 3.1424f);
        hf_can_thr_fb_t f2;
        if (hf_can_pack_thr_fb(&fb, &re) != HF_CAN_OK ||
            hf_can_unpack_thr_fb(&re, &f2) != HF_CAN_OK || !same_f(fb.thrust_N, f2.thrust_N) ||
            !same_f(fb.speed_rps, f2.speed_rps) || !same_f(fb.angle_rad, f2.angle_rad) ||
            fb.faults != f2.faults || fb.counter != f2.counter) {
            FAIL("thr_fb round trip: thrust %.9g speed %.9g angle %.9g -> %.9g %.9g %.9g",
                 (double)fb.thrust_N, (double)fb.speed_rps, (double)fb.angle_rad,
                 (double)f2.thrust_N, (double)f2.speed_rps, (double)f2.angle_rad);
        }
        break;
    }
    case HF_CAN_KIND_DRV_STATUS: {
        if (ds.thruster != thr || ds.counter != counter || ds.state > 4U ||
            (ds.faults & ~63U) != 0U || (ds.drive_faults & ~127U) != 0U) {
            FAIL("drv_status header out of range");
        }
        in_range("drv_status.dc_link_V", ds.dc_link_V, 0.0f, 2000.0f);
        in_range("drv_status.motor_temp_degC", ds.motor_temp_degC, -40.0f, 200.0f);
        hf_can_drv_status_t d2;
        if (hf_can_pack_drv_status(&ds, &re) != HF_CAN_OK ||
            hf_can_unpack_drv_status(&re, &d2) != HF_CAN_OK ||
            !same_f(ds.dc_link_V, d2.dc_link_V) ||
            !same_f(ds.motor_temp_degC, d2.motor_temp_degC) || ds.state != d2.state ||
            ds.faults != d2.faults || ds.drive_faults != d2.drive_faults ||
            ds.rx_errors != d2.rx_errors || ds.counter != d2.counter) {
            FAIL("drv_status round trip");
        }
        break;
    }
    case HF_CAN_KIND_UNKNOWN:
        return;
    }
    seq(kind, kind == HF_CAN_KIND_HEARTBEAT ? 0U : thr, counter);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    fz_t f = fz_make(data, size);
    hf_can_seq_config_t cfg;
    cfg.max_lost = (uint8_t)(fz_u8(&f) % 16U); /* 15: refused by init, the default is used */
    cfg.max_repeat = (uint8_t)(fz_u8(&f) % 4U);
    const hf_can_seq_config_t dflt = {2, 0};
    memset(&g_fresh, 0xA5, sizeof(g_fresh)); /* init must set every field */
    if (hf_can_seq_init(&g_fresh, &cfg) != HF_CAN_OK) {
        if (cfg.max_lost <= 14U) {
            FAIL("hf_can_seq_init refused max_lost %u", cfg.max_lost);
        }
        (void)hf_can_seq_init(&g_fresh, &dflt);
    }
    if (g_fresh.synced || g_fresh.repeats != 0U || g_fresh.n_ok != 0U || g_fresh.n_lost != 0U ||
        g_fresh.n_repeat != 0U || g_fresh.n_rejected != 0U) {
        FAIL("hf_can_seq_init left a field set");
    }
    memset(g_used, 0, sizeof(g_used));
    while (!fz_empty(&f)) {
        const uint8_t hdr = fz_u8(&f);
        hf_can_frame_t fr;
        memset(&fr, 0, sizeof(fr));
        if ((hdr & 2U) != 0U) {
            fr.id = fz_u32(&f);
        } else {
            static const uint32_t base[4] = {HF_CAN_ID_HEARTBEAT, HF_CAN_ID_THR_CMD,
                                             HF_CAN_ID_THR_FB, HF_CAN_ID_DRV_STATUS};
            fr.id = base[(hdr >> 2) & 3U] + ((hdr >> 2) & 3U ? (uint32_t)fz_u8(&f) % 18U : 0U);
        }
        fr.len = (hdr & 16U) != 0U ? fz_u8(&f) : 8U;
        for (int i = 0; i < 8; ++i) {
            fr.data[i] = fz_u8(&f);
        }
        if ((hdr & 1U) != 0U) {
            fr.data[7] = hf_can_frame_crc(fr.id & 0x7FFU, fr.data);
        }
        const bool crc_ok = fr.id <= 0x7FFU && hf_can_frame_crc(fr.id, fr.data) == fr.data[7];
        one_frame(&fr, crc_ok);
        if ((hdr & 0xE0U) == 0xE0U) { /* a timeout: forget every sequence */
            for (int k = 0; k < 5; ++k) {
                for (int i = 0; i < 16; ++i) {
                    if (((g_used[k] >> i) & 1U) != 0U) {
                        hf_can_seq_reset(&g_seq[k][i]);
                        g_model[k][i].synced = false;
                    }
                }
            }
        }
    }
    return 0;
}
