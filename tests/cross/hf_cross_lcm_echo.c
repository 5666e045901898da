// hf_cross_lcm_echo: the vehicle-computer side of test_cross_udpm.py. Subscribes to HF_MEAS on
// URL, prints every new measurement_t it receives (one line, doubles as IEEE-754 bit patterns)
// and publishes it again, re-encoded, on HF_CROSS_ECHO, until it has seen COUNT distinct seq
// values 0 .. COUNT-1. Prints "ready" once subscribed.
//   usage: hf_cross_lcm_echo URL COUNT         exit 0: all seen; 1: gave up; 2: bad arguments
#include <inttypes.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <lcm/lcm.h>

#include "hf_lcm_channels.h"
#include "holdfast_measurement_t.h"

#define ECHO_CHANNEL "HF_CROSS_ECHO"
#define MAX_COUNT    64
/* lcm_handle_timeout polls of 200 ms before giving up: a bound for a broken network setup
 * only, nothing is measured against it. */
#define MAX_POLLS 300

typedef struct {
    lcm_t *lcm;
    int count;
    uint64_t seen; /* bit k: seq k received */
    int bad;
} echo_t;

static uint64_t bits_of(double x)
{
    uint64_t b;
    memcpy(&b, &x, sizeof b);
    return b;
}

static void on_meas(const lcm_recv_buf_t *rbuf, const char *channel,
                    const holdfast_measurement_t *m, void *user)
{
    echo_t *e = (echo_t *)user;
    (void)rbuf;
    (void)channel;
    if (m->seq < 0 || m->seq >= e->count) {
        printf("unexpected seq %" PRId64 "\n", m->seq);
        e->bad++;
        return;
    }
    const uint64_t bit = UINT64_C(1) << m->seq;
    if (e->seen & bit) {
        return; /* the host repeats its messages until every one got through */
    }
    e->seen |= bit;
    printf("meas seq=%" PRId64 " t=%" PRId64 " sim=%" PRId64 " d=%016" PRIx64 ",%016" PRIx64
           ",%016" PRIx64 ",%016" PRIx64 ",%016" PRIx64 ",%016" PRIx64 ",%016" PRIx64 ",%016" PRIx64
           ",%016" PRIx64 " valid=%" PRId32 " fresh=%" PRId32 "\n",
           m->seq, m->timestamp_us, m->sim_time_us, bits_of(m->pos_ned_m[0]),
           bits_of(m->pos_ned_m[1]), bits_of(m->heading_rad), bits_of(m->vel_body_m_s[0]),
           bits_of(m->vel_body_m_s[1]), bits_of(m->yaw_rate_rad_s), bits_of(m->depth_m),
           bits_of(m->wind_speed_m_s), bits_of(m->wind_from_body_rad), m->valid, m->fresh);
    fflush(stdout);
    if (holdfast_measurement_t_publish(e->lcm, ECHO_CHANNEL, m) != 0) {
        printf("publish on %s failed\n", ECHO_CHANNEL);
        e->bad++;
    }
}

int main(int argc, char **argv)
{
    char *end = NULL;
    const long count = argc == 3 ? strtol(argv[2], &end, 10) : 0;
    if (argc != 3 || *end != '\0' || count < 1 || count > MAX_COUNT) {
        fprintf(stderr, "usage: hf_cross_lcm_echo URL COUNT   (COUNT 1..%d)\n", MAX_COUNT);
        return 2;
    }
    echo_t e;
    memset(&e, 0, sizeof e);
    e.count = (int)count;
    e.lcm = lcm_create(argv[1]);
    if (!e.lcm) {
        fprintf(stderr, "hf_cross_lcm_echo: cannot open LCM URL '%s'\n", argv[1]);
        return 1;
    }
    if (!holdfast_measurement_t_subscribe(e.lcm, HF_LCM_CHAN_MEAS, on_meas, &e)) {
        fprintf(stderr, "hf_cross_lcm_echo: cannot subscribe to %s\n", HF_LCM_CHAN_MEAS);
        lcm_destroy(e.lcm);
        return 1;
    }
    printf("ready\n");
    fflush(stdout);
    const uint64_t all = count == 64 ? UINT64_MAX : (UINT64_C(1) << count) - 1u;
    for (int i = 0; i < MAX_POLLS && e.seen != all && !e.bad; ++i) {
        if (lcm_handle_timeout(e.lcm, 200) < 0) {
            fprintf(stderr, "hf_cross_lcm_echo: lcm_handle failed\n");
            break;
        }
    }
    const int ok = e.seen == all && !e.bad;
    if (!ok) {
        fprintf(stderr, "hf_cross_lcm_echo: gave up, seen mask 0x%" PRIx64 " of 0x%" PRIx64 "\n",
                e.seen, all);
    }
    lcm_destroy(e.lcm);
    return ok ? 0 : 1;
}
