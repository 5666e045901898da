/// @file hf_lcm_bridge.c
/// LCM bridge: codec and transport (see hf_lcm_bridge.h).
#include "hf_lcm_bridge.h"

#include <errno.h>
#include <limits.h>
#include <math.h>
#include <poll.h>
#include <stdlib.h>
#include <string.h>

#include "hf_lcm_channels.h"

/// pi plus a little: headings are accepted in [-pi, pi] up to rounding of the sender.
#define HEADING_LIMIT_RAD (3.14159265358979323846 + 1e-9)

static const char *const k_rx_channel[HF_BRIDGE_RX_COUNT] = {
    HF_LCM_CHAN_MEAS, HF_LCM_CHAN_FEEDBACK, HF_LCM_CHAN_SETPOINT, HF_LCM_CHAN_WAYPOINTS};

static bool finite(double v)
{
    return isfinite(v) != 0;
}

/// NaN or a finite heading within [-pi, pi].
static bool heading_ok(double v)
{
    return isnan(v) || (finite(v) && fabs(v) <= HEADING_LIMIT_RAD);
}

/// NaN or a finite depth >= 0.
static bool depth_ok(double v)
{
    return isnan(v) || (finite(v) && v >= 0.0);
}

static int len_ok(const void *buf, size_t len)
{
    return buf != NULL && len > 0U && len <= (size_t)INT_MAX;
}

/* ---- codec ------------------------------------------------------------------------------- */

int hf_bridge_decode_meas(const void *buf, size_t len, hf_bridge_meas_t *out)
{
    if (out == NULL) {
        return -EINVAL;
    }
    memset(out, 0, sizeof(*out));
    holdfast_measurement_t m;
    if (!len_ok(buf, len) || holdfast_measurement_t_decode(buf, 0, (int)len, &m) != (int)len) {
        return -EBADMSG;
    }
    if (m.seq < 0 || m.sim_time_us < 0 || m.timestamp_us < 0) {
        return -EBADMSG;
    }
    out->timestamp_us = m.timestamp_us;
    out->sim_time_us = m.sim_time_us;
    out->seq = m.seq;
    const int32_t valid = m.valid;
    /* Channels flagged valid must carry finite values; those that do not are dropped. */
    const bool pos_fin = finite(m.pos_ned_m[0]) && finite(m.pos_ned_m[1]);
    const bool hdg_fin = finite(m.heading_rad);
    const bool vel_fin = finite(m.vel_body_m_s[0]) && finite(m.vel_body_m_s[1]);
    const bool wind_fin = finite(m.wind_speed_m_s) && finite(m.wind_from_body_rad);
    const struct {
        int32_t bit;
        bool fin;
    } ch[] = {{HOLDFAST_MEASUREMENT_T_VALID_POS, pos_fin},
              {HOLDFAST_MEASUREMENT_T_VALID_HEADING, hdg_fin},
              {HOLDFAST_MEASUREMENT_T_VALID_VEL, vel_fin},
              {HOLDFAST_MEASUREMENT_T_VALID_YAW_RATE, finite(m.yaw_rate_rad_s)},
              {HOLDFAST_MEASUREMENT_T_VALID_DEPTH, finite(m.depth_m)},
              {HOLDFAST_MEASUREMENT_T_VALID_WIND, wind_fin}};
    for (size_t i = 0; i < sizeof(ch) / sizeof(ch[0]); ++i) {
        if ((valid & ch[i].bit) != 0 && !ch[i].fin) {
            out->dropped |= ch[i].bit;
        }
    }
    /* Finite but physically impossible: dropped too (counted apart). */
    const double pmax = HF_BRIDGE_MEAS_MAX_POS_M, vmax = HF_BRIDGE_MEAS_MAX_VEL_M_S;
    const struct {
        int32_t bit;
        bool in;
    } rg[] = {{HOLDFAST_MEASUREMENT_T_VALID_POS,
               fabs(m.pos_ned_m[0]) <= pmax && fabs(m.pos_ned_m[1]) <= pmax},
              {HOLDFAST_MEASUREMENT_T_VALID_HEADING,
               fabs(m.heading_rad) <= HF_BRIDGE_MEAS_MAX_HEADING_RAD},
              {HOLDFAST_MEASUREMENT_T_VALID_VEL,
               fabs(m.vel_body_m_s[0]) <= vmax && fabs(m.vel_body_m_s[1]) <= vmax},
              {HOLDFAST_MEASUREMENT_T_VALID_YAW_RATE,
               fabs(m.yaw_rate_rad_s) <= HF_BRIDGE_MEAS_MAX_YAW_RATE_RAD_S},
              {HOLDFAST_MEASUREMENT_T_VALID_DEPTH,
               m.depth_m >= HF_BRIDGE_MEAS_MIN_DEPTH_M && m.depth_m <= HF_BRIDGE_MEAS_MAX_DEPTH_M},
              {HOLDFAST_MEASUREMENT_T_VALID_WIND,
               m.wind_speed_m_s >= 0.0 && m.wind_speed_m_s <= HF_BRIDGE_MEAS_MAX_WIND_M_S &&
                   fabs(m.wind_from_body_rad) <= HEADING_LIMIT_RAD}};
    for (size_t i = 0; i < sizeof(rg) / sizeof(rg[0]); ++i) {
        if ((valid & rg[i].bit) != 0 && (out->dropped & rg[i].bit) == 0 && !rg[i].in) {
            out->out_of_range |= rg[i].bit;
        }
    }
    const int32_t pos = HOLDFAST_MEASUREMENT_T_VALID_POS,
                  hdg = HOLDFAST_MEASUREMENT_T_VALID_HEADING;
    const int32_t ok = valid & ~out->dropped & ~out->out_of_range;
    out->z_valid = (ok & pos) != 0 && (ok & hdg) != 0 && (m.fresh & pos) != 0;
    if (out->z_valid) {
        out->z[0] = (hf_real_t)m.pos_ned_m[0];
        out->z[1] = (hf_real_t)m.pos_ned_m[1];
        out->z[2] = (hf_real_t)m.heading_rad;
    }
    out->heading_valid = (ok & hdg) != 0 && (m.fresh & hdg) != 0;
    out->heading_rad = out->heading_valid ? (hf_real_t)m.heading_rad : (hf_real_t)0.0;
    const int32_t vb = HOLDFAST_MEASUREMENT_T_VALID_VEL, rb = HOLDFAST_MEASUREMENT_T_VALID_YAW_RATE;
    out->vel_valid = (ok & vb) != 0 && (m.fresh & vb) != 0;
    out->vel_body_m_s[0] = out->vel_valid ? (hf_real_t)m.vel_body_m_s[0] : (hf_real_t)0.0;
    out->vel_body_m_s[1] = out->vel_valid ? (hf_real_t)m.vel_body_m_s[1] : (hf_real_t)0.0;
    out->yaw_rate_valid = (ok & rb) != 0 && (m.fresh & rb) != 0;
    out->yaw_rate_rad_s = out->yaw_rate_valid ? (hf_real_t)m.yaw_rate_rad_s : (hf_real_t)0.0;
    /* the depth filter is an alpha-beta tracker: a repeated sample would read as zero rate */
    out->depth_valid = (ok & HOLDFAST_MEASUREMENT_T_VALID_DEPTH) != 0 &&
                       (m.fresh & HOLDFAST_MEASUREMENT_T_VALID_DEPTH) != 0;
    if (out->depth_valid) {
        out->depth_m = (hf_real_t)m.depth_m;
    }
    return 0;
}

int hf_bridge_decode_feedback(const void *buf, size_t len, uint32_t n_thr, hf_bridge_fb_t *out)
{
    if (out == NULL || n_thr > HF_MAX_THRUSTERS) {
        return -EINVAL;
    }
    memset(out, 0, sizeof(*out));
    holdfast_thruster_feedback_t f;
    if (!len_ok(buf, len) ||
        holdfast_thruster_feedback_t_decode(buf, 0, (int)len, &f) != (int)len) {
        return -EBADMSG;
    }
    if (f.n_thrusters < 0 || (uint32_t)f.n_thrusters != n_thr) {
        return -EINVAL;
    }
    out->sim_time_us = f.sim_time_us;
    out->angles_valid = true;
    const int32_t dead =
        HOLDFAST_THRUSTER_FEEDBACK_T_FAULT_FAILED | HOLDFAST_THRUSTER_FEEDBACK_T_FAULT_POWER_LOST;
    for (uint32_t i = 0; i < n_thr; ++i) {
        out->fault_flags[i] = f.fault_flags[i];
        if ((f.fault_flags[i] & dead) == 0) {
            out->ready |= (hf_mask_t)1U << i;
        }
        if (!finite(f.angle_rad[i]) || !finite(f.rpm[i]) || !finite(f.thrust_N[i])) {
            out->nonfinite = true;
        }
        if ((f.fault_flags[i] & HOLDFAST_THRUSTER_FEEDBACK_T_FAULT_FEEDBACK_LOST) != 0) {
            out->angles_valid = false;
        }
        out->angle_rad[i] = (hf_real_t)f.angle_rad[i];
        out->rpm_raw[i] = (hf_real_t)f.rpm[i];
        out->angle_raw_rad[i] = (hf_real_t)f.angle_rad[i];
        out->thrust_raw_N[i] = (hf_real_t)f.thrust_N[i];
    }
    if (out->nonfinite) {
        out->angles_valid = false;
    }
    if (!out->angles_valid) {
        memset(out->angle_rad, 0, sizeof(out->angle_rad));
    }
    return 0;
}

void hf_bridge_make_input(const hf_bridge_meas_t *meas, const hf_bridge_fb_t *fb, uint32_t n_thr,
                          int64_t timestamp_us, hf_controller_input_t *in)
{
    memset(in, 0, sizeof(*in));
    in->timestamp_us = timestamp_us;
    if (n_thr > HF_MAX_THRUSTERS) {
        n_thr = HF_MAX_THRUSTERS;
    }
    const hf_mask_t all = n_thr >= 32U ? 0xffffffffU : (((hf_mask_t)1U << n_thr) - 1U);
    if (meas != NULL) {
        in->z_valid = meas->z_valid;
        in->depth_valid = meas->depth_valid;
        for (unsigned j = 0; j < HF_DOF; ++j) {
            in->z[j] = meas->z_valid ? meas->z[j] : (hf_real_t)0.0;
        }
        in->depth_m = meas->depth_valid ? meas->depth_m : (hf_real_t)0.0;
        in->heading_valid = meas->heading_valid && !meas->z_valid;
        in->heading_rad = in->heading_valid ? meas->heading_rad : (hf_real_t)0.0;
        in->vel_valid = meas->vel_valid;
        in->vel_body_m_s[0] = in->vel_valid ? meas->vel_body_m_s[0] : (hf_real_t)0.0;
        in->vel_body_m_s[1] = in->vel_valid ? meas->vel_body_m_s[1] : (hf_real_t)0.0;
        in->yaw_rate_valid = meas->yaw_rate_valid;
        in->yaw_rate_rad_s = in->yaw_rate_valid ? meas->yaw_rate_rad_s : (hf_real_t)0.0;
    }
    in->ready = fb != NULL ? (fb->ready & all) : all;
    in->angles_valid = fb != NULL && fb->angles_valid;
    for (uint32_t i = 0; i < HF_MAX_THRUSTERS; ++i) {
        in->angle_rad[i] = (in->angles_valid && i < n_thr) ? fb->angle_rad[i] : (hf_real_t)0.0;
    }
}

int hf_bridge_decode_setpoint(const void *buf, size_t len, hf_bridge_setpoint_t *out)
{
    if (out == NULL) {
        return -EINVAL;
    }
    memset(out, 0, sizeof(*out));
    holdfast_setpoint_t s;
    if (!len_ok(buf, len) || holdfast_setpoint_t_decode(buf, 0, (int)len, &s) != (int)len) {
        return -EBADMSG;
    }
    if (s.mode != HOLDFAST_SETPOINT_T_MODE_IDLE && s.mode != HOLDFAST_SETPOINT_T_MODE_DP &&
        s.mode != HOLDFAST_SETPOINT_T_MODE_TRACK) {
        return -EINVAL;
    }
    const bool pos_keep = isnan(s.pos_ned_m[0]) && isnan(s.pos_ned_m[1]);
    const bool pos_set = finite(s.pos_ned_m[0]) && finite(s.pos_ned_m[1]);
    if (!(pos_keep || pos_set) || !heading_ok(s.heading_rad) || !depth_ok(s.depth_m)) {
        return -EINVAL;
    }
    for (unsigned j = 0; j < HF_DOF; ++j) {
        if (isinf(s.max_speed[j])) {
            return -EINVAL;
        }
        out->max_speed[j] = (hf_real_t)s.max_speed[j];
    }
    out->mode = (hf_bridge_mode_t)s.mode;
    out->pos_ned_m[0] = (hf_real_t)s.pos_ned_m[0];
    out->pos_ned_m[1] = (hf_real_t)s.pos_ned_m[1];
    out->heading_rad = (hf_real_t)s.heading_rad;
    out->depth_m = (hf_real_t)s.depth_m;
    return 0;
}

int hf_bridge_decode_waypoints(const void *buf, size_t len, hf_bridge_track_t *out)
{
    if (out == NULL) {
        return -EINVAL;
    }
    memset(out, 0, sizeof(*out));
    /* static: 1.3 kB, kept off the stack of the loop (the bridge is single-threaded) */
    static holdfast_waypoints_t w;
    if (!len_ok(buf, len) || holdfast_waypoints_t_decode(buf, 0, (int)len, &w) != (int)len) {
        return -EBADMSG;
    }
    if (w.n_waypoints > HOLDFAST_WAYPOINTS_T_MAX_WAYPOINTS) {
        return -E2BIG;
    }
    if (w.n_waypoints < 1 || w.start_index < 0 || w.start_index >= w.n_waypoints) {
        return -EINVAL;
    }
    if (!(isnan(w.accept_radius_m) || (finite(w.accept_radius_m) && w.accept_radius_m > 0.0))) {
        return -EINVAL;
    }
    const uint32_t n = (uint32_t)w.n_waypoints;
    for (uint32_t i = 0; i < n; ++i) {
        if (!finite(w.north_m[i]) || !finite(w.east_m[i]) || !heading_ok(w.heading_rad[i]) ||
            !depth_ok(w.depth_m[i]) || isinf(w.speed_m_s[i])) {
            return -EINVAL;
        }
        out->north_m[i] = (hf_real_t)w.north_m[i];
        out->east_m[i] = (hf_real_t)w.east_m[i];
        out->heading_rad[i] = (hf_real_t)w.heading_rad[i];
        out->depth_m[i] = (hf_real_t)w.depth_m[i];
        out->speed_m_s[i] = (hf_real_t)w.speed_m_s[i];
    }
    out->n = n;
    out->start = (uint32_t)w.start_index;
    out->accept_radius_m = (hf_real_t)w.accept_radius_m;
    return 0;
}

/* The common part of every command: zeroed, header filled, n clamped to the capacity (returned). */
static uint32_t cmd_header(uint32_t n, hf_bridge_mode_t mode, int64_t seq, int64_t meas_sim_time_us,
                           int64_t timestamp_us, holdfast_thruster_command_t *msg)
{
    memset(msg, 0, sizeof(*msg));
    if (n > HF_MAX_THRUSTERS) {
        n = HF_MAX_THRUSTERS;
    }
    msg->timestamp_us = timestamp_us;
    msg->meas_sim_time_us = meas_sim_time_us;
    msg->seq = seq;
    msg->n_thrusters = (int32_t)n;
    msg->mode = (int8_t)mode;
    return n;
}

void hf_bridge_fill_cmd(const hf_thrmap_output_t *thr, uint32_t n, hf_mask_t enabled,
                        hf_bridge_mode_t mode, int64_t seq, int64_t meas_sim_time_us,
                        int64_t timestamp_us, holdfast_thruster_command_t *msg)
{
    n = cmd_header(n, mode, seq, meas_sim_time_us, timestamp_us, msg);
    for (uint32_t i = 0; i < n; ++i) {
        msg->thrust_N[i] = (double)thr->cmd[i].thrust_N;
        msg->rpm[i] = 60.0 * (double)thr->cmd[i].speed_rps;
        msg->angle_rad[i] = (double)thr->cmd[i].angle_rad;
    }
    const hf_mask_t all = n >= 32U ? 0xffffffffU : (((hf_mask_t)1U << n) - 1U);
    msg->enabled_mask = (int32_t)(enabled & all);
}

void hf_bridge_fill_zero_cmd(uint32_t n, const hf_real_t angle_rad[HF_MAX_THRUSTERS],
                             hf_bridge_mode_t mode, int64_t seq, int64_t meas_sim_time_us,
                             int64_t timestamp_us, holdfast_thruster_command_t *msg)
{
    n = cmd_header(n, mode, seq, meas_sim_time_us, timestamp_us, msg);
    for (uint32_t i = 0; i < n; ++i) {
        const double a = angle_rad != NULL ? (double)angle_rad[i] : 0.0;
        msg->angle_rad[i] = finite(a) ? a : 0.0;
    }
}

/* ---- transport --------------------------------------------------------------------------- */

const char *hf_lcm_bridge_url(const char *cli_url)
{
    if (cli_url != NULL && cli_url[0] != '\0') {
        return cli_url;
    }
    const char *env = getenv("LCM_DEFAULT_URL");
    if (env != NULL && env[0] != '\0') {
        return env;
    }
    return HF_LCM_DEFAULT_URL;
}

static void rx_stub(const lcm_recv_buf_t *rbuf, const char *channel, void *user)
{
    const hf_bridge_sub_ctx_t *c = (const hf_bridge_sub_ctx_t *)user;
    /* LCM subscribes by an anchored regex, which also matches the name with a trailing newline:
     * only the exact channel name is delivered. */
    if (channel == NULL || strcmp(channel, k_rx_channel[c->chan]) != 0) {
        return;
    }
    c->bridge->rx(c->bridge->user, c->chan, rbuf->data, rbuf->data_size);
}

int hf_lcm_bridge_open(hf_lcm_bridge_t *b, const char *url, hf_bridge_rx_fn rx, void *user)
{
    if (b == NULL || rx == NULL) {
        return -EINVAL;
    }
    memset(b, 0, sizeof(*b));
    b->rx = rx;
    b->user = user;
    b->url = hf_lcm_bridge_url(url);
    b->lcm = lcm_create(b->url);
    if (b->lcm == NULL) {
        return -EIO;
    }
    for (int i = 0; i < HF_BRIDGE_RX_COUNT; ++i) {
        b->ctx[i].bridge = b;
        b->ctx[i].chan = (hf_bridge_rx_t)i;
        b->sub[i] = lcm_subscribe(b->lcm, k_rx_channel[i], rx_stub, &b->ctx[i]);
        if (b->sub[i] == NULL) {
            hf_lcm_bridge_close(b);
            return -ENOMEM;
        }
    }
    /* Fetching the descriptor starts udpm's receive thread now, not in the loop. */
    if (lcm_get_fileno(b->lcm) < 0) {
        hf_lcm_bridge_close(b);
        return -EIO;
    }
    return 0;
}

void hf_lcm_bridge_close(hf_lcm_bridge_t *b)
{
    if (b == NULL || b->lcm == NULL) {
        return;
    }
    for (int i = 0; i < HF_BRIDGE_RX_COUNT; ++i) {
        if (b->sub[i] != NULL) {
            (void)lcm_unsubscribe(b->lcm, b->sub[i]);
            b->sub[i] = NULL;
        }
    }
    lcm_destroy(b->lcm);
    b->lcm = NULL;
}

int hf_lcm_bridge_handle(hf_lcm_bridge_t *b, int timeout_ms)
{
    struct pollfd p;
    p.fd = lcm_get_fileno(b->lcm);
    p.events = POLLIN;
    p.revents = 0;
    if (p.fd < 0) {
        return -EIO;
    }
    const int r = poll(&p, 1, timeout_ms < 0 ? 0 : timeout_ms);
    if (r < 0) {
        return errno == EINTR ? -EINTR : -EIO;
    }
    if (r == 0 || (p.revents & POLLIN) == 0) {
        return (p.revents & (POLLERR | POLLHUP | POLLNVAL)) != 0 ? -EIO : 0;
    }
    return lcm_handle(b->lcm) == 0 ? 1 : -EIO;
}

static int publish(hf_lcm_bridge_t *b, const char *chan, int n)
{
    if (n < 0) {
        b->publish_errors++;
        return -EMSGSIZE;
    }
    if (lcm_publish(b->lcm, chan, b->tx, (unsigned int)n) != 0) {
        b->publish_errors++;
        return -EIO;
    }
    return 0;
}

int hf_lcm_bridge_publish_cmd(hf_lcm_bridge_t *b, const holdfast_thruster_command_t *msg)
{
    return publish(b, HF_LCM_CHAN_CMD,
                   holdfast_thruster_command_t_encode(b->tx, 0, (int)sizeof(b->tx), msg));
}

int hf_lcm_bridge_publish_status(hf_lcm_bridge_t *b, const holdfast_controller_status_t *msg)
{
    return publish(b, HF_LCM_CHAN_STATUS,
                   holdfast_controller_status_t_encode(b->tx, 0, (int)sizeof(b->tx), msg));
}
