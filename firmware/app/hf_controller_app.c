/// @file hf_controller_app.c
/// hf-controller logic between the LCM bridge and the core (see hf_controller_app.h).
#include "hf_controller_app.h"

#include <errno.h>
#include <math.h>
#include <string.h>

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

static void refuse_sp(hf_ctlapp_t *a, const char *why)
{
    a->count.sp_refused++;
    a->refusal = why;
}

static void refuse_wp(hf_ctlapp_t *a, const char *why)
{
    a->count.wp_refused++;
    a->refusal = why;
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
            return;
        }
        if (m.dropped != 0) {
            a->count.meas_bad++;
        }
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
            refuse_sp(a, "set point: unknown or unsupported mode, or a non-finite / out-of-range "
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
            return;
        }
        if (s.mode == HF_BRIDGE_MODE_TRACK) {
            if (!a->have_track) {
                refuse_wp(a, "TRACK requested before any valid HF_WAYPOINTS");
                return;
            }
            a->pending = PENDING_TRACK;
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
        if (r != 0) {
            refuse_wp(a, "waypoints: bad count / start index or a non-finite / out-of-range "
                         "value");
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
    if (in->z_valid) {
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
        refuse_sp(a, "set point: farther from the present control-point position than the "
                     "operating limit max(10 L, 200 m)");
        return;
    }
    for (unsigned j = 0; j < HF_DOF; ++j) {
        const hf_real_t v = s->max_speed[j];
        if (hf_isfinite(v) && v > HF_R(0.0) && v > a->vessel.max_speed[j] * HF_R(1.000001)) {
            refuse_sp(a, "set point: speed limit above the vessel's max_speed");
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
            refuse_wp(a, "waypoints: a waypoint farther from the previous one (the first: from "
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
        refuse_wp(a, "waypoints: refused by the guidance");
        return;
    }
    a->have_target = false;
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
    const double nan = NAN;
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
}

void hf_ctlapp_tick(hf_ctlapp_t *a, const hf_ctlapp_tick_in_t *ti, holdfast_thruster_command_t *cmd,
                    holdfast_controller_status_t *st)
{
    a->count.ticks++;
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
            const int64_t want = (a->meas.seq - a->prev_seq) * a->dt_us;
            const int64_t got = a->meas.sim_time_us - a->prev_sim_us;
            if (got - want > 1 || want - got > 1) {
                a->count.period_mismatch++;
            }
        }
    }
    if (fresh) {
        a->prev_seq = a->meas.seq;
        a->prev_sim_us = a->meas.sim_time_us;
    }

    /* Input of this tick: the newest measurement, fused once; readiness and angles. */
    hf_controller_input_t in;
    hf_bridge_make_input(fresh ? &a->meas : NULL, a->have_fb ? &a->fb : NULL, a->vessel.n_thrusters,
                         ti->now_us, &in);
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
        resolve_pending(a, &in);
        if (a->mode != HF_BRIDGE_MODE_IDLE) {
            hf_controller_step(&a->ctl, &in, &a->out);
            a->out_valid = true;
            ran = true;
            a->count.core_ticks++;
            const hf_ekf_meas_t em = a->out.st.est.meas;
            if (em == HF_EKF_MEAS_NAN || em == HF_EKF_MEAS_GATED) {
                a->count.meas_rejected++;
            }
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
    fill_status(a, ti, &in, fresh, ran, st);
}

void hf_ctlapp_stop_cmd(const hf_ctlapp_t *a, int64_t now_us, holdfast_thruster_command_t *cmd)
{
    hf_bridge_fill_zero_cmd(a->vessel.n_thrusters, a->angle_cmd, HF_BRIDGE_MODE_IDLE, -1,
                            a->have_meas ? a->meas.sim_time_us : -1, now_us, cmd);
}
