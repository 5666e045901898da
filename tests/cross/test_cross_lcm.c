// The LCM types on the vehicle computer (aarch64 under qemu-user in the aarch64 build): the
// cross-compiled C types encode a measurement_t to exactly the bytes the build machine's Python
// types produce, decode those bytes to the exact fields, and a message published over memq://
// (one process, no network) reaches its subscriber unchanged. References: gen_cross_ref.py.
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <string.h>
#include <cmocka.h>

#include <lcm/lcm.h>

#include "cross_meas_ref.h" /* generated at build time by gen_cross_ref.py */
#include "hf_lcm_channels.h"
#include "holdfast_measurement_t.h"

static uint64_t bits_of(double x)
{
    uint64_t b;
    memcpy(&b, &x, sizeof b);
    return b;
}

static double double_of(uint64_t b)
{
    double x;
    memcpy(&x, &b, sizeof x);
    return x;
}

static holdfast_measurement_t from_ref(const cross_meas_ref_t *r)
{
    holdfast_measurement_t m;
    memset(&m, 0, sizeof m);
    m.timestamp_us = r->timestamp_us;
    m.sim_time_us = r->sim_time_us;
    m.seq = r->seq;
    m.pos_ned_m[0] = double_of(r->double_bits[0]);
    m.pos_ned_m[1] = double_of(r->double_bits[1]);
    m.heading_rad = double_of(r->double_bits[2]);
    m.vel_body_m_s[0] = double_of(r->double_bits[3]);
    m.vel_body_m_s[1] = double_of(r->double_bits[4]);
    m.yaw_rate_rad_s = double_of(r->double_bits[5]);
    m.depth_m = double_of(r->double_bits[6]);
    m.wind_speed_m_s = double_of(r->double_bits[7]);
    m.wind_from_body_rad = double_of(r->double_bits[8]);
    m.valid = r->valid;
    m.fresh = r->fresh;
    return m;
}

/// Every field equal to the reference, doubles bit for bit (NaN payload and -0.0 included).
static void assert_fields_equal(const holdfast_measurement_t *m, const cross_meas_ref_t *r)
{
    assert_int_equal(m->timestamp_us, r->timestamp_us);
    assert_int_equal(m->sim_time_us, r->sim_time_us);
    assert_int_equal(m->seq, r->seq);
    const double d[9] = {m->pos_ned_m[0],    m->pos_ned_m[1],    m->heading_rad,
                         m->vel_body_m_s[0], m->vel_body_m_s[1], m->yaw_rate_rad_s,
                         m->depth_m,         m->wind_speed_m_s,  m->wind_from_body_rad};
    for (size_t i = 0; i < 9; ++i) {
        assert_int_equal(bits_of(d[i]), r->double_bits[i]);
    }
    assert_int_equal(m->valid, r->valid);
    assert_int_equal(m->fresh, r->fresh);
}

static void test_cross_lcm__c_encoding_equals_host_python_bytes(void **state)
{
    (void)state;
    for (size_t k = 0; k < CROSS_MEAS_REF_COUNT; ++k) {
        const cross_meas_ref_t *r = &cross_meas_ref[k];
        holdfast_measurement_t m = from_ref(r);
        assert_int_equal(holdfast_measurement_t_encoded_size(&m), (int)r->size);
        uint8_t buf[sizeof r->bytes + 8];
        memset(buf, 0xA5, sizeof buf);
        assert_int_equal(holdfast_measurement_t_encode(buf, 0, (int)sizeof buf, &m), (int)r->size);
        assert_memory_equal(buf, r->bytes, r->size);
        assert_int_equal(buf[r->size], 0xA5); /* nothing written past the message */
    }
}

static void test_cross_lcm__decoding_host_bytes_gives_exact_fields(void **state)
{
    (void)state;
    for (size_t k = 0; k < CROSS_MEAS_REF_COUNT; ++k) {
        const cross_meas_ref_t *r = &cross_meas_ref[k];
        holdfast_measurement_t m;
        memset(&m, 0x5A, sizeof m);
        assert_int_equal(holdfast_measurement_t_decode(r->bytes, 0, (int)r->size, &m),
                         (int)r->size);
        assert_fields_equal(&m, r);
    }
}

static void test_cross_lcm__truncated_or_foreign_host_bytes_are_refused(void **state)
{
    (void)state;
    const cross_meas_ref_t *r = &cross_meas_ref[0];
    holdfast_measurement_t m;
    assert_true(holdfast_measurement_t_decode(r->bytes, 0, (int)r->size - 1, &m) < 0);
    uint8_t buf[sizeof r->bytes];
    memcpy(buf, r->bytes, r->size);
    buf[7] ^= 0x01; /* last byte of the big-endian type fingerprint */
    assert_true(holdfast_measurement_t_decode(buf, 0, (int)r->size, &m) < 0);
}

typedef struct {
    int n_raw;
    int n_typed;
    int raw_ok[CROSS_MEAS_REF_COUNT];
    holdfast_measurement_t typed[CROSS_MEAS_REF_COUNT];
} rx_t;

static void on_raw(const lcm_recv_buf_t *rbuf, const char *channel, void *user)
{
    rx_t *rx = (rx_t *)user;
    (void)channel;
    if (rx->n_raw < CROSS_MEAS_REF_COUNT) {
        const cross_meas_ref_t *r = &cross_meas_ref[rx->n_raw];
        rx->raw_ok[rx->n_raw] =
            rbuf->data_size == r->size && memcmp(rbuf->data, r->bytes, r->size) == 0;
    }
    rx->n_raw++;
}

static void on_meas(const lcm_recv_buf_t *rbuf, const char *channel,
                    const holdfast_measurement_t *msg, void *user)
{
    rx_t *rx = (rx_t *)user;
    (void)rbuf;
    (void)channel;
    if (rx->n_typed < CROSS_MEAS_REF_COUNT) {
        rx->typed[rx->n_typed] = *msg;
    }
    rx->n_typed++;
}

static void test_cross_lcm__memq_publish_is_received_unchanged(void **state)
{
    (void)state;
    lcm_t *lcm = lcm_create("memq://");
    assert_non_null(lcm);
    rx_t rx;
    memset(&rx, 0, sizeof rx);
    assert_non_null(lcm_subscribe(lcm, HF_LCM_CHAN_MEAS, on_raw, &rx));
    assert_non_null(holdfast_measurement_t_subscribe(lcm, HF_LCM_CHAN_MEAS, on_meas, &rx));

    /* A message on another channel whose name starts the same must not arrive (LCM matches the
     * whole channel name). */
    holdfast_measurement_t other = from_ref(&cross_meas_ref[0]);
    assert_int_equal(holdfast_measurement_t_publish(lcm, HF_LCM_CHAN_MEAS "_OTHER", &other), 0);
    for (size_t k = 0; k < CROSS_MEAS_REF_COUNT; ++k) {
        holdfast_measurement_t m = from_ref(&cross_meas_ref[k]);
        assert_int_equal(holdfast_measurement_t_publish(lcm, HF_LCM_CHAN_MEAS, &m), 0);
    }
    /* memq delivers from its queue in lcm_handle (it queues only what has a subscriber); the
     * timeout only bounds a broken queue. */
    int handled = 0;
    for (int i = 0; i < CROSS_MEAS_REF_COUNT; ++i) {
        if (lcm_handle_timeout(lcm, 1000) > 0) {
            handled++;
        }
    }
    assert_int_equal(handled, CROSS_MEAS_REF_COUNT);
    assert_int_equal(lcm_handle_timeout(lcm, 0), 0); /* nothing else queued: not the _OTHER one */
    assert_int_equal(rx.n_raw, CROSS_MEAS_REF_COUNT);
    assert_int_equal(rx.n_typed, CROSS_MEAS_REF_COUNT);
    for (size_t k = 0; k < CROSS_MEAS_REF_COUNT; ++k) {
        assert_true(rx.raw_ok[k]); /* in order, bytes equal to the host's encoding */
        assert_fields_equal(&rx.typed[k], &cross_meas_ref[k]);
    }
    lcm_destroy(lcm);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_cross_lcm__c_encoding_equals_host_python_bytes),
        cmocka_unit_test(test_cross_lcm__decoding_host_bytes_gives_exact_fields),
        cmocka_unit_test(test_cross_lcm__truncated_or_foreign_host_bytes_are_refused),
        cmocka_unit_test(test_cross_lcm__memq_publish_is_received_unchanged),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
