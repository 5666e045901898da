/// Unit tests of the CAN codec (can/hf_can_codec.h, docs/can.md): CRC-8/SAE-J1850 against the
/// catalogue's check value and AUTOSAR's published vectors, the worked example of docs/can.md,
/// round trips of every frame kind over random values, the Invalid (NaN) and range encoding,
/// receive-side rejection (length, identifier, CRC, single and double bit errors, reserved values)
/// and the counter check's tolerance.
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "hf_can_codec.h"

/* xorshift32: deterministic pseudo-random inputs. */
static uint32_t rng_state = 0x12345678u;
static uint32_t rnd(void)
{
    rng_state ^= rng_state << 13;
    rng_state ^= rng_state >> 17;
    rng_state ^= rng_state << 5;
    return rng_state;
}
/* Uniform in [lo, hi]. */
static float rnd_in(float lo, float hi)
{
    return lo + (hi - lo) * (float)(rnd() >> 8) / 16777215.0f;
}

static void test_crc8__check_value_of_123456789_is_0x4b(void **state)
{
    (void)state;
    const uint8_t msg[] = {'1', '2', '3', '4', '5', '6', '7', '8', '9'};
    assert_int_equal(hf_can_crc8_j1850(msg, sizeof msg), 0x4B);
}

static void test_crc8__autosar_sae_j1850_vectors(void **state)
{
    (void)state;
    /* AUTOSAR SWS CRC Library, CRC8 (SAE J1850) result table. */
    static const struct {
        uint8_t len;
        uint8_t data[9];
        uint8_t crc;
    } v[] = {
        {4, {0x00, 0x00, 0x00, 0x00}, 0x59},
        {3, {0xF2, 0x01, 0x83}, 0x37},
        {4, {0x0F, 0xAA, 0x00, 0x55}, 0x79},
        {4, {0x00, 0xFF, 0x55, 0x11}, 0xB8},
        {9, {0x33, 0x22, 0x55, 0xAA, 0xBB, 0xCC, 0xDD, 0xEE, 0xFF}, 0xCB},
        {3, {0x92, 0x6B, 0x55}, 0x8C},
        {4, {0xFF, 0xFF, 0xFF, 0xFF}, 0x74},
    };
    for (size_t i = 0; i < sizeof v / sizeof v[0]; ++i) {
        assert_int_equal(hf_can_crc8_j1850(v[i].data, v[i].len), v[i].crc);
    }
    assert_int_equal(hf_can_crc8_j1850(NULL, 0), 0x00);
}

static void test_crc8__residue_of_a_codeword_is_constant(void **state)
{
    (void)state;
    /* Appending the CRC to its message gives a codeword whose CRC (with the final XOR) is the
     * constant 0xC4 ^ 0xFF = 0x3B (catalogue residue 0xC4), whatever the message. */
    for (int k = 0; k < 200; ++k) {
        uint8_t buf[10];
        const uint32_t n = 1u + rnd() % 9u;
        for (uint32_t i = 0; i < n; ++i) {
            buf[i] = (uint8_t)rnd();
        }
        buf[n] = hf_can_crc8_j1850(buf, n);
        assert_int_equal(hf_can_crc8_j1850(buf, n + 1u), 0xC4 ^ 0xFF);
    }
}

/* The worked example of docs/can.md: thruster 5 (No.6 main propeller of the tanker), thrust set
 * point 1 200 000 N, rudder 0.1745 rad, run, DP, counter 7. */
static void test_can__docs_worked_example_frame(void **state)
{
    (void)state;
    const hf_can_thr_cmd_t cmd = {.thruster = 5,
                                  .sp_mode = HF_CAN_SP_THRUST,
                                  .thrust_N = 1200000.0f,
                                  .speed_rps = NAN,
                                  .angle_rad = 0.1745f,
                                  .enable = true,
                                  .ctrl_mode = HF_CAN_MODE_DP,
                                  .counter = 7};
    hf_can_frame_t f;
    assert_int_equal(hf_can_pack_thr_cmd(&cmd, &f), HF_CAN_OK);
    const uint8_t want[7] = {0x00, 0x3E, 0xC9, 0xD1, 0x86, 0x09, 0x70};
    assert_int_equal(f.id, 0x105);
    assert_int_equal(f.len, 8);
    assert_memory_equal(f.data, want, 7);
    const uint8_t crc_in[9] = {0x05, 0x01, 0x00, 0x3E, 0xC9, 0xD1, 0x86, 0x09, 0x70};
    assert_int_equal(f.data[7], hf_can_crc8_j1850(crc_in, 9));
    assert_int_equal(f.data[7], 0x42);
}

static void test_can__frame_kind_and_thruster_index_from_identifier(void **state)
{
    (void)state;
    uint8_t t = 99;
    assert_int_equal(hf_can_frame_kind(0x080, &t), HF_CAN_KIND_HEARTBEAT);
    assert_int_equal(t, 0);
    assert_int_equal(hf_can_frame_kind(0x10F, &t), HF_CAN_KIND_THR_CMD);
    assert_int_equal(t, 15);
    assert_int_equal(hf_can_frame_kind(0x183, &t), HF_CAN_KIND_THR_FB);
    assert_int_equal(t, 3);
    assert_int_equal(hf_can_frame_kind(0x200, &t), HF_CAN_KIND_DRV_STATUS);
    assert_int_equal(t, 0);
    assert_int_equal(hf_can_frame_kind(0x110, &t), HF_CAN_KIND_UNKNOWN);
    assert_int_equal(hf_can_frame_kind(0x081, NULL), HF_CAN_KIND_UNKNOWN);
    assert_int_equal(hf_can_frame_kind(0x7FF, NULL), HF_CAN_KIND_UNKNOWN);
}

/* |got - want| within half a step (plus float rounding of the value itself). */
static void assert_within_half_lsb(float got, float want, float lsb_si)
{
    const float tol = 0.5f * lsb_si + 4e-7f * fabsf(want);
    if (!(fabsf(got - want) <= tol)) {
        fail_msg("decoded %.9g, sent %.9g, tolerance %.3g", (double)got, (double)want, (double)tol);
    }
}

static void test_can__thr_cmd_round_trip_within_half_a_step(void **state)
{
    (void)state;
    for (int k = 0; k < 20000; ++k) {
        hf_can_thr_cmd_t in = {.thruster = (uint8_t)(rnd() % 16u),
                               .sp_mode = (uint8_t)(rnd() % 2u),
                               .thrust_N = rnd_in(-2e6f, 2e6f),
                               .speed_rps = rnd_in(-4000.0f / 60.0f, 4000.0f / 60.0f),
                               .angle_rad = rnd_in(-3.14159265f, 3.14159265f),
                               .enable = (rnd() & 1u) != 0u,
                               .ctrl_mode = (uint8_t)(rnd() % 4u),
                               .counter = (uint8_t)(rnd() % 16u)};
        if (k % 7 == 0) {
            in.thrust_N = rnd_in(-750.0f, 750.0f); /* the ROV's range */
        }
        hf_can_frame_t f;
        hf_can_thr_cmd_t out;
        assert_int_equal(hf_can_pack_thr_cmd(&in, &f), HF_CAN_OK);
        assert_int_equal(hf_can_unpack_thr_cmd(&f, &out), HF_CAN_OK);
        assert_int_equal(out.thruster, in.thruster);
        assert_int_equal(out.sp_mode, in.sp_mode);
        assert_int_equal(out.enable, in.enable);
        assert_int_equal(out.ctrl_mode, in.ctrl_mode);
        assert_int_equal(out.counter, in.counter);
        if (in.sp_mode == HF_CAN_SP_THRUST) {
            assert_within_half_lsb(out.thrust_N, in.thrust_N, 0.25f);
            assert_true(isnan(out.speed_rps));
        } else {
            assert_within_half_lsb(out.speed_rps, in.speed_rps, 0.001f / 60.0f);
            assert_true(isnan(out.thrust_N));
        }
        assert_within_half_lsb(out.angle_rad, in.angle_rad, 1e-4f);
        /* pack(unpack(frame)) reproduces the frame bit for bit */
        hf_can_frame_t g;
        assert_int_equal(hf_can_pack_thr_cmd(&out, &g), HF_CAN_OK);
        assert_memory_equal(f.data, g.data, 8);
    }
}

static void test_can__thr_fb_round_trip_within_half_a_step(void **state)
{
    (void)state;
    for (int k = 0; k < 20000; ++k) {
        const hf_can_thr_fb_t in = {.thruster = (uint8_t)(rnd() % 16u),
                                    .thrust_N = rnd_in(-2e6f, 2e6f),
                                    .speed_rps = rnd_in(-4000.0f / 60.0f, 4000.0f / 60.0f),
                                    .angle_rad = rnd_in(-3.14159265f, 3.14159265f),
                                    .faults = (uint8_t)(rnd() & HF_CAN_FAULT_MASK),
                                    .counter = (uint8_t)(rnd() % 16u)};
        hf_can_frame_t f;
        hf_can_thr_fb_t out;
        assert_int_equal(hf_can_pack_thr_fb(&in, &f), HF_CAN_OK);
        assert_int_equal(f.id, HF_CAN_ID_THR_FB + in.thruster);
        assert_int_equal(hf_can_unpack_thr_fb(&f, &out), HF_CAN_OK);
        assert_int_equal(out.thruster, in.thruster);
        assert_int_equal(out.faults, in.faults);
        assert_int_equal(out.counter, in.counter);
        assert_within_half_lsb(out.thrust_N, in.thrust_N, 4.0f);
        assert_within_half_lsb(out.speed_rps, in.speed_rps, 0.5f / 60.0f);
        assert_within_half_lsb(out.angle_rad, in.angle_rad, 0.0016f);
    }
}

static void test_can__drv_status_and_heartbeat_round_trip(void **state)
{
    (void)state;
    for (int k = 0; k < 5000; ++k) {
        const hf_can_drv_status_t in = {.thruster = (uint8_t)(rnd() % 16u),
                                        .state = (uint8_t)(rnd() % 5u),
                                        .dc_link_V = rnd_in(0.0f, 2000.0f),
                                        .motor_temp_degC = rnd_in(-40.0f, 200.0f),
                                        .faults = (uint8_t)(rnd() & HF_CAN_FAULT_MASK),
                                        .drive_faults = (uint8_t)(rnd() & HF_CAN_DRVF_MASK),
                                        .rx_errors = (uint8_t)rnd(),
                                        .counter = (uint8_t)(rnd() % 16u)};
        hf_can_frame_t f;
        hf_can_drv_status_t out;
        assert_int_equal(hf_can_pack_drv_status(&in, &f), HF_CAN_OK);
        assert_int_equal(hf_can_unpack_drv_status(&f, &out), HF_CAN_OK);
        assert_int_equal(out.thruster, in.thruster);
        assert_int_equal(out.state, in.state);
        assert_int_equal(out.faults, in.faults);
        assert_int_equal(out.drive_faults, in.drive_faults);
        assert_int_equal(out.rx_errors, in.rx_errors);
        assert_int_equal(out.counter, in.counter);
        assert_within_half_lsb(out.dc_link_V, in.dc_link_V, 0.5f);
        assert_within_half_lsb(out.motor_temp_degC, in.motor_temp_degC, 1.0f);

        const uint8_t n = (uint8_t)(rnd() % 17u);
        const uint16_t m = (uint16_t)(n == 16u ? 0xFFFFu : (1u << n) - 1u);
        const hf_can_heartbeat_t hb = {.enabled_mask = (uint16_t)(rnd() & m),
                                       .available_mask = (uint16_t)(rnd() & m),
                                       .ctrl_mode = (uint8_t)(rnd() % 4u),
                                       .health = (uint8_t)(rnd() % 3u),
                                       .n_thrusters = n,
                                       .counter = (uint8_t)(rnd() % 16u)};
        hf_can_heartbeat_t hb2;
        assert_int_equal(hf_can_pack_heartbeat(&hb, &f), HF_CAN_OK);
        assert_int_equal(f.id, HF_CAN_ID_HEARTBEAT);
        assert_int_equal(hf_can_unpack_heartbeat(&f, &hb2), HF_CAN_OK);
        assert_memory_equal(&hb, &hb2, sizeof hb);
    }
}

/* Raw value of a signal in a frame (bit start, length; Intel order). */
static uint32_t raw_of(const hf_can_frame_t *f, unsigned start, unsigned len)
{
    uint64_t w = 0;
    for (unsigned i = 0; i < 8u; ++i) {
        w |= (uint64_t)f->data[i] << (8u * i);
    }
    return (uint32_t)((w >> start) & ((1ull << len) - 1u));
}

/* Write a raw value into a frame and fix its CRC (a well-formed frame with that content). */
static void set_raw(hf_can_frame_t *f, unsigned start, unsigned len, uint32_t v)
{
    uint64_t w = 0;
    for (unsigned i = 0; i < 8u; ++i) {
        w |= (uint64_t)f->data[i] << (8u * i);
    }
    const uint64_t mask = ((1ull << len) - 1u) << start;
    w = (w & ~mask) | (((uint64_t)v << start) & mask);
    for (unsigned i = 0; i < 8u; ++i) {
        f->data[i] = (uint8_t)(w >> (8u * i));
    }
    f->data[7] = hf_can_frame_crc(f->id, f->data);
}

static void test_can__nan_is_sent_as_raw_all_ones_and_read_back_as_nan(void **state)
{
    (void)state;
    hf_can_thr_cmd_t cmd = {.thruster = 2,
                            .sp_mode = HF_CAN_SP_THRUST,
                            .thrust_N = NAN,
                            .angle_rad = NAN,
                            .enable = true,
                            .ctrl_mode = 1,
                            .counter = 0};
    hf_can_frame_t f;
    hf_can_thr_cmd_t c2;
    assert_int_equal(hf_can_pack_thr_cmd(&cmd, &f), HF_CAN_OK);
    assert_int_equal(raw_of(&f, 0, 24), 0xFFFFFFu);
    assert_int_equal(raw_of(&f, 24, 16), 0xFFFFu);
    assert_int_equal(hf_can_unpack_thr_cmd(&f, &c2), HF_CAN_OK);
    assert_true(isnan(c2.thrust_N) && isnan(c2.angle_rad) && isnan(c2.speed_rps));
    cmd.sp_mode = HF_CAN_SP_SPEED;
    cmd.speed_rps = NAN;
    assert_int_equal(hf_can_pack_thr_cmd(&cmd, &f), HF_CAN_OK);
    assert_int_equal(raw_of(&f, 0, 24), 0xFFFFFFu);

    const hf_can_thr_fb_t fb = {.thruster = 0,
                                .thrust_N = NAN,
                                .speed_rps = NAN,
                                .angle_rad = NAN,
                                .faults = 0,
                                .counter = 1};
    hf_can_thr_fb_t fb2;
    assert_int_equal(hf_can_pack_thr_fb(&fb, &f), HF_CAN_OK);
    assert_int_equal(raw_of(&f, 0, 20), 0xFFFFFu);
    assert_int_equal(raw_of(&f, 20, 14), 0x3FFFu);
    assert_int_equal(raw_of(&f, 34, 12), 0xFFFu);
    assert_int_equal(hf_can_unpack_thr_fb(&f, &fb2), HF_CAN_OK);
    assert_true(isnan(fb2.thrust_N) && isnan(fb2.speed_rps) && isnan(fb2.angle_rad));

    const hf_can_drv_status_t ds = {
        .thruster = 1, .state = 1, .dc_link_V = NAN, .motor_temp_degC = NAN, .counter = 2};
    hf_can_drv_status_t ds2;
    assert_int_equal(hf_can_pack_drv_status(&ds, &f), HF_CAN_OK);
    assert_int_equal(raw_of(&f, 3, 12), 0xFFFu);
    assert_int_equal(raw_of(&f, 15, 8), 0xFFu);
    assert_int_equal(hf_can_unpack_drv_status(&f, &ds2), HF_CAN_OK);
    assert_true(isnan(ds2.dc_link_V) && isnan(ds2.motor_temp_degC));
}

static void test_can__zero_and_range_edges_encode_exactly(void **state)
{
    (void)state;
    hf_can_thr_cmd_t cmd = {.thruster = 0,
                            .sp_mode = HF_CAN_SP_THRUST,
                            .thrust_N = 0.0f,
                            .angle_rad = 0.0f,
                            .ctrl_mode = 0,
                            .counter = 0};
    hf_can_frame_t f;
    assert_int_equal(hf_can_pack_thr_cmd(&cmd, &f), HF_CAN_OK);
    assert_int_equal(raw_of(&f, 0, 24), 0x800000u); /* physical 0 = raw bias */
    assert_int_equal(raw_of(&f, 24, 16), 0x8000u);
    cmd.thrust_N = 2e6f;
    assert_int_equal(hf_can_pack_thr_cmd(&cmd, &f), HF_CAN_OK);
    assert_int_equal(raw_of(&f, 0, 24), 0x800000u + 8000000u);
    cmd.thrust_N = -2e6f;
    assert_int_equal(hf_can_pack_thr_cmd(&cmd, &f), HF_CAN_OK);
    assert_int_equal(raw_of(&f, 0, 24), 0x800000u - 8000000u);
    cmd.thrust_N = -0.125f; /* half a step rounds away from zero */
    assert_int_equal(hf_can_pack_thr_cmd(&cmd, &f), HF_CAN_OK);
    assert_int_equal(raw_of(&f, 0, 24), 0x800000u - 1u);
    cmd.thrust_N = 0.12499f;
    assert_int_equal(hf_can_pack_thr_cmd(&cmd, &f), HF_CAN_OK);
    assert_int_equal(raw_of(&f, 0, 24), 0x800000u);
    cmd.thrust_N = 1500000.0f; /* the tanker's main propeller */
    hf_can_thr_cmd_t out;
    assert_int_equal(hf_can_pack_thr_cmd(&cmd, &f), HF_CAN_OK);
    assert_int_equal(hf_can_unpack_thr_cmd(&f, &out), HF_CAN_OK);
    assert_true(out.thrust_N == 1500000.0f);
    cmd.thrust_N = 750.0f; /* the ROV's rating */
    assert_int_equal(hf_can_pack_thr_cmd(&cmd, &f), HF_CAN_OK);
    assert_int_equal(hf_can_unpack_thr_cmd(&f, &out), HF_CAN_OK);
    assert_true(out.thrust_N == 750.0f);
}

static void test_can__out_of_range_pack_is_refused_and_frame_untouched(void **state)
{
    (void)state;
    hf_can_frame_t f, before;
    memset(&f, 0xA5, sizeof f);
    before = f;
    hf_can_thr_cmd_t cmd = {.thruster = 0,
                            .sp_mode = HF_CAN_SP_THRUST,
                            .thrust_N = 2000000.2f,
                            .angle_rad = 0.0f,
                            .ctrl_mode = 1,
                            .counter = 3};
    const float bad_thrust[] = {2000000.2f, -2000000.2f, INFINITY, -INFINITY, 1e30f};
    for (size_t i = 0; i < sizeof bad_thrust / sizeof bad_thrust[0]; ++i) {
        cmd.thrust_N = bad_thrust[i];
        assert_int_equal(hf_can_pack_thr_cmd(&cmd, &f), HF_CAN_E_RANGE);
        assert_memory_equal(&f, &before, sizeof f);
    }
    cmd.thrust_N = 0.0f;
    cmd.angle_rad = 3.2f;
    assert_int_equal(hf_can_pack_thr_cmd(&cmd, &f), HF_CAN_E_RANGE);
    cmd.angle_rad = 0.0f;
    cmd.sp_mode = HF_CAN_SP_SPEED;
    cmd.speed_rps = 4001.0f / 60.0f;
    assert_int_equal(hf_can_pack_thr_cmd(&cmd, &f), HF_CAN_E_RANGE);
    cmd.speed_rps = 0.0f;
    cmd.sp_mode = 2;
    assert_int_equal(hf_can_pack_thr_cmd(&cmd, &f), HF_CAN_E_RANGE);
    cmd.sp_mode = 0;
    cmd.ctrl_mode = 4;
    assert_int_equal(hf_can_pack_thr_cmd(&cmd, &f), HF_CAN_E_RANGE);
    cmd.ctrl_mode = 0;
    cmd.thruster = 16;
    assert_int_equal(hf_can_pack_thr_cmd(&cmd, &f), HF_CAN_E_ARG);
    cmd.thruster = 0;
    cmd.counter = 16;
    assert_int_equal(hf_can_pack_thr_cmd(&cmd, &f), HF_CAN_E_ARG);
    assert_int_equal(hf_can_pack_thr_cmd(NULL, &f), HF_CAN_E_ARG);
    assert_int_equal(hf_can_pack_thr_cmd(&cmd, NULL), HF_CAN_E_ARG);
    assert_memory_equal(&f, &before, sizeof f);

    hf_can_thr_fb_t fb = {.thruster = 0, .speed_rps = 0, .angle_rad = 0, .faults = 64};
    assert_int_equal(hf_can_pack_thr_fb(&fb, &f), HF_CAN_E_RANGE); /* FEEDBACK_LOST not sent */
    fb.faults = 0;
    fb.thrust_N = -2000003.0f;
    assert_int_equal(hf_can_pack_thr_fb(&fb, &f), HF_CAN_E_RANGE);
    hf_can_drv_status_t ds = {.state = 5, .dc_link_V = 0, .motor_temp_degC = 0};
    assert_int_equal(hf_can_pack_drv_status(&ds, &f), HF_CAN_E_RANGE);
    ds.state = 0;
    ds.motor_temp_degC = -41.0f;
    assert_int_equal(hf_can_pack_drv_status(&ds, &f), HF_CAN_E_RANGE);
    ds.motor_temp_degC = 0.0f;
    ds.drive_faults = 128;
    assert_int_equal(hf_can_pack_drv_status(&ds, &f), HF_CAN_E_RANGE);
    hf_can_heartbeat_t hb = {.enabled_mask = 0x40, .n_thrusters = 6};
    assert_int_equal(hf_can_pack_heartbeat(&hb, &f), HF_CAN_E_RANGE); /* bit 6 of 6 thrusters */
    hb.enabled_mask = 0x3F;
    hb.n_thrusters = 17;
    assert_int_equal(hf_can_pack_heartbeat(&hb, &f), HF_CAN_E_RANGE);
    assert_memory_equal(&f, &before, sizeof f);
}

static void test_can__out_of_range_raw_is_refused_and_output_untouched(void **state)
{
    (void)state;
    const hf_can_thr_cmd_t cmd = {.thruster = 4,
                                  .sp_mode = HF_CAN_SP_THRUST,
                                  .thrust_N = 1.0f,
                                  .angle_rad = 0.0f,
                                  .ctrl_mode = 1,
                                  .counter = 3};
    hf_can_frame_t f0, f;
    assert_int_equal(hf_can_pack_thr_cmd(&cmd, &f0), HF_CAN_OK);
    hf_can_thr_cmd_t out, before;
    memset(&out, 0x5A, sizeof out);
    before = out;
    /* one raw step beyond each end of the valid range, the CRC made right */
    const struct {
        unsigned start, len;
        uint32_t raw;
    } bad[] = {{0, 24, 0x800000u + 8000001u},
               {0, 24, 0x800000u - 8000001u},
               {0, 24, 0xFFFFFEu},
               {24, 16, 0x8000u + 31417u},
               {24, 16, 0x8000u - 31417u},
               {41, 2, 2},
               {41, 2, 3},
               {43, 3, 4}};
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; ++i) {
        f = f0;
        set_raw(&f, bad[i].start, bad[i].len, bad[i].raw);
        assert_int_equal(hf_can_unpack_thr_cmd(&f, &out), HF_CAN_E_RANGE);
        assert_memory_equal(&out, &before, sizeof out);
    }
    /* the largest valid raw values still decode */
    f = f0;
    set_raw(&f, 0, 24, 0x800000u + 8000000u);
    assert_int_equal(hf_can_unpack_thr_cmd(&f, &out), HF_CAN_OK);
    assert_true(out.thrust_N == 2e6f);

    const hf_can_thr_fb_t fb = {.thruster = 1, .thrust_N = 0, .speed_rps = 0, .angle_rad = 0};
    hf_can_thr_fb_t fb2;
    assert_int_equal(hf_can_pack_thr_fb(&fb, &f0), HF_CAN_OK);
    f = f0;
    set_raw(&f, 20, 14, 8192u + 8001u);
    assert_int_equal(hf_can_unpack_thr_fb(&f, &fb2), HF_CAN_E_RANGE);
    f = f0;
    set_raw(&f, 34, 12, 2048u - 1965u);
    assert_int_equal(hf_can_unpack_thr_fb(&f, &fb2), HF_CAN_E_RANGE);

    const hf_can_drv_status_t ds = {
        .thruster = 1, .state = 2, .dc_link_V = 700.0f, .motor_temp_degC = 60.0f};
    hf_can_drv_status_t ds2;
    assert_int_equal(hf_can_pack_drv_status(&ds, &f0), HF_CAN_OK);
    f = f0;
    set_raw(&f, 0, 3, 6);
    assert_int_equal(hf_can_unpack_drv_status(&f, &ds2), HF_CAN_E_RANGE);
    f = f0;
    set_raw(&f, 15, 8, 241);
    assert_int_equal(hf_can_unpack_drv_status(&f, &ds2), HF_CAN_E_RANGE);

    const hf_can_heartbeat_t hb = {.enabled_mask = 0x3F, .n_thrusters = 6};
    hf_can_heartbeat_t hb2;
    assert_int_equal(hf_can_pack_heartbeat(&hb, &f0), HF_CAN_OK);
    f = f0;
    set_raw(&f, 37, 5, 5); /* n_thrusters 5 with bit 5 set */
    assert_int_equal(hf_can_unpack_heartbeat(&f, &hb2), HF_CAN_E_RANGE);
    f = f0;
    set_raw(&f, 35, 2, 3);
    assert_int_equal(hf_can_unpack_heartbeat(&f, &hb2), HF_CAN_E_RANGE);
}

static void test_can__wrong_length_identifier_or_crc_is_refused(void **state)
{
    (void)state;
    const hf_can_thr_fb_t fb = {.thruster = 3,
                                .thrust_N = 1e5f,
                                .speed_rps = 1.0f,
                                .angle_rad = 0.5f,
                                .faults = 8,
                                .counter = 9};
    hf_can_frame_t f0, f;
    hf_can_thr_fb_t out;
    assert_int_equal(hf_can_pack_thr_fb(&fb, &f0), HF_CAN_OK);
    f = f0;
    f.len = 7;
    assert_int_equal(hf_can_unpack_thr_fb(&f, &out), HF_CAN_E_DLC);
    f = f0;
    f.id = HF_CAN_ID_THR_CMD + 3; /* a feedback payload under a command identifier */
    hf_can_thr_cmd_t c;
    assert_int_equal(hf_can_unpack_thr_cmd(&f, &c), HF_CAN_E_CRC);
    assert_int_equal(hf_can_unpack_thr_fb(&f, &out), HF_CAN_E_ID);
    f = f0;
    f.id = HF_CAN_ID_THR_FB + 4; /* same payload, another thruster: the data ID catches it */
    assert_int_equal(hf_can_unpack_thr_fb(&f, &out), HF_CAN_E_CRC);
    /* SocketCAN can_id with the extended (bit 31), remote (30) or error (29) flag */
    const uint32_t flags[] = {0x80000000u, 0x40000000u, 0x20000000u};
    for (size_t k = 0; k < 3; ++k) {
        f = f0;
        f.id = flags[k] | f0.id;
        assert_int_equal(hf_can_unpack_thr_fb(&f, &out), HF_CAN_E_ID);
    }
    assert_int_equal(hf_can_unpack_thr_fb(NULL, &out), HF_CAN_E_ARG);
    assert_int_equal(hf_can_unpack_thr_fb(&f0, NULL), HF_CAN_E_ARG);
    assert_int_equal(hf_can_unpack_thr_fb(&f0, &out), HF_CAN_OK);
}

static void test_can__every_single_and_double_bit_error_is_detected(void **state)
{
    (void)state;
    /* 0x11D is primitive (period 255 > 72 bits of data ID + payload): every 1- and 2-bit error
     * in the 64 transmitted payload bits must fail the CRC. */
    const hf_can_thr_cmd_t cmd = {.thruster = 5,
                                  .sp_mode = HF_CAN_SP_SPEED,
                                  .speed_rps = 1.3f,
                                  .angle_rad = -0.3f,
                                  .enable = true,
                                  .ctrl_mode = 2,
                                  .counter = 11};
    hf_can_frame_t f0, f;
    hf_can_thr_cmd_t out;
    assert_int_equal(hf_can_pack_thr_cmd(&cmd, &f0), HF_CAN_OK);
    unsigned n = 0;
    for (unsigned a = 0; a < 64u; ++a) {
        for (unsigned b = a; b < 64u; ++b) {
            f = f0;
            f.data[a / 8u] ^= (uint8_t)(1u << (a % 8u));
            if (b != a) {
                f.data[b / 8u] ^= (uint8_t)(1u << (b % 8u));
            }
            assert_int_equal(hf_can_unpack_thr_cmd(&f, &out), HF_CAN_E_CRC);
            ++n;
        }
    }
    assert_int_equal(n, 64u + 64u * 63u / 2u);
}

static void test_can__tx_counter_wraps_mod_16(void **state)
{
    (void)state;
    uint8_t c = 0;
    for (int i = 1; i <= 40; ++i) {
        c = hf_can_counter_next(c);
        assert_int_equal(c, i % 16);
    }
}

static void test_can_seq__consecutive_and_wrap_are_accepted(void **state)
{
    (void)state;
    hf_can_seq_t s;
    const hf_can_seq_config_t cfg = {.max_lost = 0, .max_repeat = 0};
    assert_int_equal(hf_can_seq_init(&s, &cfg), HF_CAN_OK);
    assert_int_equal(hf_can_seq_check(&s, 13), HF_CAN_OK); /* first frame: any value */
    for (int i = 14; i < 14 + 40; ++i) {
        assert_int_equal(hf_can_seq_check(&s, (uint8_t)(i % 16)), HF_CAN_OK);
    }
    assert_int_equal(s.n_ok, 41u);
    assert_int_equal(s.n_lost, 0u);
    assert_int_equal(hf_can_seq_check(&s, 16), HF_CAN_E_ARG);
}

static void test_can_seq__lost_frames_within_tolerance_are_accepted_and_counted(void **state)
{
    (void)state;
    hf_can_seq_t s;
    const hf_can_seq_config_t cfg = {.max_lost = 2, .max_repeat = 0};
    assert_int_equal(hf_can_seq_init(&s, &cfg), HF_CAN_OK);
    assert_int_equal(hf_can_seq_check(&s, 14), HF_CAN_OK);
    assert_int_equal(hf_can_seq_check(&s, 1), HF_CAN_OK); /* 15, 0 lost (wraps) */
    assert_int_equal(s.n_lost, 2u);
    assert_int_equal(hf_can_seq_check(&s, 5), HF_CAN_E_SEQUENCE); /* 3 lost: too many */
    assert_int_equal(s.n_rejected, 1u);
    assert_int_equal(hf_can_seq_check(&s, 6), HF_CAN_OK);         /* restarted from 5 */
    assert_int_equal(hf_can_seq_check(&s, 5), HF_CAN_E_SEQUENCE); /* one back = step 15 */
}

static void test_can_seq__repeats_within_tolerance_then_refused(void **state)
{
    (void)state;
    hf_can_seq_t s;
    const hf_can_seq_config_t cfg = {.max_lost = 0, .max_repeat = 2};
    assert_int_equal(hf_can_seq_init(&s, &cfg), HF_CAN_OK);
    assert_int_equal(hf_can_seq_check(&s, 3), HF_CAN_OK);
    assert_int_equal(hf_can_seq_check(&s, 3), HF_CAN_OK);
    assert_int_equal(hf_can_seq_check(&s, 3), HF_CAN_OK);
    assert_int_equal(hf_can_seq_check(&s, 3), HF_CAN_E_REPEAT); /* a stuck sender */
    assert_int_equal(hf_can_seq_check(&s, 3), HF_CAN_E_REPEAT);
    assert_int_equal(s.n_repeat, 4u);
    assert_int_equal(hf_can_seq_check(&s, 4), HF_CAN_OK);
    assert_int_equal(hf_can_seq_check(&s, 4), HF_CAN_OK); /* the repeat budget starts again */
    assert_int_equal(hf_can_seq_check(&s, 6), HF_CAN_E_SEQUENCE); /* max_lost 0 */

    const hf_can_seq_config_t strict = {.max_lost = 0, .max_repeat = 0};
    assert_int_equal(hf_can_seq_init(&s, &strict), HF_CAN_OK);
    assert_int_equal(hf_can_seq_check(&s, 9), HF_CAN_OK);
    assert_int_equal(hf_can_seq_check(&s, 9), HF_CAN_E_REPEAT);
    hf_can_seq_reset(&s); /* e.g. after a receive timeout */
    assert_int_equal(hf_can_seq_check(&s, 2), HF_CAN_OK);
    const hf_can_seq_config_t bad = {.max_lost = 15, .max_repeat = 0};
    assert_int_equal(hf_can_seq_init(&s, &bad), HF_CAN_E_ARG);
    assert_int_equal(s.cfg.max_lost, 0u); /* untouched */
}

static void test_can_seq__random_loss_pattern_matches_a_model(void **state)
{
    (void)state;
    /* A sender's counter sequence with random drops and duplicates: the checker's verdicts equal
     * the ones computed directly from the known number of dropped frames. */
    hf_can_seq_t s;
    const hf_can_seq_config_t cfg = {.max_lost = 3, .max_repeat = 1};
    assert_int_equal(hf_can_seq_init(&s, &cfg), HF_CAN_OK);
    uint8_t tx = 0;
    assert_int_equal(hf_can_seq_check(&s, tx), HF_CAN_OK);
    unsigned expect_lost = 0, expect_rej = 0, dups = 0;
    for (int k = 0; k < 5000; ++k) {
        const uint32_t r = rnd() % 10u;
        if (r == 0u) { /* a duplicate: the first of a value accepted (max_repeat 1), more not */
            const hf_can_status_t st = hf_can_seq_check(&s, tx);
            assert_int_equal(st, ++dups <= 1u ? HF_CAN_OK : HF_CAN_E_REPEAT);
            expect_rej += dups > 1u ? 1u : 0u;
            continue;
        }
        dups = 0;
        const unsigned drop = r < 8u ? 0u : (unsigned)(rnd() % 7u);
        for (unsigned d = 0; d <= drop; ++d) {
            tx = hf_can_counter_next(tx);
        }
        const hf_can_status_t st = hf_can_seq_check(&s, tx);
        if (drop <= 3u) {
            assert_int_equal(st, HF_CAN_OK);
            expect_lost += drop;
        } else {
            assert_int_equal(st, HF_CAN_E_SEQUENCE);
            ++expect_rej;
        }
    }
    assert_int_equal(s.n_lost, expect_lost);
    assert_int_equal(s.n_rejected, expect_rej);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_crc8__check_value_of_123456789_is_0x4b),
        cmocka_unit_test(test_crc8__autosar_sae_j1850_vectors),
        cmocka_unit_test(test_crc8__residue_of_a_codeword_is_constant),
        cmocka_unit_test(test_can__docs_worked_example_frame),
        cmocka_unit_test(test_can__frame_kind_and_thruster_index_from_identifier),
        cmocka_unit_test(test_can__thr_cmd_round_trip_within_half_a_step),
        cmocka_unit_test(test_can__thr_fb_round_trip_within_half_a_step),
        cmocka_unit_test(test_can__drv_status_and_heartbeat_round_trip),
        cmocka_unit_test(test_can__nan_is_sent_as_raw_all_ones_and_read_back_as_nan),
        cmocka_unit_test(test_can__zero_and_range_edges_encode_exactly),
        cmocka_unit_test(test_can__out_of_range_pack_is_refused_and_frame_untouched),
        cmocka_unit_test(test_can__out_of_range_raw_is_refused_and_output_untouched),
        cmocka_unit_test(test_can__wrong_length_identifier_or_crc_is_refused),
        cmocka_unit_test(test_can__every_single_and_double_bit_error_is_detected),
        cmocka_unit_test(test_can__tx_counter_wraps_mod_16),
        cmocka_unit_test(test_can_seq__consecutive_and_wrap_are_accepted),
        cmocka_unit_test(test_can_seq__lost_frames_within_tolerance_are_accepted_and_counted),
        cmocka_unit_test(test_can_seq__repeats_within_tolerance_then_refused),
        cmocka_unit_test(test_can_seq__random_loss_pattern_matches_a_model),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
