/// @file eva_modules.c
/// EVA drivers of the controller's modules on the shipped vessels: estimator (hf_ekf.h),
/// guidance (hf_guidance.h), allocation (hf_alloc.h: minimum power on the tanker, Walsh on the
/// ROV, over any demand and readiness), the configuration matrix (hf_geometry.h), the 3x3
/// linear algebra (hf_linalg.h), the fixed-point helpers (hf_fixed.h) and the name tables.
#include "eva_common.h"
#include "eva_vessels.h"
#include "hf_alloc.h"
#include "hf_ekf.h"
#include "hf_fixed.h"
#include "hf_geometry.h"
#include "hf_guidance.h"
#include "hf_linalg.h"
#include "hf_walsh.h"

#include <float.h>

void eva_hf_ekf_step(void);
void eva_hf_guid_step_dp(void);
void eva_hf_guid_step_track(void);
void eva_hf_guid_step_track_ticks(void);
void eva_hf_alloc_step_tanker(void);
void eva_hf_alloc_step_tanker_masks(void);
void eva_hf_alloc_step_rov(void);
void eva_hf_cfgmat(void);
void eva_hf_linalg(void);
void eva_hf_fixed(void);
void eva_hf_names(void);

static hf_ekf_t g_ekf;
static hf_guid_t g_guid;
static hf_alloc_t g_alloc;
static hf_alloc_output_t g_aout;
/* Results kept in globals, not volatiles: Eva reads a volatile back as any value. */
int64_t g_i64[8];
double g_f64[4];

/* eva-options eva_hf_ekf_step: -eva-split-return auto */
void eva_hf_ekf_step(void)
{
    const hf_vessel_t *v = EVA_BOOL() ? &eva_tanker : &eva_rov;
    hf_ekf_config_t cfg;
    if (hf_ekf_config_default(&cfg, v, HF_R(0.5)) != HF_OK || hf_ekf_init(&g_ekf, &cfg) != HF_OK) {
        return;
    }
    hf_ekf_input_t in;
    hf_ekf_output_t out;
    /*@ loop unroll 64; */ /* the driver fills every element (Eva sees them all) */
    for (int k = 0; k < 2; ++k) {
        in.z[0] = EVA_REAL(-EVA_POS_M, EVA_POS_M);
        in.z[1] = EVA_REAL(-EVA_POS_M, EVA_POS_M);
        in.z[2] = EVA_REAL(-EVA_ANGLE_RAD, EVA_ANGLE_RAD);
        in.z_valid = k == 0 ? true : EVA_BOOL();
        /*@ loop unroll 64; */ /* the driver fills every element (Eva sees them all) */
        for (unsigned j = 0; j < HF_DOF; ++j) {
            in.tau_prev[j] = EVA_REAL(-1e7, 1e7);
        }
        hf_ekf_step(&g_ekf, &in, &out);
    }
    hf_ekf_aux_t aux;
    aux.psi_rad = EVA_REAL(-EVA_ANGLE_RAD, EVA_ANGLE_RAD);
    aux.psi_valid = EVA_BOOL();
    aux.vel_m_s[0] = EVA_REAL(-EVA_SPEED_M_S, EVA_SPEED_M_S);
    aux.vel_m_s[1] = EVA_REAL(-EVA_SPEED_M_S, EVA_SPEED_M_S);
    aux.vel_valid = EVA_BOOL();
    aux.r_rad_s = EVA_REAL(-EVA_RATE_RAD_S, EVA_RATE_RAD_S);
    aux.r_valid = EVA_BOOL();
    hf_ekf_update_aux(&g_ekf, &aux, &out);
}

static bool guid_setup(void)
{
    hf_guid_config_t cfg;
    if (hf_guid_config_default(&cfg, &eva_rov, HF_R(0.1)) != HF_OK ||
        hf_guid_init(&g_guid, &cfg) != HF_OK) {
        return false;
    }
    const hf_real_t eta0[HF_DOF] = {EVA_REAL(-EVA_POS_M, EVA_POS_M),
                                    EVA_REAL(-EVA_POS_M, EVA_POS_M),
                                    EVA_REAL(-EVA_ANGLE_RAD, EVA_ANGLE_RAD)};
    hf_guid_reset(&g_guid, eta0, EVA_REAL(0.0, EVA_DEPTH_M));
    return true;
}

static void guid_input(hf_guid_input_t *in)
{
    in->eta[0] = EVA_REAL(-EVA_POS_M, EVA_POS_M);
    in->eta[1] = EVA_REAL(-EVA_POS_M, EVA_POS_M);
    in->eta[2] = EVA_REAL(-EVA_ANGLE_RAD, EVA_ANGLE_RAD);
    in->z_m = EVA_REAL(0.0, EVA_DEPTH_M);
}

/* Two ticks, each with any input. */
static void guid_tick(void)
{
    hf_guid_output_t out;
    hf_guid_input_t in;
    guid_input(&in);
    hf_guid_step(&g_guid, &in, &out);
    guid_input(&in);
    hf_guid_step(&g_guid, &in, &out);
}

/* Any number of ticks, each with any input: a loop that Eva does not unroll, so its fixpoint
 * holds after every tick. */
static void guid_ticks(void)
{
    hf_guid_output_t out;
    /* The leg counter's bound (< HF_GUID_MAX_WP, kept by hf_guid_step's test against n_wp) as
     * a widening threshold: a hint of where to widen to, which Eva then proves or not. */
    /*@ loop widen_hints g_guid.leg, (unsigned)(HF_GUID_MAX_WP - 1); */
    do {
        hf_guid_input_t in;
        guid_input(&in);
        hf_guid_step(&g_guid, &in, &out);
    } while (EVA_BOOL());
}

void eva_hf_guid_step_dp(void)
{
    if (!guid_setup()) {
        return;
    }
    const hf_real_t sp[HF_DOF] = {EVA_REAL(-EVA_POS_M, EVA_POS_M), EVA_REAL(-EVA_POS_M, EVA_POS_M),
                                  EVA_REAL(-EVA_ANGLE_RAD, EVA_ANGLE_RAD)};
    (void)hf_guid_set_point(&g_guid, sp);
    (void)hf_guid_set_depth(&g_guid, EVA_REAL(0.0, EVA_DEPTH_M));
    guid_ticks();
}

static bool guid_track_setup(void)
{
    if (!guid_setup()) {
        return false;
    }
    hf_waypoint_t wp[HF_GUID_MAX_WP];
    /*@ loop unroll 64; */ /* the driver fills every element (Eva sees them all) */
    for (uint32_t i = 0; i < HF_GUID_MAX_WP; ++i) {
        wp[i].x_m = EVA_REAL(-EVA_POS_M, EVA_POS_M);
        wp[i].y_m = EVA_REAL(-EVA_POS_M, EVA_POS_M);
        wp[i].psi_rad = EVA_REAL(-EVA_ANGLE_RAD, EVA_ANGLE_RAD);
        wp[i].z_m = EVA_REAL(0.0, EVA_DEPTH_M);
        wp[i].speed_m_s = EVA_REAL(0.0, EVA_SPEED_M_S);
    }
    return hf_guid_set_track(&g_guid, wp, Frama_C_unsigned_int_interval(1U, HF_GUID_MAX_WP)) ==
           HF_OK;
}

void eva_hf_guid_step_track(void)
{
    if (guid_track_setup()) {
        guid_tick();
    }
}

void eva_hf_guid_step_track_ticks(void)
{
    if (guid_track_setup()) {
        guid_ticks();
    }
}

static void alloc_run(const hf_vessel_t *v, bool split_ready)
{
    hf_alloc_config_t cfg;
    hf_alloc_config_default(&cfg);
    cfg.method = v->alloc_method;
    if (hf_alloc_init(&g_alloc, v, &cfg) != HF_OK) {
        return;
    }
    hf_real_t ang[HF_MAX_THRUSTERS];
    /*@ loop unroll 64; */ /* the driver fills every element (Eva sees them all) */
    for (uint32_t i = 0; i < HF_MAX_THRUSTERS; ++i) {
        ang[i] = EVA_REAL(-EVA_ANGLE_RAD, EVA_ANGLE_RAD);
    }
    hf_alloc_input_t in;
    /*@ loop unroll 64; */ /* the driver fills every element (Eva sees them all) */
    for (unsigned j = 0; j < HF_DOF; ++j) {
        in.tau[j] = EVA_REAL(-1e9, 1e9);
    }
    if (split_ready) {
        /* every 32-bit readiness mask, the bits of the vessel's thrusters split into their 2^n
         * cases (as in cfgmat_run), the bits above them any value */
        const uint32_t n = v->n_thrusters;
        uint32_t low;
        low = Frama_C_unsigned_int_interval(0U, (1U << n) - 1U);
        //@ split low;
        in.ready =
            (hf_thr_mask_t)((Frama_C_unsigned_int_interval(0U, 0xFFFFFFFFU >> n) << n) | low);
    } else {
        in.ready = (hf_thr_mask_t)Frama_C_unsigned_int_interval(0U, 0xFFFFFFFFU);
    }
    in.angle_rad = EVA_BOOL() ? ang : 0;
    hf_alloc_step(&g_alloc, &in, &g_aout);
}

void eva_hf_alloc_step_tanker(void)
{
    alloc_run(&eva_tanker, false);
}

/* The same, each readiness case of the six thrusters analysed on its own (docs/eva.md). */
/* eva-options eva_hf_alloc_step_tanker_masks: -eva-interprocedural-splits */
void eva_hf_alloc_step_tanker_masks(void)
{
    alloc_run(&eva_tanker, true);
}

void eva_hf_alloc_step_rov(void)
{
    alloc_run(&eva_rov, false);
}

static void cfgmat_run(const hf_vessel_t *v)
{
    hf_cfgmat_t cm;
    if (hf_cfgmat_build(&cm, v) != HF_OK) {
        return;
    }
    /* Every 32-bit thruster mask: the bits of the vessel's n thrusters, which select the
     * columns, are split into their 2^n cases (each analysed on its own), the bits above them
     * are any value. */
    const uint32_t n = v->n_thrusters;
    uint32_t low;
    hf_thr_mask_t m;
    low = Frama_C_unsigned_int_interval(0U, (1U << n) - 1U);
    //@ split low;
    m = (hf_thr_mask_t)((Frama_C_unsigned_int_interval(0U, 0xFFFFFFFFU >> n) << n) | low);
    g_i64[0] = hf_cfgmat_rank(&cm, hf_cfgmat_columns_of(&cm, m));
    g_i64[1] = hf_vessel_group_mask(v, Frama_C_interval(-100, 100));
    g_i64[2] = hf_vessel_find_id(v, Frama_C_interval(-100, 100));
}

/* eva-options eva_hf_cfgmat: -eva-interprocedural-splits */
void eva_hf_cfgmat(void)
{
    /* each vessel on its own (a call per vessel, not a join of the two) */
    cfgmat_run(&eva_tanker);
    cfgmat_run(&eva_rov);
}

/* eva-options eva_hf_linalg: -eva-split-return auto */
void eva_hf_linalg(void)
{
    hf_mat3_t a, l, inv, vv, pinv;
    /* any symmetric matrix with its diagonal in [1e-6, 1e6] and its other entries in
     * [-1e6, 1e6] (positive definite or not) */
    /*@ loop unroll 64; */ /* the driver fills every element (Eva sees them all) */
    for (unsigned i = 0; i < 3U; ++i) {
        a.m[i][i] = EVA_REAL(1e-6, 1e6);
        /*@ loop unroll 64; */ /* the driver fills every element (Eva sees them all) */
        for (unsigned j = 0; j < i; ++j) {
            a.m[i][j] = EVA_REAL(-1e6, 1e6);
            a.m[j][i] = a.m[i][j];
        }
    }
    hf_real_t x[HF_DOF] = {EVA_REAL(-1e6, 1e6), EVA_REAL(-1e6, 1e6), EVA_REAL(-1e6, 1e6)},
              y[HF_DOF], w[HF_DOF];
    if (hf_chol3_factor(&a, HF_R(1e-9), &l) == HF_OK) {
        hf_chol3_solve(&l, x, y);
        hf_chol3_inverse(&l, &inv);
    }
    hf_sym3_eig(&a, w, &vv);
    (void)hf_sym3_pinv(&a, HF_R(1e-9), &pinv);
    hf_mat3_vec(&a, x, y);
}

/* eva-options eva_hf_fixed: -eva-interprocedural-splits */
void eva_hf_fixed(void)
{
    const q31_t a = (q31_t)Frama_C_interval(INT32_MIN, INT32_MAX);
    const q31_t b = (q31_t)Frama_C_interval(INT32_MIN, INT32_MAX);
    uint32_t s;
    q31_t r;
    s = Frama_C_unsigned_int_interval(0U, 31U);
    /* each shift on its own: hf_q31_shl_sat bounds a by INT32_MAX >> s, a relation between a
     * and s that intervals do not hold */
    //@ split s;
    r = hf_q31_add_sat(a, b);
    r = hf_q31_sub_sat(a, b);
    r = hf_q31_neg_sat(a);
    r = hf_q31_abs_sat(a);
    r = hf_q31_mul(a, b);
    r = hf_q31_shl_sat(a, s);
    r = hf_q31_shr_round(a, Frama_C_unsigned_int_interval(1U, 31U)); /* documented: s 1..31 */
    r = hf_q31_clamp(a, b < a ? b : a, a);
    r = hf_q31_from_f64(Frama_C_double_interval(-DBL_MAX, DBL_MAX)); /* any finite */
    r = hf_q31_from_f32(Frama_C_float_interval(-FLT_MAX, FLT_MAX));
    r = hf_q31_from_real(EVA_REAL(-FLT_MAX, FLT_MAX));
    g_f64[0] = hf_q31_to_f64(a);
    g_f64[1] = (double)hf_q31_to_real(a);
    const q15_t c = (q15_t)Frama_C_interval(INT16_MIN, INT16_MAX);
    const q15_t e = (q15_t)Frama_C_interval(INT16_MIN, INT16_MAX);
    q15_t q;
    q = hf_q15_add_sat(c, e);
    q = hf_q15_sub_sat(c, e);
    q = hf_q15_mul(c, e);
    q = hf_q15_from_q31(a);
    q = hf_q15_from_f64(Frama_C_double_interval(-DBL_MAX, DBL_MAX));
    r = hf_q31_from_q15(c);
    g_f64[2] = hf_q15_to_f64(c);
    g_i64[3] = hf_asr64((int64_t)a * b, s);
    g_i64[4] = hf_asr32(a, s);
    g_i64[5] = hf_rshr64((int64_t)a * b, Frama_C_unsigned_int_interval(1U, 31U)); /* s 1..62 */
    g_i64[6] = r;
    g_i64[7] = q;
}

void eva_hf_names(void)
{
    const char *s = hf_status_str((hf_status_t)Frama_C_interval(-100, 100));
    s = hf_thruster_type_str((hf_thruster_type_t)Frama_C_interval(0, 100));
    s = hf_alloc_status_str((hf_alloc_status_t)Frama_C_interval(-100, 100));
    s = hf_alloc_flag_str(Frama_C_unsigned_int_interval(0U, 64U));
    (void)s;
    const uint32_t log2n = Frama_C_unsigned_int_interval(0U, 5U);
    const uint32_t top = (1U << log2n) - 1U; /* documented: k, i < 2^log2n */
    g_i64[0] = hf_walsh_entry(log2n, Frama_C_unsigned_int_interval(0U, top),
                              Frama_C_unsigned_int_interval(0U, top));
}
