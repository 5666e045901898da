/// @file test_msgs.h
/// Encoders of holdfast messages for the controller-app tests (header-only, test use).
#ifndef HF_TEST_MSGS_H
#define HF_TEST_MSGS_H

#include <math.h>
#include <stdint.h>
#include <string.h>

#include "holdfast_measurement_t.h"
#include "holdfast_setpoint_t.h"
#include "holdfast_thruster_feedback_t.h"
#include "holdfast_waypoints_t.h"

#define TM_BUF 2048

#define TM_VALID_PH (HOLDFAST_MEASUREMENT_T_VALID_POS | HOLDFAST_MEASUREMENT_T_VALID_HEADING)

/// A measurement of pose (x, y, psi) at seq * period_us; valid / fresh bit sets; other channels
/// absent (NaN, bits clear) except the depth (valid and fresh when depth_m is finite).
static inline int tm_meas(uint8_t *buf, int64_t seq, int64_t period_us, double x, double y,
                          double psi, double depth_m, int32_t valid, int32_t fresh)
{
    holdfast_measurement_t m;
    memset(&m, 0, sizeof(m));
    m.timestamp_us = 1;
    m.sim_time_us = seq * period_us;
    m.seq = seq;
    m.pos_ned_m[0] = x;
    m.pos_ned_m[1] = y;
    m.heading_rad = psi;
    m.vel_body_m_s[0] = m.vel_body_m_s[1] = NAN;
    m.yaw_rate_rad_s = NAN;
    m.depth_m = depth_m;
    m.wind_speed_m_s = m.wind_from_body_rad = NAN;
    m.valid = valid | (isfinite(depth_m) ? HOLDFAST_MEASUREMENT_T_VALID_DEPTH : 0);
    m.fresh = fresh | (isfinite(depth_m) ? HOLDFAST_MEASUREMENT_T_VALID_DEPTH : 0);
    return holdfast_measurement_t_encode(buf, 0, TM_BUF, &m);
}

/// Feedback for n thrusters with the given fault flags (NULL = none), angles 0.
static inline int tm_feedback(uint8_t *buf, int32_t n, const int32_t *flags)
{
    holdfast_thruster_feedback_t f;
    memset(&f, 0, sizeof(f));
    f.n_thrusters = n;
    for (int32_t i = 0; i < n; ++i) {
        f.fault_flags[i] = flags != NULL ? flags[i] : 0;
    }
    return holdfast_thruster_feedback_t_encode(buf, 0, TM_BUF, &f);
}

/// A set point (mode, target, heading, depth); speed limits NaN (the vessel's).
static inline int tm_setpoint(uint8_t *buf, int8_t mode, double x, double y, double psi,
                              double depth_m)
{
    holdfast_setpoint_t s;
    memset(&s, 0, sizeof(s));
    s.mode = mode;
    s.pos_ned_m[0] = x;
    s.pos_ned_m[1] = y;
    s.heading_rad = psi;
    s.depth_m = depth_m;
    s.max_speed[0] = s.max_speed[1] = s.max_speed[2] = NAN;
    return holdfast_setpoint_t_encode(buf, 0, TM_BUF, &s);
}

/// A waypoint list with n_waypoints = n of which the first `given` are (north[i], east[i]) (the
/// rest zero), headings NaN (along the leg), depth NaN.
static inline int tm_waypoints_n(uint8_t *buf, int32_t n, int32_t given, const double *north,
                                 const double *east)
{
    static holdfast_waypoints_t w;
    memset(&w, 0, sizeof(w));
    w.n_waypoints = n;
    w.start_index = 0;
    for (int32_t i = 0; i < HOLDFAST_WAYPOINTS_T_MAX_WAYPOINTS; ++i) {
        const int used = i < n && i < given;
        w.north_m[i] = used ? north[i] : 0.0;
        w.east_m[i] = used ? east[i] : 0.0;
        w.heading_rad[i] = NAN;
        w.depth_m[i] = NAN;
        w.speed_m_s[i] = NAN;
    }
    w.accept_radius_m = 1.0;
    return holdfast_waypoints_t_encode(buf, 0, TM_BUF, &w);
}

/// A waypoint list of the n points (north[i], east[i]).
static inline int tm_waypoints(uint8_t *buf, int32_t n, const double *north, const double *east)
{
    return tm_waypoints_n(buf, n, n, north, east);
}

#endif
