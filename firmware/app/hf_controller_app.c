/// @file hf_controller_app.c
/// hf-controller logic between the LCM bridge and the core (see hf_controller_app.h).
#include "hf_controller_app.h"

#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <stdio.h>
#include <string.h>
#include <unistd.h>

#include "hf_math.h"

enum { PENDING_NONE = 0, PENDING_SET_POINT = 1, PENDING_TRACK = 2 };

static hf_real_t nan_r(void)
{
    return (hf_real_t)NAN;
}

hf_real_t hf_ctlapp_max_sp_dist_m(const hf_vessel_t *v)
{
    return hf_max(HF_R(10.0) * v->length_m, HF_R(200.0));
}

hf_real_t hf_ctlapp_dead_reckoning_s(const hf_vessel_t *v)
{
    return v->depth.enabled ? HF_R(10.0) : HF_R(60.0);
}

enum {
    REJ_DECODE = HOLDFAST_CONTROLLER_STATUS_T_REJ_DECODE,
    REJ_NONFINITE = HOLDFAST_CONTROLLER_STATUS_T_REJ_NONFINITE,
    REJ_RANGE = HOLDFAST_CONTROLLER_STATUS_T_REJ_RANGE,
    REJ_SEQ_REPEATED = HOLDFAST_CONTROLLER_STATUS_T_REJ_SEQ_REPEATED,
    REJ_SEQ_BACKWARDS = HOLDFAST_CONTROLLER_STATUS_T_REJ_SEQ_BACKWARDS,
    REJ_TIME_BACKWARDS = HOLDFAST_CONTROLLER_STATUS_T_REJ_TIME_BACKWARDS,
    REJ_TIME_FUTURE = HOLDFAST_CONTROLLER_STATUS_T_REJ_TIME_FUTURE,
    REJ_GATED = HOLDFAST_CONTROLLER_STATUS_T_REJ_GATED,
    REJ_HEADING_FROZEN = HOLDFAST_CONTROLLER_STATUS_T_REJ_HEADING_FROZEN,
    REJ_NONE = -1
};

/// Initialise the core with period dt_s.
static hf_status_t core_init(hf_ctlapp_t *a, hf_real_t dt_s)
{
    hf_status_t st = hf_controller_config_default(&a->cfg, &a->vessel, dt_s);
    if (st == HF_OK) {
        st = hf_controller_init(&a->ctl, &a->vessel, &a->cfg);
    }
    a->core_status = st;
    a->core_ok = st == HF_OK;
    a->dt_s = dt_s;
    a->dt_us = (int64_t)llround((double)dt_s * 1e6);
    a->out_valid = false;
    hf_thrfault_config_t fc;
    (void)hf_thrfault_config_default(&fc);
    if (st == HF_OK && hf_thrfault_init(&a->tf, &a->vessel, &fc, dt_s) != HF_OK) {
        a->tf.configured = false; /* no detection (the announced faults still count) */
    }
    a->fixed_mask = 0;
    return st;
}

hf_status_t hf_ctlapp_init(hf_ctlapp_t *a, const hf_vessel_t *v, hf_real_t dt_s)
{
    if (a == NULL || v == NULL || !hf_isfinite(dt_s) || dt_s < HF_R(0.0) ||
        v->n_thrusters > HF_MAX_THRUSTERS) {
        return HF_E_ARG;
    }
    memset(a, 0, sizeof(*a));
    a->vessel = *v;
    a->max_sp_dist_m = hf_ctlapp_max_sp_dist_m(v);
    a->mode = HF_BRIDGE_MODE_IDLE;
    a->need_reset = false;
    a->prev_seq = -1;
    a->answered_seq = -1;
    a->acc_seq = -1;
    a->acc_sim_us = -1;
    a->cand_seq = -1;
    a->last_heading = (double)NAN;
    a->hdg_q = (double)INFINITY;
    a->dr_limit_s = hf_ctlapp_dead_reckoning_s(v);
    a->tokens = ((hf_real_t)(HF_CTLAPP_MISSION_BURST));
    a->all = v->n_thrusters >= 32U ? 0xffffffffU : (((hf_mask_t)1U << v->n_thrusters) - 1U);
    a->ready = a->all;
    a->core_status = HF_OK;
    if (dt_s == HF_R(0.0)) {
        a->learn_period = true;
        return HF_OK;
    }
    return core_init(a, dt_s);
}

/* ---- receive ----------------------------------------------------------------------------- */

static void refuse_sp(hf_ctlapp_t *a, int32_t code, const char *why)
{
    a->count.sp_refused++;
    a->refusal = why;
    a->refusal_code = code;
}

static void refuse_wp(hf_ctlapp_t *a, int32_t code, const char *why)
{
    a->count.wp_refused++;
    a->refusal = why;
    a->refusal_code = code;
}

/// The mission-change rate limit: true (and one change used) when a change may be made now.
static bool take_token(hf_ctlapp_t *a, bool set_point)
{
    if (a->tokens >= HF_R(1.0)) {
        a->tokens -= HF_R(1.0);
        return true;
    }
    a->count.rate_limited++;
    static const char why[] = "mission change rate limit: at most 5 changes at once, then one "
                              "per second (the previous mission stays)";
    if (set_point) {
        refuse_sp(a, HOLDFAST_CONTROLLER_STATUS_T_REFUSE_RATE, why);
    } else {
        refuse_wp(a, HOLDFAST_CONTROLLER_STATUS_T_REFUSE_RATE, why);
    }
    return false;
}

/// Order checks of a decoded measurement against the last accepted one: the REJ_* reason, or
/// REJ_NONE (accepted; the accepted seq / sim time are advanced).
static int order_check(hf_ctlapp_t *a, const hf_bridge_meas_t *m)
{
    int rej = REJ_NONE;
    if (a->acc_seq < 0 || (m->seq == 0 && a->acc_seq > 0)) {
        rej = REJ_NONE; /* the first one, or a sender's new run (seq from 0 again) */
    } else if (m->seq == a->acc_seq) {
        rej = REJ_SEQ_REPEATED;
    } else if (m->seq < a->acc_seq) {
        rej = REJ_SEQ_BACKWARDS;
    } else if (m->sim_time_us <= a->acc_sim_us) {
        rej = REJ_TIME_BACKWARDS;
    } else if (!a->learn_period && a->now_us_last > 0 &&
               m->timestamp_us - a->now_us_last > HF_CTLAPP_FUTURE_US) {
        /* Real time only: there the last tick is at most a period old. In lockstep the app
         * ticks only when a measurement comes, so a pause of the plant (a loaded machine) puts
         * the next one's wall time any distance after the last tick; the seq and sim-time
         * checks below still bound it. */
        rej = REJ_TIME_FUTURE;
    } else {
        /* Ahead of the stream: its sim time beyond what has elapsed here (plus a margin), or
         * its seq beyond what its sim time allows at the stream's own period. */
        const double adv_s = (double)(m->sim_time_us - a->acc_sim_us) * 1e-6;
        if (adv_s > (double)a->acc_age_s + HF_CTLAPP_FUTURE_SIM_S) {
            rej = REJ_TIME_FUTURE;
        } else if (a->acc_seq >= 10 && a->acc_sim_us > 0) {
            const double per_s = (double)a->acc_sim_us * 1e-6 / (double)a->acc_seq;
            const double dseq = (double)(m->seq - a->acc_seq);
            if (dseq * per_s > 2.0 * adv_s + HF_CTLAPP_FUTURE_SIM_S) {
                rej = REJ_TIME_FUTURE;
            }
        }
    }
    if (rej != REJ_NONE) {
        /* Out of order: followed again once HF_CTLAPP_RESYNC_N of them are in order among
         * themselves (the sender restarted its count, or a foreign value was accepted). */
        if (a->cand_n > 0U && m->seq > a->cand_seq && m->sim_time_us > a->cand_sim_us) {
            a->cand_n++;
        } else {
            a->cand_n = 1U;
        }
        a->cand_seq = m->seq;
        a->cand_sim_us = m->sim_time_us;
        if (a->cand_n < HF_CTLAPP_RESYNC_N) {
            return rej;
        }
        a->count.resyncs++;
    }
    a->cand_n = 0U;
    a->acc_seq = m->seq;
    a->acc_sim_us = m->sim_time_us;
    a->acc_age_s = HF_R(0.0);
    return REJ_NONE;
}

/// A compass repeating its previous fresh value bit for bit HF_CTLAPP_HEADING_FROZEN_N times
/// in a row while the vessel turned meanwhile by more than HF_CTLAPP_HEADING_FROZEN_TURN_RAD
/// (the rate gyro's yaw rate integrated, or the estimate's without a gyro), or while the
/// estimator's gate rejected it, is frozen (the turn rule). Without a turn (a vessel at rest or
/// drifting slowly, no gyro: the estimate follows the frozen value, the gate stays quiet) the
/// still rule: a compass whose noise dithers its output (its resolution, the smallest change
/// seen, at most HF_CTLAPP_HEADING_DITHER times its noise, estimated from the motion-compensated
/// changes of its healthy values) does not repeat one value for HF_CTLAPP_HEADING_STILL_S
/// (and HF_CTLAPP_HEADING_STILL_N samples): one that does is frozen. A coarser compass (or a
/// noise-free one) disarms the still rule by itself: at rest it repeats legitimately. A frozen
/// heading is taken out (a fix is fused as a position only) until the value changes.
/// docs/safety.md section 4 gives the false-alarm figures.
static void heading_check(hf_ctlapp_t *a, hf_bridge_meas_t *m)
{
    if (!m->heading_valid) {
        return;
    }
    const double h = (double)m->heading_rad;
    double r = 0.0;
    if (m->yaw_rate_valid) {
        r = (double)m->yaw_rate_rad_s;
    } else if (a->out_valid && a->out.st.ready) {
        r = (double)a->out.st.est.nu[2];
    }
    const double dt_s = (double)(m->sim_time_us - a->heading_last_us) * 1e-6;
    const bool dt_ok = isfinite(a->last_heading) && dt_s > 0.0 && dt_s < 60.0;
    if (dt_ok && !a->heading_frozen) {
        /* the healthy compass's resolution and noise (the still rule's arming) */
        const double d = remainder(h - a->last_heading, 2.0 * 3.14159265358979323846);
        const double e = d - r * dt_s; /* the change the motion does not explain */
        a->hdg_d2 =
            a->hdg_n == 0U ? e * e : a->hdg_d2 + (e * e - a->hdg_d2) / HF_CTLAPP_HEADING_STAT_N;
        a->hdg_n++;
        if (d != 0.0 && fabs(d) < a->hdg_q) {
            a->hdg_q = fabs(d);
        }
    }
    if (h == a->last_heading) {
        a->heading_same++;
        if (dt_ok) {
            a->heading_turn_rad += r * dt_s;
        }
    } else {
        a->heading_same = 0U;
        a->heading_gated = false;
        a->heading_frozen = false;
        a->heading_turn_rad = 0.0;
        a->heading_run_us = m->sim_time_us;
    }
    a->last_heading = h;
    a->heading_last_us = m->sim_time_us;
    if (a->heading_same >= HF_CTLAPP_HEADING_FROZEN_N &&
        (a->heading_gated || fabs(a->heading_turn_rad) > HF_CTLAPP_HEADING_FROZEN_TURN_RAD)) {
        a->heading_frozen = true;
    }
    const double sigma = sqrt(0.5 * a->hdg_d2);
    const bool armed = a->hdg_n >= HF_CTLAPP_HEADING_STAT_MIN && sigma > 0.0 &&
                       a->hdg_q <= HF_CTLAPP_HEADING_DITHER * sigma;
    if (!a->heading_frozen && armed && a->heading_same + 1U >= HF_CTLAPP_HEADING_STILL_N &&
        (double)(m->sim_time_us - a->heading_run_us) * 1e-6 >= HF_CTLAPP_HEADING_STILL_S) {
        a->heading_frozen = true;
        a->count.heading_still++;
    }
    if (a->heading_frozen) {
        a->count.meas_rej[REJ_HEADING_FROZEN]++;
        m->heading_valid = false;
        m->heading_rad = HF_R(0.0);
        if (m->z_valid) {
            m->z[2] = nan_r();
        }
    }
}

void hf_ctlapp_rx(void *app, hf_bridge_rx_t chan, const void *data, size_t len)
{
    hf_ctlapp_t *a = (hf_ctlapp_t *)app;
    if ((unsigned)chan >= (unsigned)HF_BRIDGE_RX_COUNT) {
        return;
    }
    a->count.rx[chan]++;
    switch (chan) {
    case HF_BRIDGE_RX_MEAS: {
        hf_bridge_meas_t m;
        if (hf_bridge_decode_meas(data, len, &m) != 0) {
            a->count.dropped[chan]++;
            a->count.meas_rej[REJ_DECODE]++;
            return;
        }
        if (m.dropped != 0) {
            a->count.meas_bad++;
            a->count.meas_rej[REJ_NONFINITE]++;
        }
        if (m.out_of_range != 0) {
            a->count.meas_rej[REJ_RANGE]++;
        }
        const int rej = order_check(a, &m);
        if (rej != REJ_NONE) {
            a->count.meas_rej[rej]++;
            return;
        }
        heading_check(a, &m);
        a->meas = m;
        a->have_meas = true;
        a->meas_new = true;
        return;
    }
    case HF_BRIDGE_RX_FEEDBACK: {
        hf_bridge_fb_t f;
        if (hf_bridge_decode_feedback(data, len, a->vessel.n_thrusters, &f) != 0) {
            a->count.dropped[chan]++;
            return;
        }
        if (f.nonfinite) {
            a->count.fb_nonfinite++;
        }
        a->fb = f;
        a->have_fb = true;
        a->fb_new = true;
        return;
    }
    case HF_BRIDGE_RX_SETPOINT: {
        hf_bridge_setpoint_t s;
        const int r = hf_bridge_decode_setpoint(data, len, &s);
        if (r == -EBADMSG) {
            a->count.dropped[chan]++;
            return;
        }
        if (r != 0) {
            refuse_sp(a, HOLDFAST_CONTROLLER_STATUS_T_REFUSE_CONTENT,
                      "set point: unknown or unsupported mode, or a non-finite / out-of-range "
                      "value");
            return;
        }
        if (s.mode == HF_BRIDGE_MODE_IDLE) {
            /* Stopping is always allowed, and immediate. */
            if (a->mode != HF_BRIDGE_MODE_IDLE) {
                a->need_reset = true;
            }
            a->mode = HF_BRIDGE_MODE_IDLE;
            a->pending = PENDING_NONE;
            a->restored = false;
            a->mission_gen++;
            return;
        }
        if (s.mode == HF_BRIDGE_MODE_TRACK) {
            if (!a->have_track) {
                refuse_wp(a, HOLDFAST_CONTROLLER_STATUS_T_REFUSE_NO_WAYPOINTS,
                          "TRACK requested before any valid HF_WAYPOINTS");
                return;
            }
            if (!take_token(a, false)) {
                return;
            }
            a->pending = PENDING_TRACK;
            return;
        }
        if (!take_token(a, true)) {
            return;
        }
        a->sp_req = s;
        a->pending = PENDING_SET_POINT;
        return;
    }
    case HF_BRIDGE_RX_WAYPOINTS: {
        /* static: the track is 1 kB (not on the loop's stack) */
        static hf_bridge_track_t t;
        const int r = hf_bridge_decode_waypoints(data, len, &t);
        if (r == -EBADMSG) {
            a->count.dropped[chan]++;
            return;
        }
        if (r == -E2BIG) {
            refuse_wp(a, HOLDFAST_CONTROLLER_STATUS_T_REFUSE_WAYPOINT_COUNT,
                      "waypoints: more than 32 (the track in force stays)");
            return;
        }
        if (r != 0) {
            refuse_wp(a, HOLDFAST_CONTROLLER_STATUS_T_REFUSE_CONTENT,
                      "waypoints: bad count / start index or a non-finite / out-of-range "
                      "value");
            return;
        }
        if (!take_token(a, false)) {
            return;
        }
        a->track = t;
        a->have_track = true;
        if (a->mode == HF_BRIDGE_MODE_TRACK || a->pending == PENDING_TRACK) {
            a->pending = PENDING_TRACK; /* restart the track with the new list */
        }
        return;
    }
    case HF_BRIDGE_RX_COUNT:
        break;
    }
}

/* ---- mission ----------------------------------------------------------------------------- */

/// Present pose of the control point and depth, for the limit checks and the "keep" values.
typedef struct {
    bool known;
    hf_real_t cp[HF_DOF]; ///< x, y, psi of the control point
    hf_real_t depth_m;    ///< NaN when unknown / no depth loop
} present_t;

static present_t present(const hf_ctlapp_t *a, const hf_controller_input_t *in)
{
    present_t p;
    memset(&p, 0, sizeof(p));
    p.depth_m = nan_r();
    if (a->mode != HF_BRIDGE_MODE_IDLE && a->out_valid && a->out.st.ready) {
        p.known = true;
        for (unsigned j = 0; j < HF_DOF; ++j) {
            p.cp[j] = a->out.st.eta_cp[j];
        }
        p.depth_m = a->vessel.depth.enabled ? a->out.st.depth_est_m : nan_r();
        return p;
    }
    if (in->z_valid && hf_isfinite(in->z[2])) {
        /* eta_cp = eta + R(psi) r_cp */
        const hf_real_t c = hf_cos(in->z[2]), s = hf_sin(in->z[2]);
        const hf_real_t *r = a->vessel.control_point_m;
        p.known = true;
        p.cp[0] = in->z[0] + c * r[0] - s * r[1];
        p.cp[1] = in->z[1] + s * r[0] + c * r[1];
        p.cp[2] = hf_wrap_pi(in->z[2]);
        p.depth_m = in->depth_valid ? in->depth_m : nan_r();
    }
    return p;
}

static hf_real_t dist2(hf_real_t ax, hf_real_t ay, hf_real_t bx, hf_real_t by)
{
    const hf_real_t dx = ax - bx, dy = ay - by;
    return hf_sqrt(dx * dx + dy * dy);
}

/// Leave IDLE: a fresh core (the estimate restarts from this tick's measurement).
static void activate(hf_ctlapp_t *a, hf_bridge_mode_t mode)
{
    if (a->mode == HF_BRIDGE_MODE_IDLE || a->need_reset) {
        hf_controller_reset(&a->ctl);
        a->out_valid = false;
        a->need_reset = false;
        if (a->tf.configured) {
            hf_thrfault_reset(&a->tf); /* detected faults are forgotten on a fresh start */
        }
        a->fixed_mask = 0; /* the core's reset released the fixed angles */
        a->since_fix_s = HF_R(0.0);
        a->since_meas_s = HF_R(0.0);
        a->pos_lost = false;
        a->meas_lost = false;
    }
    a->mode = mode;
}

static void apply_set_point(hf_ctlapp_t *a, const present_t *p)
{
    const hf_bridge_setpoint_t *s = &a->sp_req;
    hf_real_t t[HF_DOF];
    const bool keep_pos = !hf_isfinite(s->pos_ned_m[0]);
    t[0] = keep_pos ? p->cp[0] : s->pos_ned_m[0];
    t[1] = keep_pos ? p->cp[1] : s->pos_ned_m[1];
    t[2] = hf_isfinite(s->heading_rad) ? hf_wrap_pi(s->heading_rad) : p->cp[2];
    if (dist2(t[0], t[1], p->cp[0], p->cp[1]) > a->max_sp_dist_m) {
        refuse_sp(a, HOLDFAST_CONTROLLER_STATUS_T_REFUSE_DISTANCE,
                  "set point: farther from the present control-point position than the "
                  "operating limit max(10 L, 200 m)");
        return;
    }
    for (unsigned j = 0; j < HF_DOF; ++j) {
        const hf_real_t v = s->max_speed[j];
        if (hf_isfinite(v) && v > HF_R(0.0) && v > a->vessel.max_speed[j] * HF_R(1.000001)) {
            refuse_sp(a, HOLDFAST_CONTROLLER_STATUS_T_REFUSE_SPEED,
                      "set point: speed limit above the vessel's max_speed");
            return;
        }
    }
    activate(a, HF_BRIDGE_MODE_DP);
    (void)hf_controller_set_point(&a->ctl, t);
    if (a->vessel.depth.enabled) {
        const hf_real_t z = hf_isfinite(s->depth_m) ? s->depth_m : p->depth_m;
        if (hf_isfinite(z)) {
            (void)hf_controller_set_depth(&a->ctl, z);
        }
    }
    for (unsigned j = 0; j < HF_DOF; ++j) {
        a->target[j] = t[j];
    }
    a->have_target = true;
    a->target_depth_m = nan_r();
    if (a->vessel.depth.enabled) {
        const hf_real_t z = hf_isfinite(s->depth_m) ? s->depth_m : p->depth_m;
        a->target_depth_m = hf_isfinite(z) ? z : nan_r();
    }
    for (unsigned j = 0; j < HF_DOF; ++j) {
        a->target_speed[j] = s->max_speed[j];
    }
    a->mission_gen++;
}

static void apply_track(hf_ctlapp_t *a, const present_t *p)
{
    const hf_bridge_track_t *t = &a->track;
    hf_real_t px = p->cp[0], py = p->cp[1], psi = p->cp[2];
    hf_real_t z = hf_isfinite(p->depth_m) ? p->depth_m : HF_R(0.0);
    uint32_t n = 0;
    for (uint32_t i = t->start; i < t->n; ++i, ++n) {
        const hf_real_t x = t->north_m[i], y = t->east_m[i];
        const hf_real_t leg = dist2(x, y, px, py);
        if (leg > a->max_sp_dist_m) {
            refuse_wp(a, HOLDFAST_CONTROLLER_STATUS_T_REFUSE_LEG,
                      "waypoints: a waypoint farther from the previous one (the first: from "
                      "the present position) than the operating limit max(10 L, 200 m)");
            return;
        }
        if (hf_isfinite(t->heading_rad[i])) {
            psi = hf_wrap_pi(t->heading_rad[i]);
        } else if (leg > HF_R(1e-6)) {
            psi = hf_atan2(y - py, x - px); /* along the leg */
        }
        if (hf_isfinite(t->depth_m[i])) {
            z = t->depth_m[i];
        }
        a->wp[n].x_m = x;
        a->wp[n].y_m = y;
        a->wp[n].psi_rad = psi;
        a->wp[n].z_m = z;
        /* the mission's speed on the leg (NaN / 0: the vessel's limits) */
        a->wp[n].speed_m_s = hf_isfinite(t->speed_m_s[i]) && t->speed_m_s[i] > HF_R(0.0)
                                 ? t->speed_m_s[i]
                                 : HF_R(0.0);
        px = x;
        py = y;
    }
    activate(a, HF_BRIDGE_MODE_TRACK);
    if (hf_controller_set_track(&a->ctl, a->wp, n) != HF_OK) {
        refuse_wp(a, HOLDFAST_CONTROLLER_STATUS_T_REFUSE_GUIDANCE,
                  "waypoints: refused by the guidance");
        return;
    }
    a->have_target = false;
    a->track_in_force = *t;
    a->mission_gen++;
}

/// Apply the pending request once the present position is known.
static void resolve_pending(hf_ctlapp_t *a, const hf_controller_input_t *in)
{
    if (a->pending == PENDING_NONE) {
        return;
    }
    const present_t p = present(a, in);
    if (!p.known) {
        return; /* keep waiting */
    }
    const int what = a->pending;
    a->pending = PENDING_NONE;
    a->restored = false; /* a restored mission is applied (or refused) now */
    if (what == PENDING_SET_POINT) {
        apply_set_point(a, &p);
    } else {
        apply_track(a, &p);
    }
}

/* ---- tick -------------------------------------------------------------------------------- */

/// Lockstep: learn the tick period from the measurement clock.
static void learn_period(hf_ctlapp_t *a)
{
    const hf_bridge_meas_t *m = &a->meas;
    if (m->seq <= 0 || m->sim_time_us <= 0) {
        return;
    }
    const double dt = (double)m->sim_time_us / (double)m->seq * 1e-6;
    (void)core_init(a, (hf_real_t)dt);
}

static void fill_status(hf_ctlapp_t *a, const hf_ctlapp_tick_in_t *ti,
                        const hf_controller_input_t *in, bool fresh, bool ran,
                        holdfast_controller_status_t *st)
{
    memset(st, 0, sizeof(*st));
    const hf_controller_status_t *cs = &a->out.st;
    const bool est = ran && cs->ready;
    const double nan = (double)NAN;
    st->timestamp_us = ti->now_us;
    st->meas_sim_time_us = a->have_meas ? a->meas.sim_time_us : -1;
    st->seq = a->answered_seq;
    st->mode = (int8_t)a->mode;
    int8_t method = 0;
    if (a->out_valid) {
        method = a->out.st.walsh ? HOLDFAST_CONTROLLER_STATUS_T_ALLOC_WALSH
                                 : HOLDFAST_CONTROLLER_STATUS_T_ALLOC_MINPOWER;
    } else if (a->vessel.alloc_method == HF_ALLOC_WALSH) {
        method = HOLDFAST_CONTROLLER_STATUS_T_ALLOC_WALSH;
    } else if (a->vessel.alloc_method == HF_ALLOC_MINPOWER) {
        method = HOLDFAST_CONTROLLER_STATUS_T_ALLOC_MINPOWER;
    }
    st->alloc_method = method;
    st->core_status = (int32_t)a->core_status;
    int32_t flags = 0;
    bool short_any = false;
    for (unsigned j = 0; j < HF_DOF; ++j) {
        short_any = short_any || (ran && cs->sat_dir[j] != 0);
    }
    if (ran && ((cs->alloc_flags & HF_ALLOC_FLAG_SATURATED) != 0U || short_any)) {
        flags |= HOLDFAST_CONTROLLER_STATUS_T_FLAG_SATURATED;
    }
    if (ran && (cs->alloc_flags & HF_ALLOC_FLAG_UNDERACTUATED) != 0U) {
        flags |= HOLDFAST_CONTROLLER_STATUS_T_FLAG_UNDERACTUATED;
    }
    if (!in->z_valid) {
        flags |= HOLDFAST_CONTROLLER_STATUS_T_FLAG_MEAS_STALE;
    }
    if (fresh && a->meas.dropped != 0) {
        flags |= HOLDFAST_CONTROLLER_STATUS_T_FLAG_MEAS_INVALID;
    }
    if (short_any) {
        flags |= HOLDFAST_CONTROLLER_STATUS_T_FLAG_INTEGRATOR_HELD;
    }
    st->flags = flags;
    for (unsigned j = 0; j < HF_DOF; ++j) {
        st->est_pose[j] = est ? (double)cs->est.eta[j] : nan;
        st->est_vel[j] = est ? (double)cs->est.nu[j] : nan;
        st->ref_pose[j] = est ? (double)cs->ref.eta_d[j] : nan;
        st->error[j] = est ? (double)cs->e_body[j] : nan;
        st->tau_demand[j] = est ? (double)cs->tau_demand[j] : 0.0;
        st->tau_integral[j] = est ? (double)cs->f_i[j] : 0.0;
        st->tau_alloc[j] = est ? (double)cs->tau_achieved[j] : 0.0;
    }
    st->available_mask = (int32_t)a->ready;
    st->waypoint_index = (est && a->mode == HF_BRIDGE_MODE_TRACK) ? (int32_t)cs->ref.leg : -1;
    st->cp_distance_m = nan;
    if (est && a->mode == HF_BRIDGE_MODE_DP && a->have_target) {
        st->cp_distance_m = (double)dist2(cs->eta_cp[0], cs->eta_cp[1], a->target[0], a->target[1]);
    } else if (est && a->mode == HF_BRIDGE_MODE_TRACK) {
        st->cp_distance_m =
            (double)dist2(cs->eta_cp[0], cs->eta_cp[1], cs->ref.eta_d[0], cs->ref.eta_d[1]);
    }
    st->tick_time_us = 0; /* the loop measures it */
    st->n_saturated = (int32_t)a->count.saturated;
    st->n_overruns = (int32_t)ti->overruns;
    st->n_bad_meas =
        (int32_t)(a->count.dropped[HF_BRIDGE_RX_MEAS] + a->count.meas_bad + a->count.meas_rejected);
    st->jitter_us = ti->jitter_us;
    st->jitter_max_us = ti->jitter_max_us;
    st->n_refused = (int32_t)(a->count.sp_refused + a->count.wp_refused);
    uint32_t dropped = a->count.fb_nonfinite;
    for (unsigned c = 0; c < HF_BRIDGE_RX_COUNT; ++c) {
        dropped += a->count.dropped[c];
    }
    st->n_dropped = (int32_t)dropped;

    int32_t alarms = 0;
    const bool active = a->mode != HF_BRIDGE_MODE_IDLE && a->core_ok;
    if (active && a->since_fix_s >= ((hf_real_t)(HF_CTLAPP_DR_FLAG_S))) {
        alarms |= HOLDFAST_CONTROLLER_STATUS_T_ALARM_DEAD_RECKONING;
    }
    if (active && a->pos_lost) {
        alarms |= HOLDFAST_CONTROLLER_STATUS_T_ALARM_POSITION_LOST;
    }
    if (active && a->meas_lost) {
        alarms |= HOLDFAST_CONTROLLER_STATUS_T_ALARM_MEAS_LOST;
    }
    if (a->heading_frozen) {
        alarms |= HOLDFAST_CONTROLLER_STATUS_T_ALARM_HEADING_FROZEN;
    }
    if (a->have_fb && a->fb_age_s > ((hf_real_t)(HF_CTLAPP_FB_STALE_S))) {
        alarms |= HOLDFAST_CONTROLLER_STATUS_T_ALARM_FEEDBACK_STALE;
    }
    for (uint32_t i = 0; i < a->vessel.n_thrusters && i < HF_MAX_THRUSTERS; ++i) {
        st->thr_fault[i] = a->tf.configured ? (int32_t)a->tf.fault[i] : 0;
        if (st->thr_fault[i] != 0) {
            alarms |= HOLDFAST_CONTROLLER_STATUS_T_ALARM_THRUSTER_FAULT;
        }
    }
    st->alarms = alarms;
    st->dead_reckoning_s = active ? (double)a->since_fix_s : 0.0;
    for (unsigned r = 0; r < (unsigned)HOLDFAST_CONTROLLER_STATUS_T_REJ_COUNT; ++r) {
        st->n_meas_rejected[r] = (int32_t)a->count.meas_rej[r];
    }
    for (unsigned c = 0; c < HF_BRIDGE_RX_COUNT; ++c) {
        st->n_rx_dropped[c] = (int32_t)a->count.dropped[c];
    }
    st->refusal = a->refusal_code;
    st->n_rate_limited = (int32_t)a->count.rate_limited;
}

/// The thruster-fault detection of this tick on the last command and the newest feedback.
static void thruster_faults(hf_ctlapp_t *a)
{
    if (!a->tf.configured) {
        return;
    }
    hf_thrfault_input_t fi;
    memset(&fi, 0, sizeof(fi));
    const bool fb_new = a->have_fb && a->fb_new;
    for (uint32_t i = 0; i < a->vessel.n_thrusters; ++i) {
        fi.cmd_thrust_N[i] = a->thrust_cmd[i];
        fi.cmd_angle_rad[i] = a->angle_cmd[i];
        fi.fb_rpm[i] = a->fb.rpm_raw[i];
        fi.fb_angle_rad[i] = a->fb.angle_raw_rad[i];
        fi.fb_thrust_N[i] = a->fb.thrust_raw_N[i];
    }
    fi.fb_new = fb_new;
    fi.active = a->enabled_prev;
    const uint32_t before = a->tf.n_detected;
    (void)hf_thrfault_step(&a->tf, &fi);
    a->count.thr_faults += a->tf.n_detected - before;
}

/// A stuck azimuth (its only fault STUCK_ANGLE, found from the feedback or announced by the drive
/// as FAULT_ANGLE_STUCK) stays in use at the angle its drive reports:
/// the core allocates its thrust along that angle only (hf_controller_set_fixed_angle), updated
/// when the reported angle moves by more than HF_CTLAPP_FIXED_ANGLE_MOVE_RAD. Returns the
/// thrusters so used (ready although faulty). A further fault, a reported angle the drive
/// cannot be at (non-finite, outside its range) or a core that refuses (a Walsh layout, a
/// rudder) leaves the thruster out.
static hf_mask_t fixed_angles(hf_ctlapp_t *a)
{
    if (!a->tf.configured || !a->core_ok) {
        return 0;
    }
    hf_mask_t want = a->tf.stuck_only;
    for (uint32_t i = 0; a->have_fb && i < a->vessel.n_thrusters && i < HF_MAX_THRUSTERS; ++i) {
        /* announced by the drive (FAULT_ANGLE_STUCK), with no other fault found or latched:
         * used at its angle at once, and freed when the drive no longer says so */
        const bool announced =
            (a->fb.fault_flags[i] & HOLDFAST_THRUSTER_FEEDBACK_T_FAULT_ANGLE_STUCK) != 0;
        if (announced && (a->tf.fault[i] & (uint8_t)~HF_THRFAULT_STUCK_ANGLE) == 0U) {
            want |= (hf_mask_t)1U << i;
        }
    }
    for (uint32_t i = 0; i < a->vessel.n_thrusters && i < HF_MAX_THRUSTERS; ++i) {
        const hf_mask_t bit = (hf_mask_t)1U << i;
        const hf_thruster_cfg_t *t = &a->vessel.thr[i];
        const bool is_fixed = (a->fixed_mask & bit) != 0U;
        if ((want & bit) == 0U || t->type != HF_THR_AZIMUTH) {
            if (is_fixed) {
                (void)hf_controller_release_angle(&a->ctl, i);
                a->fixed_mask &= ~bit;
            }
            continue;
        }
        /* The reported angle, if it is one the drive can be at: within its range (a full-rotation
         * azimuth's wrapped to [-pi, pi)). Anything else (non-finite, beyond the range) is not
         * a stuck angle to use: the thruster stays out. */
        hf_real_t ang = a->fb.angle_raw_rad[i];
        bool plausible = hf_isfinite(ang) && hf_fabs(ang) <= HF_R(4.0) * HF_PI;
        if (plausible && t->angle_max_rad - t->angle_min_rad >= HF_TWO_PI - HF_R(1e-6)) {
            ang = hf_wrap_pi(ang);
        }
        const hf_real_t tol = HF_R(1e-6);
        plausible = plausible && ang >= t->angle_min_rad - tol && ang <= t->angle_max_rad + tol;
        if (!plausible) {
            if (is_fixed) {
                (void)hf_controller_release_angle(&a->ctl, i);
                a->fixed_mask &= ~bit;
            }
            a->count.fixed_angle_refused++;
            continue;
        }
        ang = hf_clamp(ang, t->angle_min_rad, t->angle_max_rad);
        if (is_fixed &&
            hf_fabs(hf_wrap_pi(ang - a->fixed_angle[i])) <= HF_CTLAPP_FIXED_ANGLE_MOVE_RAD) {
            continue;
        }
        if (hf_controller_set_fixed_angle(&a->ctl, i, ang) == HF_OK) {
            a->fixed_mask |= bit;
            a->fixed_angle[i] = ang;
            a->count.fixed_angle_sets++;
        } else if (is_fixed) {
            (void)hf_controller_release_angle(&a->ctl, i);
            a->fixed_mask &= ~bit;
        }
    }
    return a->fixed_mask & want;
}

/// Position and measurement loss: the timers, and the safe behaviour of docs/safety.md.
static void loss_before_step(hf_ctlapp_t *a, bool fresh)
{
    const bool usable = fresh && (a->meas.z_valid || a->meas.heading_valid);
    if (usable) {
        a->since_meas_s = HF_R(0.0);
        if (a->meas_lost) {
            /* Measurements are back: start again from a fresh core holding the present
             * position (no thrust spike: the core starts from zero, the rate limits ramp). */
            a->meas_lost = false;
            a->need_reset = true;
            a->sp_req.mode = HF_BRIDGE_MODE_DP;
            a->sp_req.pos_ned_m[0] = a->sp_req.pos_ned_m[1] = nan_r();
            a->sp_req.heading_rad = nan_r();
            a->sp_req.depth_m = nan_r();
            for (unsigned j = 0; j < HF_DOF; ++j) {
                a->sp_req.max_speed[j] = nan_r();
            }
            a->pending = PENDING_SET_POINT;
        }
    } else {
        a->since_meas_s += a->dt_s;
    }
    if (!a->meas_lost && a->since_meas_s > a->dr_limit_s) {
        a->meas_lost = true;
        a->count.meas_lost++;
        a->out_valid = false; /* no estimate to speak of: the recovery starts from a fix */
    }
    if (a->pos_lost && a->out_valid && a->out.st.ready && !a->meas_lost) {
        /* Position released: the DP target follows the estimate (no position feedback to
         * act on), the heading (and the depth) stay. */
        hf_real_t t[HF_DOF] = {a->out.st.eta_cp[0], a->out.st.eta_cp[1],
                               a->have_target ? a->target[2] : a->out.st.eta_cp[2]};
        if (hf_controller_set_point(&a->ctl, t) == HF_OK) {
            for (unsigned j = 0; j < HF_DOF; ++j) {
                a->target[j] = t[j];
            }
            a->have_target = true;
        }
    }
}

static void loss_after_step(hf_ctlapp_t *a)
{
    const hf_ekf_meas_t em = a->out.st.est.meas;
    if (em == HF_EKF_MEAS_FUSED || em == HF_EKF_MEAS_INIT || em == HF_EKF_MEAS_REINIT) {
        a->since_fix_s = HF_R(0.0);
        a->pos_lost = false;
        return;
    }
    a->since_fix_s += a->dt_s;
    if (!a->pos_lost && a->out.st.ready && a->since_fix_s > a->dr_limit_s) {
        a->pos_lost = true;
        a->count.pos_lost++;
        if (a->mode == HF_BRIDGE_MODE_TRACK) {
            a->mode = HF_BRIDGE_MODE_DP; /* the track cannot be followed blind */
            a->have_target = false;
            a->mission_gen++;
        }
    }
}

/// The last line of defence: every value finite and within its thruster's rating and range.
static void clamp_cmd(hf_ctlapp_t *a, holdfast_thruster_command_t *cmd)
{
    for (uint32_t i = 0; i < a->vessel.n_thrusters && i < HF_MAX_THRUSTERS; ++i) {
        const hf_thruster_cfg_t *t = &a->vessel.thr[i];
        const double fwd = (double)t->max_fwd_N, rev = (double)t->max_rev_N;
        const double k = (double)t->k_thrust_N_s2 > 0.0 ? (double)t->k_thrust_N_s2 : 1.0;
        double v = cmd->thrust_N[i];
        double c = isfinite(v) ? (v > fwd ? fwd : (v < -rev ? -rev : v)) : 0.0;
        if (c != v) {
            a->count.clamped++;
            cmd->thrust_N[i] = c;
        }
        const double rpm_fwd = 60.0 * sqrt(fwd / k), rpm_rev = 60.0 * sqrt(rev / k);
        v = cmd->rpm[i];
        c = isfinite(v) ? (v > rpm_fwd ? rpm_fwd : (v < -rpm_rev ? -rpm_rev : v)) : 0.0;
        if (c != v) {
            a->count.clamped++;
            cmd->rpm[i] = c;
        }
        v = cmd->angle_rad[i];
        c = isfinite(v) ? v : 0.0;
        if (t->type == HF_THR_AZIMUTH || t->type == HF_THR_MAIN_RUDDER) {
            const double lo = (double)t->angle_min_rad, hi = (double)t->angle_max_rad;
            c = c > hi ? hi : (c < lo ? lo : c);
        }
        if (c != v) {
            a->count.clamped++;
            cmd->angle_rad[i] = c;
        }
    }
}

void hf_ctlapp_tick(hf_ctlapp_t *a, const hf_ctlapp_tick_in_t *ti, holdfast_thruster_command_t *cmd,
                    holdfast_controller_status_t *st)
{
    a->count.ticks++;
    a->now_us_last = ti->now_us;
    const bool fresh = a->meas_new;
    const int64_t seq = (ti->lockstep && fresh) ? a->meas.seq : -1;
    const int64_t meas_us = a->have_meas ? a->meas.sim_time_us : -1;
    a->answered_seq = seq;

    if (fresh && a->learn_period && a->prev_seq >= 0 && a->meas.seq < a->prev_seq) {
        /* The plant started a new run (seq numbers from 0 again, perhaps another scenario): learn
         * the period again and start from IDLE; a mission that came with the new run stays
         * pending. */
        a->count.restarts++;
        a->core_ok = false;
        a->out_valid = false;
        a->mode = HF_BRIDGE_MODE_IDLE;
        a->need_reset = false;
        a->have_target = false;
        a->prev_seq = -1;
    }
    if (fresh && a->learn_period) {
        if (!a->core_ok && a->core_status == HF_OK) {
            learn_period(a);
        } else if (a->core_ok && a->prev_seq >= 0 && a->meas.seq > a->prev_seq) {
            /* In double: a foreign seq jump times the period would overflow int64. Both
             * differences are of non-negative values (checked at decode), so they cannot. */
            const double d = (double)(a->meas.sim_time_us - a->prev_sim_us) -
                             (double)(a->meas.seq - a->prev_seq) * (double)a->dt_us;
            if (d > 1.5 || d < -1.5) {
                a->count.period_mismatch++;
            }
        }
    }
    /* Lockstep: measurements the plant did not publish (dropped) are ticks the plant ran on the
     * held command; the estimator predicts over them too (catch-up below). */
    int64_t missed = 0;
    if (fresh && a->learn_period && a->core_ok && a->prev_seq >= 0 && a->meas.seq > a->prev_seq) {
        missed = a->meas.seq - a->prev_seq - 1;
    }
    if (fresh) {
        a->prev_seq = a->meas.seq;
        a->prev_sim_us = a->meas.sim_time_us;
    }
    if (a->core_ok) {
        /* time bases of the checks: ticks times the period */
        a->acc_age_s += a->dt_s;
        a->tokens = hf_min(a->tokens + a->dt_s / ((hf_real_t)(HF_CTLAPP_MISSION_PERIOD_S)),
                           ((hf_real_t)(HF_CTLAPP_MISSION_BURST)));
        a->fb_age_s = a->fb_new ? HF_R(0.0) : a->fb_age_s + a->dt_s;
    }

    /* Input of this tick: the newest measurement, fused once; readiness and angles. */
    hf_controller_input_t in;
    hf_bridge_make_input(fresh ? &a->meas : NULL, a->have_fb ? &a->fb : NULL, a->vessel.n_thrusters,
                         ti->now_us, &in);
    thruster_faults(a);
    a->fb_new = false;
    if (a->tf.configured) {
        /* a fault found from the feedback: not ready; a stuck azimuth: used at its angle */
        in.ready &= a->tf.ok | fixed_angles(a);
    }
    const hf_mask_t ready = in.ready;
    if (ready != a->ready) {
        a->count.ready_changes++;
    }
    a->ready = ready;
    a->meas_new = false;

    bool ran = false;
    if (!a->core_ok) {
        if (fresh && a->learn_period) {
            a->count.before_period++;
        }
    } else {
        if (a->mode != HF_BRIDGE_MODE_IDLE) {
            loss_before_step(a, fresh);
        }
        resolve_pending(a, &in);
        if (a->mode != HF_BRIDGE_MODE_IDLE && !a->meas_lost && a->out_valid && missed > 0) {
            hf_controller_input_t in0 = in; /* predict only, once per missed tick */
            in0.z_valid = in0.depth_valid = in0.heading_valid = false;
            in0.vel_valid = in0.yaw_rate_valid = false;
            for (int64_t j = 0; j < missed && j < HF_CTLAPP_MAX_CATCHUP; ++j) {
                hf_controller_step(&a->ctl, &in0, &a->out);
                a->count.catchup_ticks++;
                a->since_fix_s += a->dt_s;
                a->since_meas_s += a->dt_s;
            }
        }
        if (a->mode != HF_BRIDGE_MODE_IDLE && !a->meas_lost) {
            hf_controller_step(&a->ctl, &in, &a->out);
            a->out_valid = true;
            ran = true;
            a->count.core_ticks++;
            const hf_ekf_meas_t em = a->out.st.est.meas;
            if (em == HF_EKF_MEAS_NAN || em == HF_EKF_MEAS_GATED) {
                a->count.meas_rejected++;
            }
            if (em == HF_EKF_MEAS_GATED || a->out.st.est.psi_meas == HF_EKF_MEAS_GATED) {
                a->count.meas_rej[REJ_GATED]++;
            }
            if (a->out.st.est.psi_meas == HF_EKF_MEAS_GATED && a->heading_same > 0U) {
                a->heading_gated = true; /* a repeated compass value the gate rejected */
            }
            loss_after_step(a);
            bool short_any = false;
            for (unsigned j = 0; j < HF_DOF; ++j) {
                short_any = short_any || a->out.st.sat_dir[j] != 0;
            }
            if ((a->out.st.alloc_flags & HF_ALLOC_FLAG_SATURATED) != 0U || short_any) {
                a->count.saturated++;
            }
        }
    }

    if (ran) {
        const hf_thrmap_output_t *thr = &a->out.thr;
        hf_bridge_fill_cmd(thr, a->vessel.n_thrusters, ready, a->mode, seq, meas_us, ti->now_us,
                           cmd);
        for (uint32_t i = 0; i < a->vessel.n_thrusters; ++i) {
            /* A thruster not ready is commanded zero in this very tick (the core does this too;
             * this keeps the contract independent of the core's internals). */
            if (((ready >> i) & 1U) == 0U) {
                cmd->thrust_N[i] = 0.0;
                cmd->rpm[i] = 0.0;
            }
            a->angle_cmd[i] = thr->cmd[i].angle_rad;
        }
    } else {
        hf_bridge_fill_zero_cmd(a->vessel.n_thrusters, a->angle_cmd, a->mode, seq, meas_us,
                                ti->now_us, cmd);
    }
    clamp_cmd(a, cmd);
    for (uint32_t i = 0; i < a->vessel.n_thrusters; ++i) {
        a->thrust_cmd[i] = (hf_real_t)cmd->thrust_N[i];
        a->angle_cmd[i] = (hf_real_t)cmd->angle_rad[i];
    }
    a->enabled_prev = (hf_mask_t)cmd->enabled_mask;
    fill_status(a, ti, &in, fresh, ran, st);
}

void hf_ctlapp_stop_cmd(const hf_ctlapp_t *a, int64_t now_us, holdfast_thruster_command_t *cmd)
{
    hf_bridge_fill_zero_cmd(a->vessel.n_thrusters, a->angle_cmd, HF_BRIDGE_MODE_IDLE, -1,
                            a->have_meas ? a->meas.sim_time_us : -1, now_us, cmd);
}

/* ---- the mission kept across a restart (docs/safety.md section 6) ------------------------- */

enum {
    STATE_MAGIC = 0x534D4648U, /* "HFMS" */
    STATE_VERSION = 1U
};

static uint32_t crc32_of(const uint8_t *p, size_t n)
{
    uint32_t c = 0xFFFFFFFFU;
    for (size_t i = 0; i < n; ++i) {
        c ^= p[i];
        for (int k = 0; k < 8; ++k) {
            c = (c >> 1) ^ (0xEDB88320U & (0U - (c & 1U)));
        }
    }
    return ~c;
}

/// The vessel the record belongs to: FNV-1a over its name, thruster count and length.
static uint32_t vessel_print(const hf_vessel_t *v)
{
    uint32_t h = 2166136261U;
    for (size_t i = 0; i < sizeof v->name && v->name[i] != '\0'; ++i) {
        h = (h ^ (uint8_t)v->name[i]) * 16777619U;
    }
    const double len = (double)v->length_m;
    uint8_t b[8];
    memcpy(b, &len, sizeof b);
    for (size_t i = 0; i < sizeof b; ++i) {
        h = (h ^ b[i]) * 16777619U;
    }
    return (h ^ v->n_thrusters) * 16777619U;
}

typedef struct {
    uint8_t *p;
    size_t n, cap;
} wbuf_t;

static void put(wbuf_t *w, const void *v, size_t n)
{
    if (w->n + n <= w->cap) {
        memcpy(w->p + w->n, v, n);
    }
    w->n += n;
}

static void put_u32(wbuf_t *w, uint32_t v)
{
    put(w, &v, sizeof v);
}

static void put_f64(wbuf_t *w, hf_real_t v)
{
    const double d = (double)v;
    put(w, &d, sizeof d);
}

typedef struct {
    const uint8_t *p;
    size_t n, at;
} rbuf_t;

static bool get(rbuf_t *r, void *v, size_t n)
{
    if (r->at + n > r->n) {
        return false;
    }
    memcpy(v, r->p + r->at, n);
    r->at += n;
    return true;
}

static uint32_t get_u32(rbuf_t *r, bool *ok)
{
    uint32_t v = 0;
    *ok = get(r, &v, sizeof v) && *ok;
    return v;
}

static hf_real_t get_f64(rbuf_t *r, bool *ok)
{
    double d = 0.0;
    *ok = get(r, &d, sizeof d) && *ok;
    return (hf_real_t)d;
}

size_t hf_ctlapp_state_encode(const hf_ctlapp_t *a, int64_t now_us, uint8_t *buf, size_t cap)
{
    if (a == NULL || buf == NULL) {
        return 0;
    }
    if (a->restored) {
        /* a restored mission not applied yet: keep it as it was (its age runs on) */
        if (a->restored_len > cap) {
            return 0;
        }
        memcpy(buf, a->restored_buf, a->restored_len);
        return a->restored_len;
    }
    wbuf_t w = {buf, 0, cap};
    put_u32(&w, STATE_MAGIC);
    put_u32(&w, STATE_VERSION);
    put_u32(&w, vessel_print(&a->vessel));
    put(&w, &now_us, sizeof now_us);
    put_u32(&w, a->mission_gen);
    int32_t mode = (int32_t)a->mode;
    put(&w, &mode, sizeof mode);
    /* DP: the target in force (NaN: hold where it is) */
    const bool tgt = a->mode == HF_BRIDGE_MODE_DP && a->have_target;
    for (unsigned j = 0; j < HF_DOF; ++j) {
        put_f64(&w, tgt ? a->target[j] : nan_r());
    }
    put_f64(&w, tgt ? a->target_depth_m : nan_r());
    for (unsigned j = 0; j < HF_DOF; ++j) {
        put_f64(&w, tgt ? a->target_speed[j] : nan_r());
    }
    /* TRACK: the list in force, from the waypoint being approached */
    hf_bridge_track_t t = a->track_in_force;
    if (a->mode == HF_BRIDGE_MODE_TRACK && a->out_valid && a->out.st.ready) {
        const uint32_t leg = a->out.st.ref.leg;
        if (t.start + leg < t.n) {
            t.start += leg;
        }
    }
    const bool trk = a->mode == HF_BRIDGE_MODE_TRACK;
    put_u32(&w, trk ? t.n : 0U);
    put_u32(&w, trk ? t.start : 0U);
    put_f64(&w, trk ? t.accept_radius_m : nan_r());
    for (uint32_t i = 0; i < HF_GUID_MAX_WP; ++i) {
        const bool used = trk && i < t.n;
        put_f64(&w, used ? t.north_m[i] : HF_R(0.0));
        put_f64(&w, used ? t.east_m[i] : HF_R(0.0));
        put_f64(&w, used ? t.heading_rad[i] : nan_r());
        put_f64(&w, used ? t.depth_m[i] : nan_r());
        put_f64(&w, used ? t.speed_m_s[i] : nan_r());
    }
    if (w.n + 4U > cap) {
        return 0;
    }
    put_u32(&w, crc32_of(buf, w.n));
    return w.n;
}

int hf_ctlapp_state_restore(hf_ctlapp_t *a, const uint8_t *buf, size_t len, int64_t now_us)
{
    if (a == NULL || buf == NULL || len < 8U || len > sizeof a->restored_buf) {
        return -EBADMSG;
    }
    uint32_t crc = 0;
    memcpy(&crc, buf + len - 4U, sizeof crc);
    if (crc != crc32_of(buf, len - 4U)) {
        return -EBADMSG;
    }
    rbuf_t r = {buf, len - 4U, 0};
    bool ok = true;
    if (get_u32(&r, &ok) != STATE_MAGIC || get_u32(&r, &ok) != STATE_VERSION || !ok) {
        return -EBADMSG;
    }
    if (get_u32(&r, &ok) != vessel_print(&a->vessel)) {
        return -EXDEV;
    }
    int64_t saved_us = 0;
    uint32_t gen = 0;
    int32_t mode = 0;
    ok = get(&r, &saved_us, sizeof saved_us) && ok;
    gen = get_u32(&r, &ok);
    ok = get(&r, &mode, sizeof mode) && ok;
    hf_bridge_setpoint_t sp;
    memset(&sp, 0, sizeof sp);
    sp.mode = HF_BRIDGE_MODE_DP;
    sp.pos_ned_m[0] = get_f64(&r, &ok);
    sp.pos_ned_m[1] = get_f64(&r, &ok);
    sp.heading_rad = get_f64(&r, &ok);
    sp.depth_m = get_f64(&r, &ok);
    for (unsigned j = 0; j < HF_DOF; ++j) {
        sp.max_speed[j] = get_f64(&r, &ok);
    }
    static hf_bridge_track_t t; /* 1 kB, as in hf_ctlapp_rx */
    memset(&t, 0, sizeof t);
    t.n = get_u32(&r, &ok);
    t.start = get_u32(&r, &ok);
    t.accept_radius_m = get_f64(&r, &ok);
    for (uint32_t i = 0; i < HF_GUID_MAX_WP; ++i) {
        t.north_m[i] = get_f64(&r, &ok);
        t.east_m[i] = get_f64(&r, &ok);
        t.heading_rad[i] = get_f64(&r, &ok);
        t.depth_m[i] = get_f64(&r, &ok);
        t.speed_m_s[i] = get_f64(&r, &ok);
    }
    if (!ok || r.at != r.n) {
        return -EBADMSG;
    }
    const double age_s = (double)(now_us - saved_us) * 1e-6;
    if (!(age_s >= -1.0 && age_s <= HF_CTLAPP_STATE_MAX_AGE_S)) {
        return -ESTALE;
    }
    (void)gen;
    /* the content checks of the messages themselves (what a set point or a track may be) */
    bool content = true;
    if (mode == (int32_t)HF_BRIDGE_MODE_DP) {
        const bool both = hf_isfinite(sp.pos_ned_m[0]) && hf_isfinite(sp.pos_ned_m[1]);
        const bool none = isnan((double)sp.pos_ned_m[0]) && isnan((double)sp.pos_ned_m[1]);
        content = (both || none) &&
                  (isnan((double)sp.heading_rad) ||
                   (hf_isfinite(sp.heading_rad) && hf_fabs(sp.heading_rad) <= HF_PI + HF_R(1e-9)));
        content = content && (isnan((double)sp.depth_m) ||
                              (hf_isfinite(sp.depth_m) && sp.depth_m >= HF_R(0.0)));
        for (unsigned j = 0; j < HF_DOF; ++j) {
            content = content && !isinf((double)sp.max_speed[j]);
        }
    } else if (mode == (int32_t)HF_BRIDGE_MODE_TRACK) {
        content = t.n >= 1U && t.n <= HF_GUID_MAX_WP && t.start < t.n;
        for (uint32_t i = 0; content && i < t.n; ++i) {
            content = hf_isfinite(t.north_m[i]) && hf_isfinite(t.east_m[i]);
        }
    } else if (mode != (int32_t)HF_BRIDGE_MODE_IDLE) {
        content = false;
    }
    if (!content) {
        return -EBADMSG;
    }
    if (mode == (int32_t)HF_BRIDGE_MODE_IDLE) {
        return 1; /* no mission was in force */
    }
    /* The mission becomes the pending request: it is applied once the position is known, with
     * the operating-limit checks of any request (a target or a first waypoint farther than
     * max(10 L, 200 m) from where the vessel is now is refused). */
    if (mode == (int32_t)HF_BRIDGE_MODE_DP) {
        a->sp_req = sp;
        a->pending = PENDING_SET_POINT;
    } else {
        a->track = t;
        a->have_track = true;
        a->pending = PENDING_TRACK;
    }
    memcpy(a->restored_buf, buf, len);
    a->restored_len = len;
    a->restored = true;
    a->count.restored++;
    return 0;
}

bool hf_ctlapp_state_due(const hf_ctlapp_t *a, int64_t now_us)
{
    if (a == NULL) {
        return false;
    }
    return !a->state_saved || a->mission_gen != a->state_gen ||
           (double)(now_us - a->state_us) * 1e-6 >= HF_CTLAPP_STATE_REFRESH_S;
}

int hf_ctlapp_state_save(hf_ctlapp_t *a, const char *path, int64_t now_us)
{
    if (a == NULL || path == NULL || path[0] == '\0') {
        return -EINVAL;
    }
    uint8_t buf[sizeof a->restored_buf];
    const size_t n = hf_ctlapp_state_encode(a, now_us, buf, sizeof buf);
    if (n == 0U) {
        return -ENOSPC;
    }
    char tmp[4096];
    const int k = snprintf(tmp, sizeof tmp, "%s.tmp", path);
    if (k < 0 || (size_t)k >= sizeof tmp) {
        return -ENAMETOOLONG;
    }
    const int fd = open(tmp, O_WRONLY | O_CREAT | O_TRUNC, 0600);
    if (fd < 0) {
        return -errno;
    }
    const ssize_t w = write(fd, buf, n);
    const int werr = w < 0 ? errno : 0;
    if (close(fd) != 0 || w != (ssize_t)n) {
        (void)unlink(tmp);
        return werr != 0 ? -werr : -EIO;
    }
    /* rename() replaces the old file atomically: a reader sees the old record or the new one */
    if (rename(tmp, path) != 0) {
        const int e = errno;
        (void)unlink(tmp);
        return -e;
    }
    a->state_saved = true;
    a->state_gen = a->mission_gen;
    a->state_us = now_us;
    a->count.state_saves++;
    return 0;
}

int hf_ctlapp_state_load(hf_ctlapp_t *a, const char *path, int64_t now_us)
{
    if (a == NULL || path == NULL || path[0] == '\0') {
        return -EINVAL;
    }
    const int fd = open(path, O_RDONLY);
    if (fd < 0) {
        return -errno;
    }
    uint8_t buf[sizeof a->restored_buf + 1U];
    const ssize_t n = read(fd, buf, sizeof buf);
    (void)close(fd);
    if (n <= 0 || (size_t)n > sizeof a->restored_buf) {
        return -EBADMSG;
    }
    return hf_ctlapp_state_restore(a, buf, (size_t)n, now_us);
}

const char *hf_ctlapp_state_strerror(int code)
{
    switch (code) {
    case 0:
        return "mission restored (applied with the operating-limit checks once the position is "
               "known)";
    case 1:
        return "no mission was in force (IDLE)";
    case -ENOENT:
        return "no state file (first start)";
    case -EBADMSG:
        return "not a valid state record (format, checksum or content): ignored";
    case -EXDEV:
        return "the state record belongs to another vessel: ignored";
    case -ESTALE:
        return "the state record is older than HF_CTLAPP_STATE_MAX_AGE_S: ignored (the "
               "operator re-sends the mission)";
    default:
        return "cannot read the state file";
    }
}
