/// @file hf_can_codec.c
/// The holdfast CAN codec (hf_can_codec.h, docs/can.md). Every frame is handled as one 64-bit
/// little-endian word: DBC Intel signals are then plain shifts (bit b of the DBC = bit b of the
/// word). Scaled signals go through one table (hf_can_sig) that tests/can compares with
/// can/holdfast.dbc, so the numbers below exist once in C and once in the DBC, checked.
#include "hf_can_codec.h"

#include <math.h> /* NAN only: no libm function is called */

enum {
    SIG_CMD_THRUST = 0,
    SIG_CMD_SPEED,
    SIG_CMD_ANGLE,
    SIG_FB_THRUST,
    SIG_FB_SPEED,
    SIG_FB_ANGLE,
    SIG_ST_VOLTAGE,
    SIG_ST_TEMP,
    SIG_COUNT
};

/* Fields: frame, name, bias, scale, q_min, q_max, wire_per_si, start, len, has_invalid.
 * Offset binary: raw = q + bias, q = round(value / scale) (bias 2^(len-1) for signed values), so
 * the DBC offset is -bias * scale and physical zero is exactly raw = bias. Raw all-ones is
 * Invalid; q_min..q_max is the valid range (the DBC's [min|max] divided by the scale). */
static const hf_can_signal_t hf_can_sig[SIG_COUNT] = {
    {"ThrCmd", "ThrustSp", 8388608, 0.25f, -8000000, 8000000, 1.0f, 0, 24, true},
    {"ThrCmd", "SpeedSp", 8388608, 0.001f, -4000000, 4000000, 60.0f, 0, 24, true},
    {"ThrCmd", "AngleSp", 32768, 0.0001f, -31416, 31416, 1.0f, 24, 16, true},
    {"ThrFb", "ThrustEst", 524288, 4.0f, -500000, 500000, 1.0f, 0, 20, true},
    {"ThrFb", "Speed", 8192, 0.5f, -8000, 8000, 60.0f, 20, 14, true},
    {"ThrFb", "Angle", 2048, 0.0016f, -1964, 1964, 1.0f, 34, 12, true},
    {"DrvStatus", "DcLinkVoltage", 0, 0.5f, 0, 4000, 1.0f, 3, 12, true},
    {"DrvStatus", "MotorTemp", 40, 1.0f, -40, 200, 1.0f, 15, 8, true},
};

const hf_can_signal_t *hf_can_signals(uint32_t *n)
{
    if (n) {
        *n = SIG_COUNT;
    }
    return hf_can_sig;
}

uint8_t hf_can_crc8_j1850(const uint8_t *data, uint32_t len)
{
    /* MSB first, x^8 + x^4 + x^3 + x^2 + 1 (0x1D), register preset 0xFF, result XOR 0xFF. */
    uint32_t crc = 0xFFu;
    for (uint32_t i = 0; i < len; ++i) {
        crc ^= (uint32_t)data[i];
        for (int b = 0; b < 8; ++b) {
            crc = ((crc & 0x80u) != 0u ? (crc << 1) ^ 0x1Du : crc << 1) & 0xFFu;
        }
    }
    return (uint8_t)(crc ^ 0xFFu);
}

uint8_t hf_can_frame_crc(uint32_t id, const uint8_t *data)
{
    /* Data ID (identifier low byte, high byte) then payload bytes 0..6: one 9-byte message. */
    uint8_t buf[9];
    buf[0] = (uint8_t)(id & 0xFFu);
    buf[1] = (uint8_t)((id >> 8) & 0xFFu);
    for (uint32_t i = 0; i < HF_CAN_CRC_BYTE; ++i) {
        buf[2u + i] = data[i];
    }
    return hf_can_crc8_j1850(buf, 9u);
}

uint8_t hf_can_counter_next(uint8_t counter)
{
    return (uint8_t)((counter + 1u) & 0x0Fu);
}

hf_can_kind_t hf_can_frame_kind(uint32_t id, uint8_t *thruster)
{
    hf_can_kind_t kind = HF_CAN_KIND_UNKNOWN;
    uint32_t base = 0;
    if (id == HF_CAN_ID_HEARTBEAT) {
        kind = HF_CAN_KIND_HEARTBEAT;
        base = id;
    } else if (id >= HF_CAN_ID_THR_CMD && id < HF_CAN_ID_THR_CMD + HF_CAN_MAX_THRUSTERS) {
        kind = HF_CAN_KIND_THR_CMD;
        base = HF_CAN_ID_THR_CMD;
    } else if (id >= HF_CAN_ID_THR_FB && id < HF_CAN_ID_THR_FB + HF_CAN_MAX_THRUSTERS) {
        kind = HF_CAN_KIND_THR_FB;
        base = HF_CAN_ID_THR_FB;
    } else if (id >= HF_CAN_ID_DRV_STATUS && id < HF_CAN_ID_DRV_STATUS + HF_CAN_MAX_THRUSTERS) {
        kind = HF_CAN_KIND_DRV_STATUS;
        base = HF_CAN_ID_DRV_STATUS;
    }
    if (thruster) {
        *thruster = (uint8_t)(kind == HF_CAN_KIND_UNKNOWN ? 0u : id - base);
    }
    return kind;
}

/* ---- bit fields of the 64-bit frame word ------------------------------------------------- */

static uint64_t load_word(const uint8_t *data)
{
    uint64_t w = 0;
    for (uint32_t i = 0; i < 8u; ++i) {
        w |= (uint64_t)data[i] << (8u * i);
    }
    return w;
}

static uint32_t get_bits(uint64_t w, uint32_t start, uint32_t len)
{
    return (uint32_t)((w >> start) & ((1ull << len) - 1u));
}

static void set_bits(uint64_t *w, uint32_t start, uint32_t len, uint32_t v)
{
    const uint64_t mask = ((1ull << len) - 1u) << start;
    *w = (*w & ~mask) | (((uint64_t)v << start) & mask);
}

/* Finish a frame: counter into bits 52..55, the word into bytes 0..6, the CRC into byte 7. */
static void finish(uint32_t id, uint64_t w, uint8_t counter, hf_can_frame_t *out)
{
    set_bits(&w, HF_CAN_COUNTER_BIT, 4u, counter);
    out->id = id;
    out->len = (uint8_t)HF_CAN_DLC;
    for (uint32_t i = 0; i < HF_CAN_CRC_BYTE; ++i) {
        out->data[i] = (uint8_t)((w >> (8u * i)) & 0xFFu);
    }
    out->data[HF_CAN_CRC_BYTE] = hf_can_frame_crc(id, out->data);
}

/* Common receive checks: length 8, identifier of the expected kind (thruster index out), CRC.
 * The word is returned through *w. */
static hf_can_status_t open_frame(const hf_can_frame_t *in, hf_can_kind_t want, uint8_t *thruster,
                                  uint64_t *w)
{
    if (!in) {
        return HF_CAN_E_ARG;
    }
    if (in->len != HF_CAN_DLC) {
        return HF_CAN_E_DLC;
    }
    if (hf_can_frame_kind(in->id, thruster) != want) {
        return HF_CAN_E_ID;
    }
    if (hf_can_frame_crc(in->id, in->data) != in->data[HF_CAN_CRC_BYTE]) {
        return HF_CAN_E_CRC;
    }
    *w = load_word(in->data);
    return HF_CAN_OK;
}

/* ---- scaled signals ---------------------------------------------------------------------- */

/* Value (SI) -> raw. NaN -> all-ones where the signal has Invalid; otherwise
 * q = round(value * wire_per_si / scale), half away from zero, in [q_min, q_max]. The float
 * value is compared with the range before any conversion to an integer, so an infinity or a huge
 * value never reaches the (undefined) float -> int conversion. */
static hf_can_status_t encode(const hf_can_signal_t *s, float value, uint32_t *raw)
{
    const uint32_t all_ones = (uint32_t)((1ull << s->len) - 1u);
    if (value != value) {
        if (!s->has_invalid) {
            return HF_CAN_E_RANGE;
        }
        *raw = all_ones;
        return HF_CAN_OK;
    }
    const float v = value * s->wire_per_si / s->scale;
    if (!(v >= (float)s->q_min - 0.5f && v <= (float)s->q_max + 0.5f)) {
        return HF_CAN_E_RANGE;
    }
    /* |v| < 2^24 here, so v - t is exact and the rounding is exactly half away from zero. */
    int32_t q = (int32_t)v;
    const float frac = v - (float)q;
    if (frac >= 0.5f) {
        q += 1;
    } else if (frac <= -0.5f) {
        q -= 1;
    }
    if (q < s->q_min || q > s->q_max) {
        return HF_CAN_E_RANGE;
    }
    *raw = (uint32_t)(q + s->bias);
    return HF_CAN_OK;
}

/* Raw -> value (SI): all-ones -> NaN (if the signal has Invalid); raw - bias outside
 * [q_min, q_max]: HF_CAN_E_RANGE. */
static hf_can_status_t decode(const hf_can_signal_t *s, uint32_t raw, float *value)
{
    const uint32_t all_ones = (uint32_t)((1ull << s->len) - 1u);
    if (s->has_invalid && raw == all_ones) {
        *value = NAN;
        return HF_CAN_OK;
    }
    const int32_t q = (int32_t)raw - s->bias;
    if (q < s->q_min || q > s->q_max) {
        return HF_CAN_E_RANGE;
    }
    *value = (float)q * s->scale / s->wire_per_si;
    return HF_CAN_OK;
}

static hf_can_status_t put(uint64_t *w, uint32_t sig, float value)
{
    uint32_t raw = 0;
    const hf_can_status_t st = encode(&hf_can_sig[sig], value, &raw);
    if (st == HF_CAN_OK) {
        set_bits(w, hf_can_sig[sig].start, hf_can_sig[sig].len, raw);
    }
    return st;
}

static hf_can_status_t get(uint64_t w, uint32_t sig, float *value)
{
    return decode(&hf_can_sig[sig], get_bits(w, hf_can_sig[sig].start, hf_can_sig[sig].len), value);
}

/* ---- heartbeat --------------------------------------------------------------------------- */

/* Mask bits at or above n_thrusters must be clear (n_thrusters <= 16 checked before). */
static bool mask_fits(uint16_t mask, uint8_t n)
{
    return n >= 16u || ((uint32_t)mask >> n) == 0u;
}

hf_can_status_t hf_can_pack_heartbeat(const hf_can_heartbeat_t *msg, hf_can_frame_t *out)
{
    if (!msg || !out || msg->counter > 15u) {
        return HF_CAN_E_ARG;
    }
    if (msg->ctrl_mode > HF_CAN_MODE_MANUAL || msg->health > HF_CAN_HEALTH_FAULT ||
        msg->n_thrusters > HF_CAN_MAX_THRUSTERS ||
        !mask_fits(msg->enabled_mask, msg->n_thrusters) ||
        !mask_fits(msg->available_mask, msg->n_thrusters)) {
        return HF_CAN_E_RANGE;
    }
    uint64_t w = 0;
    set_bits(&w, 0u, 16u, msg->enabled_mask);
    set_bits(&w, 16u, 16u, msg->available_mask);
    set_bits(&w, 32u, 3u, msg->ctrl_mode);
    set_bits(&w, 35u, 2u, msg->health);
    set_bits(&w, 37u, 5u, msg->n_thrusters);
    finish(HF_CAN_ID_HEARTBEAT, w, msg->counter, out);
    return HF_CAN_OK;
}

hf_can_status_t hf_can_unpack_heartbeat(const hf_can_frame_t *in, hf_can_heartbeat_t *out)
{
    uint64_t w = 0;
    if (!out) {
        return HF_CAN_E_ARG;
    }
    const hf_can_status_t st = open_frame(in, HF_CAN_KIND_HEARTBEAT, 0, &w);
    if (st != HF_CAN_OK) {
        return st;
    }
    hf_can_heartbeat_t m;
    m.enabled_mask = (uint16_t)get_bits(w, 0u, 16u);
    m.available_mask = (uint16_t)get_bits(w, 16u, 16u);
    m.ctrl_mode = (uint8_t)get_bits(w, 32u, 3u);
    m.health = (uint8_t)get_bits(w, 35u, 2u);
    m.n_thrusters = (uint8_t)get_bits(w, 37u, 5u);
    m.counter = (uint8_t)get_bits(w, HF_CAN_COUNTER_BIT, 4u);
    if (m.ctrl_mode > HF_CAN_MODE_MANUAL || m.health > HF_CAN_HEALTH_FAULT ||
        m.n_thrusters > HF_CAN_MAX_THRUSTERS || !mask_fits(m.enabled_mask, m.n_thrusters) ||
        !mask_fits(m.available_mask, m.n_thrusters)) {
        return HF_CAN_E_RANGE;
    }
    *out = m;
    return HF_CAN_OK;
}

/* ---- thruster command -------------------------------------------------------------------- */

hf_can_status_t hf_can_pack_thr_cmd(const hf_can_thr_cmd_t *msg, hf_can_frame_t *out)
{
    if (!msg || !out || msg->thruster >= HF_CAN_MAX_THRUSTERS || msg->counter > 15u) {
        return HF_CAN_E_ARG;
    }
    if (msg->sp_mode > HF_CAN_SP_SPEED || msg->ctrl_mode > HF_CAN_MODE_MANUAL) {
        return HF_CAN_E_RANGE;
    }
    uint64_t w = 0;
    hf_can_status_t st = msg->sp_mode == HF_CAN_SP_THRUST ? put(&w, SIG_CMD_THRUST, msg->thrust_N)
                                                          : put(&w, SIG_CMD_SPEED, msg->speed_rps);
    if (st == HF_CAN_OK) {
        st = put(&w, SIG_CMD_ANGLE, msg->angle_rad);
    }
    if (st != HF_CAN_OK) {
        return st;
    }
    set_bits(&w, 40u, 1u, msg->enable ? 1u : 0u);
    set_bits(&w, 41u, 2u, msg->sp_mode);
    set_bits(&w, 43u, 3u, msg->ctrl_mode);
    finish(HF_CAN_ID_THR_CMD + msg->thruster, w, msg->counter, out);
    return HF_CAN_OK;
}

hf_can_status_t hf_can_unpack_thr_cmd(const hf_can_frame_t *in, hf_can_thr_cmd_t *out)
{
    uint64_t w = 0;
    hf_can_thr_cmd_t m;
    if (!out) {
        return HF_CAN_E_ARG;
    }
    hf_can_status_t st = open_frame(in, HF_CAN_KIND_THR_CMD, &m.thruster, &w);
    if (st != HF_CAN_OK) {
        return st;
    }
    m.enable = get_bits(w, 40u, 1u) != 0u;
    m.sp_mode = (uint8_t)get_bits(w, 41u, 2u);
    m.ctrl_mode = (uint8_t)get_bits(w, 43u, 3u);
    m.counter = (uint8_t)get_bits(w, HF_CAN_COUNTER_BIT, 4u);
    m.thrust_N = NAN;
    m.speed_rps = NAN;
    if (m.sp_mode > HF_CAN_SP_SPEED || m.ctrl_mode > HF_CAN_MODE_MANUAL) {
        return HF_CAN_E_RANGE;
    }
    st = m.sp_mode == HF_CAN_SP_THRUST ? get(w, SIG_CMD_THRUST, &m.thrust_N)
                                       : get(w, SIG_CMD_SPEED, &m.speed_rps);
    if (st == HF_CAN_OK) {
        st = get(w, SIG_CMD_ANGLE, &m.angle_rad);
    }
    if (st == HF_CAN_OK) {
        *out = m;
    }
    return st;
}

/* ---- thruster feedback ------------------------------------------------------------------- */

hf_can_status_t hf_can_pack_thr_fb(const hf_can_thr_fb_t *msg, hf_can_frame_t *out)
{
    if (!msg || !out || msg->thruster >= HF_CAN_MAX_THRUSTERS || msg->counter > 15u) {
        return HF_CAN_E_ARG;
    }
    if ((msg->faults & ~(unsigned)HF_CAN_FAULT_MASK) != 0u) {
        return HF_CAN_E_RANGE;
    }
    uint64_t w = 0;
    hf_can_status_t st = put(&w, SIG_FB_THRUST, msg->thrust_N);
    if (st == HF_CAN_OK) {
        st = put(&w, SIG_FB_SPEED, msg->speed_rps);
    }
    if (st == HF_CAN_OK) {
        st = put(&w, SIG_FB_ANGLE, msg->angle_rad);
    }
    if (st != HF_CAN_OK) {
        return st;
    }
    set_bits(&w, 46u, 6u, msg->faults);
    finish(HF_CAN_ID_THR_FB + msg->thruster, w, msg->counter, out);
    return HF_CAN_OK;
}

hf_can_status_t hf_can_unpack_thr_fb(const hf_can_frame_t *in, hf_can_thr_fb_t *out)
{
    uint64_t w = 0;
    hf_can_thr_fb_t m;
    if (!out) {
        return HF_CAN_E_ARG;
    }
    hf_can_status_t st = open_frame(in, HF_CAN_KIND_THR_FB, &m.thruster, &w);
    if (st != HF_CAN_OK) {
        return st;
    }
    m.faults = (uint8_t)get_bits(w, 46u, 6u);
    m.counter = (uint8_t)get_bits(w, HF_CAN_COUNTER_BIT, 4u);
    st = get(w, SIG_FB_THRUST, &m.thrust_N);
    if (st == HF_CAN_OK) {
        st = get(w, SIG_FB_SPEED, &m.speed_rps);
    }
    if (st == HF_CAN_OK) {
        st = get(w, SIG_FB_ANGLE, &m.angle_rad);
    }
    if (st == HF_CAN_OK) {
        *out = m;
    }
    return st;
}

/* ---- drive status ------------------------------------------------------------------------ */

hf_can_status_t hf_can_pack_drv_status(const hf_can_drv_status_t *msg, hf_can_frame_t *out)
{
    if (!msg || !out || msg->thruster >= HF_CAN_MAX_THRUSTERS || msg->counter > 15u) {
        return HF_CAN_E_ARG;
    }
    if (msg->state > HF_CAN_DRV_LOCAL || (msg->faults & ~(unsigned)HF_CAN_FAULT_MASK) != 0u ||
        (msg->drive_faults & ~(unsigned)HF_CAN_DRVF_MASK) != 0u) {
        return HF_CAN_E_RANGE;
    }
    uint64_t w = 0;
    hf_can_status_t st = put(&w, SIG_ST_VOLTAGE, msg->dc_link_V);
    if (st == HF_CAN_OK) {
        st = put(&w, SIG_ST_TEMP, msg->motor_temp_degC);
    }
    if (st != HF_CAN_OK) {
        return st;
    }
    set_bits(&w, 0u, 3u, msg->state);
    set_bits(&w, 23u, 6u, msg->faults);
    set_bits(&w, 29u, 8u, msg->drive_faults);
    set_bits(&w, 37u, 8u, msg->rx_errors);
    finish(HF_CAN_ID_DRV_STATUS + msg->thruster, w, msg->counter, out);
    return HF_CAN_OK;
}

hf_can_status_t hf_can_unpack_drv_status(const hf_can_frame_t *in, hf_can_drv_status_t *out)
{
    uint64_t w = 0;
    hf_can_drv_status_t m;
    if (!out) {
        return HF_CAN_E_ARG;
    }
    hf_can_status_t st = open_frame(in, HF_CAN_KIND_DRV_STATUS, &m.thruster, &w);
    if (st != HF_CAN_OK) {
        return st;
    }
    m.state = (uint8_t)get_bits(w, 0u, 3u);
    m.faults = (uint8_t)get_bits(w, 23u, 6u);
    m.drive_faults = (uint8_t)get_bits(w, 29u, 8u);
    m.rx_errors = (uint8_t)get_bits(w, 37u, 8u);
    m.counter = (uint8_t)get_bits(w, HF_CAN_COUNTER_BIT, 4u);
    if (m.state > HF_CAN_DRV_LOCAL || (m.drive_faults & ~(unsigned)HF_CAN_DRVF_MASK) != 0u) {
        return HF_CAN_E_RANGE;
    }
    st = get(w, SIG_ST_VOLTAGE, &m.dc_link_V);
    if (st == HF_CAN_OK) {
        st = get(w, SIG_ST_TEMP, &m.motor_temp_degC);
    }
    if (st == HF_CAN_OK) {
        *out = m;
    }
    return st;
}

/* ---- receive counter check --------------------------------------------------------------- */

static void count(uint32_t *c)
{
    if (*c != UINT32_MAX) {
        *c += 1u;
    }
}

hf_can_status_t hf_can_seq_init(hf_can_seq_t *self, const hf_can_seq_config_t *cfg)
{
    if (!self || !cfg || cfg->max_lost > 14u) {
        return HF_CAN_E_ARG;
    }
    self->cfg = *cfg;
    self->n_ok = 0;
    self->n_lost = 0;
    self->n_repeat = 0;
    self->n_rejected = 0;
    hf_can_seq_reset(self);
    return HF_CAN_OK;
}

void hf_can_seq_reset(hf_can_seq_t *self)
{
    self->synced = false;
    self->last = 0;
    self->repeats = 0;
}

hf_can_status_t hf_can_seq_check(hf_can_seq_t *self, uint8_t counter)
{
    if (!self || counter > 15u) {
        return HF_CAN_E_ARG;
    }
    if (!self->synced) {
        self->synced = true;
        self->last = counter;
        self->repeats = 0;
        count(&self->n_ok);
        return HF_CAN_OK;
    }
    const uint32_t step = (uint32_t)(counter - self->last) & 0x0Fu;
    if (step == 0u) {
        count(&self->n_repeat);
        if (self->repeats < self->cfg.max_repeat) {
            self->repeats++;
            count(&self->n_ok);
            return HF_CAN_OK;
        }
        count(&self->n_rejected);
        return HF_CAN_E_REPEAT;
    }
    self->last = counter;
    self->repeats = 0;
    if (step <= (uint32_t)self->cfg.max_lost + 1u) {
        const uint32_t lost = step - 1u;
        self->n_lost = UINT32_MAX - self->n_lost < lost ? UINT32_MAX : self->n_lost + lost;
        count(&self->n_ok);
        return HF_CAN_OK;
    }
    /* A jump: this frame is refused and the sequence restarts from it. */
    count(&self->n_rejected);
    return HF_CAN_E_SEQUENCE;
}
