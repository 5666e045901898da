/// @file hf_thrmap.h
/// Thruster mapping: generalised thrusts (hf_cfgmat_t column order, as produced by the
/// allocators) -> per-thruster command: signed thrust, azimuth / rudder angle, shaft speed.
///
///  - Shaft speed from the bollard-pull law thrust = k n |n| ([DP-tanker] eq. 24-25, K):
///    n = sign(F) sqrt(|F| / k), rev/s.
///  - Azimuth: angle = atan2(fy, fx) ([DP-tanker] eq. 18), thrust = |(fx, fy)|. Where the thruster
///    can reverse (max_rev_N > 0) and the wanted direction is more than 90 deg from the current
///    angle, it is commanded at angle + pi with negative thrust instead of slewing through more
///    than 90 deg (the paper blames a 180 deg slew, pushing sideways meanwhile, for transients).
///    Reversal is only chosen when the reverse rating covers the thrust (|F| <= max_rev_N).
///  - Main propeller with rudder: forward thrust = |(fx, fy)| at rudder angle atan2(fy, fx)
///    clamped to the rudder limits; astern (fx < 0 along the shaft): thrust -|fx| with the
///    rudder amidships (a rudder gives no useful side force astern).
///  - Tunnel / fixed: thrust = f along the fixed axis, angle = 0.
/// Every command is finite and within the thruster's limits; clamping is flagged and counted.
/// Angles are in the thruster's command frame: body-frame thrust angle = direction_rad + angle.
///
/// Rate limiting (hf_thrlim_t, applied by the controller after the mapping and the depth loop):
/// as a DP / ROV drive interface does, each thruster's commanded shaft speed moves at most
/// speed_rate_rps_s * dt per tick from its previous command, its azimuth / rudder angle at most
/// angle_rate_rad_s * dt (a full-rotation azimuth along the shorter way round, a sector azimuth
/// or a rudder straight across its range, so the angle never leaves its limits). The thrust of
/// a limited command is that of the limited speed, k n |n|, so thrust_N and speed_rps agree.
/// A thruster that is not ready is commanded zero at once (it has failed or been withdrawn; its
/// drive is not followed) and its next command ramps from zero speed; the others ramp.
/// hf_thrmap_generalised gives the generalised thrusts and tau of the commands actually sent.
#ifndef HF_THRMAP_H
#define HF_THRMAP_H

#include "hf_geometry.h"
#include "hf_types.h"
#include "hf_vessel.h"

#ifdef __cplusplus
extern "C" {
#endif

/// Command flags (hf_thr_cmd_t.flags and the OR of all in hf_thrmap_output_t.flags).
#define HF_TM_FLAG_CLAMPED   (1U << 0) ///< thrust magnitude limited to the rating
#define HF_TM_FLAG_ANGLE_LIM (1U << 1) ///< angle limited (rudder limit or azimuth sector)
#define HF_TM_FLAG_REVERSED  (1U << 2) ///< azimuth reversed instead of a > 90 deg slew
#define HF_TM_FLAG_BAD_INPUT (1U << 3) ///< non-finite force or angle in: zero thrust commanded
#define HF_TM_FLAG_ASTERN    (1U << 4) ///< main propeller astern, rudder amidships
#define HF_TM_FLAG_OFF       (1U << 5) ///< thruster has no column (vertical): zero command
#define HF_TM_FLAG_RATE_LIM  (1U << 6) ///< speed or angle held back by its rate limit

/// One thruster's command.
typedef struct {
    hf_real_t thrust_N;  ///< signed thrust along the shaft, N (negative = reverse / astern)
    hf_real_t angle_rad; ///< azimuth or rudder angle in the command frame, rad (0 for tunnels)
    hf_real_t speed_rps; ///< shaft speed, rev/s, sign of thrust_N
    uint32_t flags;      ///< HF_TM_FLAG_*
} hf_thr_cmd_t;

/// Commands of all thrusters, indexed like hf_vessel_t.thr.
typedef struct {
    uint32_t n;
    hf_thr_cmd_t cmd[HF_MAX_THRUSTERS];
    uint32_t flags; ///< OR of the per-thruster flags
} hf_thrmap_output_t;

/// Counters, cleared by hf_thrmap_reset.
typedef struct {
    uint32_t steps;
    uint32_t clamped;
    uint32_t reversed;
    uint32_t bad_input;
} hf_thrmap_counters_t;

/// Mapping state (caller-owned).
typedef struct {
    hf_cfgmat_t T; ///< column map (which columns belong to whom)
    uint32_t n_thr;
    hf_thruster_cfg_t thr[HF_MAX_THRUSTERS]; ///< copy of the thruster configuration
    hf_thrmap_counters_t err;
    hf_thr_mask_t fixed;                         ///< azimuths used at a fixed angle
    hf_real_t fixed_angle_rad[HF_MAX_THRUSTERS]; ///< their angle (command frame), rad
} hf_thrmap_t;

/// Initialise from the vessel. Returns HF_E_ARG on NULL, HF_E_RANGE when a thruster has
/// k_thrust_N_s2 <= 0, max_fwd_N <= 0, max_rev_N < 0, non-finite values or angle_min_rad >
/// angle_max_rad; errors of hf_cfgmat_build. Cost O(n_thrusters).
hf_status_t hf_thrmap_init(hf_thrmap_t *self, const hf_vessel_t *vessel);

/// Clear the counters (fixed angles stay: hf_thrmap_release_angle).
void hf_thrmap_reset(hf_thrmap_t *self);

/// Map azimuth idx at the fixed angle angle_rad (command frame, finite) from now on: thrust =
/// the component of its (fx, fy) along direction_rad + angle_rad, signed, clamped into
/// [-max_rev_N, max_fwd_N]; angle = angle_rad (a stuck azimuth, docs/minpower.md). HF_E_ARG for
/// NULL, a bad index or a thruster that is not an azimuth, HF_E_RANGE for a non-finite angle.
hf_status_t hf_thrmap_set_fixed_angle(hf_thrmap_t *self, uint32_t idx, hf_real_t angle_rad);

/// Map azimuth idx freely again. HF_E_ARG for NULL or a bad index.
hf_status_t hf_thrmap_release_angle(hf_thrmap_t *self, uint32_t idx);

/// Map generalised thrusts f (N, hf_cfgmat_t column order, T.m entries) to commands.
/// angle_now_rad[i]: the current (measured or last commanded) angle of thruster i in its command
/// frame, used to choose reversal over a > 90 deg slew; NULL means all zero; a non-finite entry
/// is treated as 0. A non-finite force gives zero thrust for that thruster (angle held).
/// Never fails; every output is finite and within limits. Cost O(n_thrusters), one atan2 and
/// one sqrt per azimuth.
void hf_thrmap_step(hf_thrmap_t *self, const hf_real_t f[HF_MAX_GEN],
                    const hf_real_t angle_now_rad[HF_MAX_THRUSTERS], hf_thrmap_output_t *out);

/// Map one thruster: fx, fy are its generalised thrusts (fy ignored for tunnel/fixed, whose
/// fx is the axial thrust). Same rules as hf_thrmap_step.
void hf_thrmap_one(const hf_thruster_cfg_t *cfg, hf_real_t fx_N, hf_real_t fy_N,
                   hf_real_t angle_now_rad, hf_thr_cmd_t *cmd);

/// Shaft speed for a thrust: n = sign(F) sqrt(|F| / k), rev/s. k <= 0 or non-finite input
/// gives 0.
hf_real_t hf_thrmap_speed_rps(hf_real_t thrust_N, hf_real_t k_thrust_N_s2);

/// Thrust for a shaft speed: k n |n|, N (inverse of hf_thrmap_speed_rps). Non-finite gives 0.
hf_real_t hf_thrmap_thrust_N(hf_real_t speed_rps, hf_real_t k_thrust_N_s2);

/// Command rate limiter state (caller-owned): the previous command of every thruster.
typedef struct {
    uint32_t n_thr;
    hf_thruster_cfg_t thr[HF_MAX_THRUSTERS];    ///< copy of the thruster configuration
    hf_real_t dn_max_rps[HF_MAX_THRUSTERS];     ///< speed_rate_rps_s * dt, rev/s per tick
    hf_real_t da_max_rad[HF_MAX_THRUSTERS];     ///< angle_rate_rad_s * dt, rad per tick
    hf_real_t prev_speed_rps[HF_MAX_THRUSTERS]; ///< previous commanded shaft speed, rev/s
    hf_real_t prev_angle_rad[HF_MAX_THRUSTERS]; ///< previous commanded angle, rad
    uint32_t limited;    ///< thruster-ticks held back by a rate limit (cleared by reset)
    hf_thr_mask_t fixed; ///< azimuths at a fixed angle: their angle is not rate-limited
} hf_thrlim_t;

/// Initialise from the vessel and the tick period dt_s. HF_E_ARG on NULL, more than
/// HF_MAX_THRUSTERS thrusters or dt_s not finite and > 0; HF_E_RANGE when a thruster has
/// speed_rate_rps_s not finite and > 0, or (azimuth, rudder) angle_rate_rad_s not finite and
/// > 0, or a configuration hf_thrmap_init refuses. Then reset.
hf_status_t hf_thrlim_init(hf_thrlim_t *self, const hf_vessel_t *vessel, hf_real_t dt_s);

/// Previous commands to zero speed at angle 0 (clamped into each thruster's angle range);
/// the counter and the fixed mask cleared.
void hf_thrlim_reset(hf_thrlim_t *self);

/// Azimuths used at a fixed angle (bit i = thruster i): their commanded angle is the angle
/// they are stuck at, passed through without the slew limit (their speed is still limited).
/// NULL: no-op.
void hf_thrlim_set_fixed(hf_thrlim_t *self, hf_thr_mask_t fixed);

/// Limit the commands of out in place (out->n must equal the configured thruster count, else
/// nothing is done) and remember them. ready: thruster mask; a thruster not ready gets zero
/// thrust and speed at once, its angle held at the previous command. A non-finite target speed
/// or angle is treated as the previous one. A limited command gets HF_TM_FLAG_RATE_LIM (also
/// in out->flags). Deterministic; cost O(n_thrusters), no transcendental function.
void hf_thrlim_step(hf_thrlim_t *self, hf_thr_mask_t ready, hf_thrmap_output_t *out);

/// Generalised thrusts (T column order) and tau = T f (body frame, N, N, N m) of the commands
/// in out, through the mapping's configuration matrix: an azimuth or rudder column pair is
/// thrust_N (cos, sin)(direction_rad + angle_rad), a single column thrust_N. f or tau may be
/// NULL. Cost O(n_thrusters) plus one sin/cos per rotating thruster.
void hf_thrmap_generalised(const hf_thrmap_t *map, const hf_thrmap_output_t *out,
                           hf_real_t f[HF_MAX_GEN], hf_real_t tau[HF_DOF]);

#ifdef __cplusplus
}
#endif
#endif
