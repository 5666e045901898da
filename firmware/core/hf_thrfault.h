/// @file hf_thrfault.h
/// Thruster fault detection from the drives' feedback (docs/safety.md): a drive that announces
/// nothing but does not do what it is told is found from what it reports, against a model of
/// what it should report for the commands sent.
///
/// Per thruster and per tick (the commands of the previous tick, the newest feedback):
///   - expected thrust: the drive's own model (the plant's too): the shaft speed moves to the
///     commanded one at the drive's acceleration limit (speed_rate_rps_s), the thrust is a
///     first-order lag (time_const_s) of k n|n| within the rating; the model starts from the
///     first report (a drive still running down from an earlier command is not a fault);
///   - STOPPED: the expected |thrust| is above `active_frac` of the rating but the reported
///     thrust is below half the expected one and the reported shaft speed below half the
///     commanded one (a derated drive keeps its speed, a stuck command an old one);
///   - NOT_FOLLOWING: the reported thrust differs from the expected one by more than
///     `follow_frac` of the larger of the two and by more than `follow_min_frac` of the rating
///     (a derated, fouled, runaway or stuck-command drive); when the
///     STOPPED condition holds at that moment the fault is reported as STOPPED;
///   - STUCK_ANGLE (AZIMUTH, MAIN_RUDDER): the reported angle differs from the expected one (the
///     drive's slew toward the commands at its angle rate, from its first report) by more than
///     `angle_tol_rad` plus what the slew rate allows in two ticks and in the time since the
///     previous report (the feedback may be older than the command);
///   - FEEDBACK_FROZEN: every reported value (speed, angle, thrust) bit-identical since the
///     commanded thrust moved by more than `frozen_move_frac` of the rating, or its angle by
///     more than angle_tol_rad (a live drive always moves then).
/// A condition must hold for `persist_s` (plus one time constant for the thrust conditions: the
/// expected lag is a model, not the drive) before the fault is declared. Faults are latched
/// (hf_thrfault_clear forgets them); a thruster with a fault is removed from `ok`; one whose
/// only fault is STUCK_ANGLE is in `stuck_only` and is still judged for the other kinds while
/// it is commanded (a stuck azimuth used at its angle, docs/safety.md). Feedback that is
/// not new (no newer sample) is not judged; timers hold.
///
/// C99, no heap, no I/O; caller-owned state.
#ifndef HF_THRFAULT_H
#define HF_THRFAULT_H

#include "hf_types.h"
#include "hf_vessel.h"

#ifdef __cplusplus
extern "C" {
#endif

/// Fault kinds (bits of hf_thrfault_t.fault[i]).
enum {
    HF_THRFAULT_STOPPED = 1,        ///< no speed / thrust although commanded
    HF_THRFAULT_STUCK_ANGLE = 2,    ///< angle does not follow the command
    HF_THRFAULT_NOT_FOLLOWING = 4,  ///< thrust far from the expected first-order response
    HF_THRFAULT_FEEDBACK_FROZEN = 8 ///< feedback values do not change while the command does
};

/// Thresholds. hf_thrfault_config_default() fills them.
typedef struct {
    hf_real_t persist_s;        ///< a condition must hold this long, s (> 0); default 2 s
    hf_real_t active_frac;      ///< STOPPED: expected |thrust| above this fraction of rating
    hf_real_t follow_frac;      ///< NOT_FOLLOWING: |reported - expected| / max(|both|) above
    hf_real_t follow_min_frac;  ///< ... and |reported - expected| / rating above this
    hf_real_t angle_tol_rad;    ///< STUCK_ANGLE / FROZEN: angle tolerance, rad (> 0)
    hf_real_t frozen_move_frac; ///< FROZEN: command movement (fraction of rating) that must
                                ///< show in a live feedback
} hf_thrfault_config_t;

/// One tick's input.
typedef struct {
    /// Commanded thrust (N, within the rating) and angle (rad) sent in the previous tick;
    /// non-finite values are treated as zero.
    hf_real_t cmd_thrust_N[HF_MAX_THRUSTERS];
    hf_real_t cmd_angle_rad[HF_MAX_THRUSTERS];
    /// Reported shaft speed (rev/min), angle (rad), thrust (N); meaningful when fb_new.
    hf_real_t fb_rpm[HF_MAX_THRUSTERS];
    hf_real_t fb_angle_rad[HF_MAX_THRUSTERS];
    hf_real_t fb_thrust_N[HF_MAX_THRUSTERS];
    /// A new feedback sample arrived since the previous tick (false: nothing is judged).
    bool fb_new;
    /// Bit i: thruster i is commanded (ready and enabled); a thruster not commanded is only
    /// tracked (expected thrust decays to zero), its faults stay latched.
    hf_thr_mask_t active;
} hf_thrfault_input_t;

/// State (caller-owned).
typedef struct {
    hf_thrfault_config_t cfg;
    bool configured;
    uint32_t n_thr;
    hf_real_t dt_s;
    hf_real_t rating_N[HF_MAX_THRUSTERS]; ///< max(max_fwd_N, max_rev_N)
    hf_real_t rpm_max[HF_MAX_THRUSTERS];  ///< shaft speed at the rating, rev/min
    hf_real_t lag[HF_MAX_THRUSTERS];      ///< 1 - exp(-dt / time_const) (1 without a lag)
    hf_real_t settle_s[HF_MAX_THRUSTERS]; ///< one time constant (added to persist_s)
    hf_real_t slew_rad[HF_MAX_THRUSTERS]; ///< angle_rate * dt
    bool turns[HF_MAX_THRUSTERS];         ///< AZIMUTH or MAIN_RUDDER
    /* tracking */
    hf_real_t expected_N[HF_MAX_THRUSTERS];
    hf_real_t n_exp_rps[HF_MAX_THRUSTERS]; ///< expected shaft speed, rev/s
    hf_real_t k_N_s2[HF_MAX_THRUSTERS];    ///< thrust coefficient of the vessel file
    hf_real_t dn_rps[HF_MAX_THRUSTERS];    ///< speed_rate_rps_s * dt
    hf_real_t fwd_N[HF_MAX_THRUSTERS], rev_N[HF_MAX_THRUSTERS];
    bool seeded[HF_MAX_THRUSTERS];             ///< the model started from a report
    hf_real_t angle_exp_rad[HF_MAX_THRUSTERS]; ///< expected angle (slewing to the command)
    hf_real_t t_stop[HF_MAX_THRUSTERS], t_follow[HF_MAX_THRUSTERS], t_angle[HF_MAX_THRUSTERS];
    hf_real_t t_frozen[HF_MAX_THRUSTERS];
    hf_real_t last_fb[HF_MAX_THRUSTERS][3]; ///< previous reported rpm, angle, thrust
    hf_real_t cmd_at_change_N[HF_MAX_THRUSTERS];
    hf_real_t angle_at_change_rad[HF_MAX_THRUSTERS];
    bool have_fb;
    hf_real_t since_fb_s; ///< time since the previous new feedback (the timers' step)
    /* result */
    uint8_t fault[HF_MAX_THRUSTERS];      ///< HF_THRFAULT_* bits, latched
    hf_real_t detect_s[HF_MAX_THRUSTERS]; ///< time from the onset of the condition to detection
    hf_thr_mask_t ok;                     ///< thrusters without a latched fault
    /// Thrusters whose only latched fault is STUCK_ANGLE: an azimuth among them can still be
    /// used at the angle it reports (hf_controller_set_fixed_angle); while it is commanded its
    /// thrust and feedback are still judged (STOPPED, NOT_FOLLOWING, FEEDBACK_FROZEN), its angle
    /// no longer. A further fault takes it out of this mask.
    hf_thr_mask_t stuck_only;
    uint32_t n_detected; ///< faults declared since init
} hf_thrfault_t;

/// Defaults: persist 2 s, active 10 %, follow 50 % (at least 5 % of the rating), angle 5 deg,
/// frozen move 1 %.
/// HF_E_ARG on NULL.
hf_status_t hf_thrfault_config_default(hf_thrfault_config_t *cfg);

/// Set up for the vessel's thrusters and tick period dt_s (> 0). HF_E_ARG on NULL, a
/// non-finite or non-positive dt_s or threshold, HF_E_RANGE for more than HF_MAX_THRUSTERS.
hf_status_t hf_thrfault_init(hf_thrfault_t *self, const hf_vessel_t *v,
                             const hf_thrfault_config_t *cfg, hf_real_t dt_s);

/// Forget every fault and the tracking (every thruster ok). Safe on an uninitialised state
/// only after a successful init.
void hf_thrfault_reset(hf_thrfault_t *self);

/// Forget the fault of thruster i (its tracking restarts). Out-of-range i: nothing.
void hf_thrfault_clear(hf_thrfault_t *self, uint32_t i);

/// One tick. Returns the mask of thrusters without a latched fault (self->ok). Never fails;
/// before a successful init every thruster is reported ok.
hf_thr_mask_t hf_thrfault_step(hf_thrfault_t *self, const hf_thrfault_input_t *in);

#ifdef __cplusplus
}
#endif
#endif
