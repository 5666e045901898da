/// @file hf_can_link.c
/// The controller's thruster bus (hf_can_link.h).
#include "hf_can_link.h"

#include <errno.h>
#include <math.h>
#include <string.h>

static void inc(uint32_t *c)
{
    if (*c != UINT32_MAX) {
        ++*c;
    }
}

hf_can_link_config_t hf_can_link_default_config(const char *ifname, uint32_t n_thrusters)
{
    hf_can_link_config_t c;
    memset(&c, 0, sizeof c);
    c.ifname = ifname;
    c.n_thrusters = n_thrusters;
    c.timeout_us = HF_CAN_LINK_TIMEOUT_US_DEFAULT;
    c.retry_us = HF_CAN_LINK_RETRY_US_DEFAULT;
    c.heartbeat_us = HF_CAN_LINK_HEARTBEAT_US_DEFAULT;
    c.max_rx_per_poll = HF_CAN_LINK_MAX_RX_DEFAULT;
    c.fb_seq.max_lost = 3u;
    c.fb_seq.max_repeat = 0u;
    c.latency = false;
    return c;
}

static void restart_drives(hf_can_link_t *link, int64_t now_us)
{
    link->start_us = now_us;
    link->started = true;
    link->delivered = false;
    for (uint32_t i = 0; i < HF_CAN_MAX_THRUSTERS; ++i) {
        hf_can_link_drive_t *d = &link->drive[i];
        d->have_fb = false;
        d->have_status = false;
        d->last_fb_us = now_us;
        hf_can_seq_reset(&d->seq_fb);
        hf_can_seq_reset(&d->seq_status);
    }
}

/// Track the tick clock: the first call starts it, a step back restarts every drive.
static void clock_at(hf_can_link_t *link, int64_t now_us)
{
    if (!link->started || now_us < link->last_now_us) {
        restart_drives(link, now_us);
    }
    link->last_now_us = now_us;
}

hf_can_sock_status_t hf_can_link_open(hf_can_link_t *link, const hf_can_link_config_t *cfg,
                                      const hf_can_ops_t *ops)
{
    if (link == NULL || cfg == NULL) {
        return HF_CAN_SOCK_EARG;
    }
    memset(link, 0, sizeof *link);
    link->tx.fd = -1;
    link->rx.fd = -1;
    if (cfg->n_thrusters == 0u || cfg->n_thrusters > HF_CAN_MAX_THRUSTERS || cfg->timeout_us <= 0 ||
        cfg->retry_us < 0 || cfg->heartbeat_us < 0 || cfg->max_rx_per_poll == 0u) {
        return HF_CAN_SOCK_EARG;
    }
    for (uint32_t i = 0; i < HF_CAN_MAX_THRUSTERS; ++i) {
        if (hf_can_seq_init(&link->drive[i].seq_fb, &cfg->fb_seq) != HF_CAN_OK ||
            hf_can_seq_init(&link->drive[i].seq_status, &cfg->fb_seq) != HF_CAN_OK) {
            return HF_CAN_SOCK_EARG;
        }
    }
    link->cfg = *cfg;
    hf_rt_hist_reset(&link->latency);

    uint32_t ids[3u * HF_CAN_MAX_THRUSTERS];
    uint32_t n = 0;
    for (uint32_t i = 0; i < cfg->n_thrusters; ++i) {
        ids[n++] = HF_CAN_ID_THR_FB + i;
        ids[n++] = HF_CAN_ID_DRV_STATUS + i;
        if (cfg->latency) {
            ids[n++] = HF_CAN_ID_THR_CMD + i;
        }
    }
    hf_can_socket_config_t sc;
    memset(&sc, 0, sizeof sc);
    sc.ifname = cfg->ifname;
    sc.retry_us = cfg->retry_us;
    sc.fd = cfg->fd;
    sc.brs = cfg->fd && cfg->brs;
    sc.rx = false;
    hf_can_sock_status_t st = hf_can_socket_open(&link->tx, &sc, ops);
    if (st != HF_CAN_SOCK_OK) {
        return st;
    }
    sc.rx = true;
    sc.ids = ids;
    sc.n_ids = n;
    sc.timestamps = cfg->latency;
    st = hf_can_socket_open(&link->rx, &sc, ops);
    if (st != HF_CAN_SOCK_OK) {
        hf_can_socket_close(&link->tx);
        return st;
    }
    return HF_CAN_SOCK_OK;
}

void hf_can_link_close(hf_can_link_t *link)
{
    if (link == NULL) {
        return;
    }
    hf_can_socket_close(&link->tx);
    hf_can_socket_close(&link->rx);
}

static void count_refusal(hf_can_link_t *link, hf_can_status_t st)
{
    if (st == HF_CAN_E_CRC) {
        inc(&link->count.rx_bad_crc);
    } else if (st == HF_CAN_E_REPEAT || st == HF_CAN_E_SEQUENCE) {
        inc(&link->count.rx_bad_counter);
    } else {
        inc(&link->count.rx_bad_frame);
    }
}

/// The Counter check of a drive's frame. After a silence beyond the timeout (the drive timed
/// out: no ThrFb accepted for more than timeout_us, or reported so at the last delivery) the
/// frame re-synchronises the sequence, as AUTOSAR E2E does after a timeout: any counter is
/// accepted as the new reference (its CRC has been checked already), except the counter of the
/// last accepted frame of that identifier (have_last, last), which is checked as usual (a node
/// replaying the drive's last frame stays refused).
static hf_can_status_t check_counter(hf_can_link_t *link, const hf_can_link_drive_t *d,
                                     hf_can_seq_t *seq, uint8_t counter, bool have_last,
                                     uint8_t last, int64_t now_us)
{
    /* timed_out: reported silent at the last delivery (so a DrvStatus read in the same poll
       as the drive's first ThrFb back resynchronises too) */
    const bool silent =
        d->timed_out || (d->have_fb && now_us - d->last_fb_us > link->cfg.timeout_us);
    if (silent && seq->synced && !(have_last && counter == last)) {
        hf_can_seq_reset(seq);
        inc(&link->count.rx_resync);
    }
    return hf_can_seq_check(seq, counter);
}

void hf_can_link_rx_frame(hf_can_link_t *link, const hf_can_frame_t *frame, int64_t rx_time_ns,
                          int64_t now_us)
{
    if (link == NULL || frame == NULL) {
        return;
    }
    clock_at(link, now_us);
    uint8_t i = 0;
    const hf_can_kind_t kind = hf_can_frame_kind(frame->id, &i);
    if (kind == HF_CAN_KIND_THR_CMD && link->cfg.latency) {
        /* our own command, looped back by the kernel after transmission */
        inc(&link->count.rx_own);
        if (rx_time_ns >= 0 && link->tick_wall_us > 0) {
            const int64_t lat = rx_time_ns / 1000 - link->tick_wall_us;
            hf_rt_hist_add(&link->latency, lat > 0 ? lat : 0);
        }
        return;
    }
    if ((kind != HF_CAN_KIND_THR_FB && kind != HF_CAN_KIND_DRV_STATUS) ||
        i >= link->cfg.n_thrusters) {
        inc(&link->count.rx_other);
        return;
    }
    hf_can_link_drive_t *d = &link->drive[i];
    if (kind == HF_CAN_KIND_THR_FB) {
        hf_can_thr_fb_t fb;
        hf_can_status_t st = hf_can_unpack_thr_fb(frame, &fb);
        if (st == HF_CAN_OK) {
            st = check_counter(link, d, &d->seq_fb, fb.counter, d->have_fb, d->fb.counter, now_us);
        }
        if (st != HF_CAN_OK) {
            count_refusal(link, st);
            return;
        }
        d->fb = fb;
        d->have_fb = true;
        d->last_fb_us = now_us;
        link->fresh = true;
        inc(&link->count.rx_fb);
    } else {
        hf_can_drv_status_t s;
        hf_can_status_t st = hf_can_unpack_drv_status(frame, &s);
        if (st == HF_CAN_OK) {
            st = check_counter(link, d, &d->seq_status, s.counter, d->have_status,
                               d->status.counter, now_us);
        }
        if (st != HF_CAN_OK) {
            count_refusal(link, st);
            return;
        }
        d->status = s;
        d->have_status = true;
        link->fresh = true;
        inc(&link->count.rx_status);
    }
}

uint32_t hf_can_link_poll(hf_can_link_t *link, int64_t now_us)
{
    if (link == NULL) {
        return 0;
    }
    clock_at(link, now_us);
    (void)hf_can_socket_maintain(&link->tx, now_us);
    (void)hf_can_socket_maintain(&link->rx, now_us);
    uint32_t handled = 0;
    for (uint32_t k = 0; k < link->cfg.max_rx_per_poll; ++k) {
        hf_can_frame_t f;
        int64_t t_ns = -1;
        const hf_can_sock_status_t st = hf_can_socket_recv(&link->rx, &f, &t_ns);
        if (st == HF_CAN_SOCK_OK) {
            hf_can_link_rx_frame(link, &f, t_ns, now_us);
            ++handled;
        } else if (st == HF_CAN_SOCK_ERRFRAME || st == HF_CAN_SOCK_SHORT) {
            continue; /* counted by the socket */
        } else {
            break; /* empty, down, error */
        }
    }
    return handled;
}

static double finite_or_zero(float v, int32_t *faults)
{
    if (isnan(v)) {
        *faults |= HOLDFAST_THRUSTER_FEEDBACK_T_FAULT_FEEDBACK_LOST;
        return 0.0;
    }
    return (double)v;
}

const holdfast_thruster_feedback_t *hf_can_link_feedback(hf_can_link_t *link, int64_t now_us,
                                                         int64_t wall_us)
{
    clock_at(link, now_us);
    holdfast_thruster_feedback_t *m = &link->fb_msg;
    memset(m, 0, sizeof *m);
    m->timestamp_us = wall_us;
    m->sim_time_us = now_us;
    m->n_thrusters = (int32_t)link->cfg.n_thrusters;
    const int32_t dead =
        HOLDFAST_THRUSTER_FEEDBACK_T_FAULT_FAILED | HOLDFAST_THRUSTER_FEEDBACK_T_FAULT_POWER_LOST;
    for (uint32_t i = 0; i < link->cfg.n_thrusters; ++i) {
        hf_can_link_drive_t *d = &link->drive[i];
        int32_t faults = 0;
        const bool silent = now_us - d->last_fb_us > link->cfg.timeout_us;
        if (d->have_fb) {
            faults = d->fb.faults;
            m->rpm[i] = 60.0 * finite_or_zero(d->fb.speed_rps, &faults);
            m->angle_rad[i] = finite_or_zero(d->fb.angle_rad, &faults);
            m->thrust_N[i] = finite_or_zero(d->fb.thrust_N, &faults);
        } else {
            faults = HOLDFAST_THRUSTER_FEEDBACK_T_FAULT_FEEDBACK_LOST; /* nothing heard yet */
        }
        if (d->have_status) {
            faults |= d->status.faults;
            if (d->status.state == HF_CAN_DRV_TRIPPED || d->status.state == HF_CAN_DRV_LOCAL) {
                faults |= HOLDFAST_THRUSTER_FEEDBACK_T_FAULT_FAILED;
            }
        }
        const bool faulted = (faults & dead) != 0;
        if (silent) {
            faults |= HOLDFAST_THRUSTER_FEEDBACK_T_FAULT_FEEDBACK_LOST |
                      HOLDFAST_THRUSTER_FEEDBACK_T_FAULT_FAILED;
            if (!d->timed_out) {
                /* the counter sequence is kept: a sender replaying its last frame stays
                   refused (a repeat); the first frame of a drive back with another counter
                   re-synchronises it (check_counter) */
                inc(&link->count.drive_timeouts);
            }
        } else if (faulted && !d->faulted) {
            inc(&link->count.drive_faults);
        }
        if (d->timed_out != silent || d->faulted != (faulted && !silent)) {
            link->fresh = true; /* a readiness change is news */
        }
        d->timed_out = silent;
        d->faulted = faulted && !silent;
        m->fault_flags[i] = faults;
    }
    return m;
}

int hf_can_link_deliver(hf_can_link_t *link, int64_t now_us, int64_t wall_us, hf_bridge_rx_fn rx,
                        void *user)
{
    if (link == NULL || rx == NULL) {
        return -EINVAL;
    }
    const holdfast_thruster_feedback_t *m = hf_can_link_feedback(link, now_us, wall_us);
    if (!link->fresh && link->delivered) {
        return 0; /* nothing new: the app ages its feedback as with no HF_THR_FB */
    }
    link->fresh = false;
    link->delivered = true;
    const int n = holdfast_thruster_feedback_t_encode(link->fb_buf, 0, (int)sizeof link->fb_buf, m);
    if (n <= 0) {
        return -EMSGSIZE;
    }
    rx(user, HF_BRIDGE_RX_FEEDBACK, link->fb_buf, (size_t)n);
    inc(&link->count.delivered);
    return 1;
}

hf_can_status_t hf_can_link_cmd_frame(const holdfast_thruster_command_t *cmd, uint32_t i,
                                      uint8_t counter, hf_can_frame_t *out, bool *invalid)
{
    if (cmd == NULL || out == NULL || i >= HF_CAN_MAX_THRUSTERS) {
        return HF_CAN_E_ARG;
    }
    if (invalid != NULL) {
        *invalid = false;
    }
    hf_can_thr_cmd_t c;
    memset(&c, 0, sizeof c);
    c.thruster = (uint8_t)i;
    c.counter = counter;
    c.enable = ((uint32_t)cmd->enabled_mask & (1u << i)) != 0u;
    c.ctrl_mode = (cmd->mode >= 0 && cmd->mode <= 3) ? (uint8_t)cmd->mode : HF_CAN_MODE_IDLE;
    c.angle_rad = isnan(cmd->angle_rad[i]) ? NAN : (float)cmd->angle_rad[i];
    if (isfinite(cmd->rpm[i])) {
        c.sp_mode = HF_CAN_SP_SPEED;
        c.speed_rps = (float)(cmd->rpm[i] / 60.0);
        c.thrust_N = NAN;
    } else {
        c.sp_mode = HF_CAN_SP_THRUST;
        c.thrust_N = isnan(cmd->thrust_N[i]) ? NAN : (float)cmd->thrust_N[i];
        c.speed_rps = NAN;
    }
    hf_can_status_t st = hf_can_pack_thr_cmd(&c, out);
    if (st == HF_CAN_E_RANGE) {
        /* a value the wire cannot carry: Invalid (the drive stops, reports BAD_COMMAND) */
        c.thrust_N = NAN;
        c.speed_rps = NAN;
        if (!(fabsf(c.angle_rad) <= 3.1416f)) {
            c.angle_rad = NAN;
        }
        if (invalid != NULL) {
            *invalid = true;
        }
        st = hf_can_pack_thr_cmd(&c, out);
    }
    return st;
}

static void sent(hf_can_link_t *link, hf_can_sock_status_t st, uint32_t *ok, uint32_t *counter)
{
    if (st == HF_CAN_SOCK_OK) {
        ++*ok;
        inc(counter);
    } else {
        inc(&link->count.tx_failed);
    }
}

uint32_t hf_can_link_send(hf_can_link_t *link, const holdfast_thruster_command_t *cmd,
                          uint32_t available_mask, int64_t now_us, int64_t wall_us)
{
    if (link == NULL || cmd == NULL) {
        return 0;
    }
    clock_at(link, now_us);
    link->tick_wall_us = wall_us;
    const uint32_t n = link->cfg.n_thrusters;
    const uint32_t all = (n >= 32u) ? 0xffffffffu : ((1u << n) - 1u);
    uint32_t ok = 0;
    hf_can_frame_t f;
    if (!link->hb_sent || now_us < link->last_hb_us ||
        now_us - link->last_hb_us >= link->cfg.heartbeat_us) {
        hf_can_heartbeat_t hb;
        memset(&hb, 0, sizeof hb);
        hb.enabled_mask = (uint16_t)((uint32_t)cmd->enabled_mask & all);
        hb.available_mask = (uint16_t)(available_mask & all);
        hb.ctrl_mode = (cmd->mode >= 0 && cmd->mode <= 3) ? (uint8_t)cmd->mode : HF_CAN_MODE_IDLE;
        hb.health = (available_mask & all) == all  ? HF_CAN_HEALTH_OK
                    : (available_mask & all) != 0u ? HF_CAN_HEALTH_DEGRADED
                                                   : HF_CAN_HEALTH_FAULT;
        hb.n_thrusters = (uint8_t)n;
        hb.counter = link->hb_counter;
        if (hf_can_pack_heartbeat(&hb, &f) == HF_CAN_OK) {
            link->hb_counter = hf_can_counter_next(link->hb_counter);
            link->hb_sent = true;
            link->last_hb_us = now_us;
            sent(link, hf_can_socket_send(&link->tx, &f), &ok, &link->count.tx_heartbeat);
        }
    }
    for (uint32_t i = 0; i < n; ++i) {
        hf_can_link_drive_t *d = &link->drive[i];
        bool invalid = false;
        if (hf_can_link_cmd_frame(cmd, i, d->tx_counter, &f, &invalid) != HF_CAN_OK) {
            inc(&link->count.tx_invalid);
            continue;
        }
        if (invalid) {
            inc(&link->count.tx_invalid);
        }
        /* the counter moves per frame built, sent or not: a lost frame is a step the drive
           sees (docs/can.md) */
        d->tx_counter = hf_can_counter_next(d->tx_counter);
        sent(link, hf_can_socket_send(&link->tx, &f), &ok, &link->count.tx_cmd);
    }
    return ok;
}
