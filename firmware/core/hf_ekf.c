/// @file hf_ekf.c
/// EKF wave filter (see hf_ekf.h and docs/ekf.md for the model).
#include "hf_ekf.h"
#include "hf_math.h"

enum {
    IX = 0,
    IY = 1,
    IPSI = 2,
    IU = 3,
    IV = 4,
    IR = 5,
    IBX = 6,
    IBY = 7,
    IBN = 8,
    IWAVE = 9 /* p_j = IWAVE + 2 j, w_j = IWAVE + 2 j + 1 */
};

/* The layout above must fill HF_EKF_N: 9 LF states + 2 wave states per axis. */
#if HF_EKF_N != 9 + 2 * HF_DOF
#error "HF_EKF_N must match the state layout"
#endif

static hf_real_t sq(hf_real_t a)
{
    return a * a;
}

static unsigned wave_p(unsigned j)
{
    return IWAVE + 2U * j;
}

static unsigned wave_w(unsigned j)
{
    return IWAVE + 2U * j + 1U;
}

hf_status_t hf_ekf_config_default(hf_ekf_config_t *cfg, const hf_vessel_t *vessel, hf_real_t dt_s)
{
    if (cfg == NULL || vessel == NULL) {
        return HF_E_ARG;
    }
    const hf_real_t deg = HF_PI / HF_R(180.0);
    cfg->dt_s = dt_s;
    cfg->wave_omega_rad_s =
        vessel->wave_peak_period_s > HF_R(0.0) ? HF_TWO_PI / vessel->wave_peak_period_s : HF_R(0.0);
    cfg->wave_zeta = vessel->wave_damping;
    for (unsigned j = 0; j < HF_DOF; ++j) {
        const hf_real_t m = vessel->mass_diag[j];
        const hf_real_t a = vessel->max_accel[j] > HF_R(0.0) ? vessel->max_accel[j] : HF_R(1e-3);
        cfg->mass[j] = m;
        cfg->damp[j] = vessel->damp_lin[j];
        cfg->meas_std[j] = j < 2U ? HF_R(0.3) : HF_R(0.5) * deg;
        /* A submerged vehicle (one with a depth loop) sees little wave-frequency motion. */
        if (vessel->depth.enabled) {
            cfg->wave_std[j] = j < 2U ? HF_R(0.05) : HF_R(0.2) * deg;
        } else {
            cfg->wave_std[j] = j < 2U ? HF_R(0.5) : HF_R(0.5) * deg;
        }
        /* The vessel file's values where set (0 = keep the default above). */
        if (vessel->meas_std[j] != HF_R(0.0)) {
            cfg->meas_std[j] = vessel->meas_std[j];
        }
        if (vessel->wave_std[j] != HF_R(0.0)) {
            cfg->wave_std[j] = vessel->wave_std[j];
        }
        /* Unmodelled acceleration: 5 % of max_accel, or 10 % of the damping's acceleration at
         * full speed if larger: what a linear damping misses of a strongly quadratic hull (the
         * ROV: 0.66 m/s^2 in surge; the tanker keeps 5 % of max_accel). */
        cfg->acc_noise[j] =
            hf_max(HF_R(0.05) * a, HF_R(0.1) * vessel->damp_lin[j] * vessel->max_speed[j] / m);
        /* The bias of x and y is scaled by the surge mass (it is an earth-frame force). */
        const hf_real_t mb = j < 2U ? vessel->mass_diag[0] : m;
        /* The bias holds the environment's load and what the linear damping misses of the
         * hull's (quadratic) one: at least the force of max_accel, and at least the damping
         * force at max_speed (a ROV's current load is many times its m a_max). */
        const hf_real_t vmax = vessel->max_speed[j] > HF_R(0.0) ? vessel->max_speed[j] : HF_R(0.0);
        cfg->bias_std0[j] = hf_max(a * mb, vessel->damp_lin[j] * vmax);
        /* The bias may wander over its whole range in about 1000 hull time constants m / d
         * (a turning ROV sees its current force rotate within a minute; a tanker's
         * environment drifts over hours). */
        const hf_real_t t_hull =
            vessel->damp_lin[j] > HF_R(0.0) ? m / vessel->damp_lin[j] : HF_R(1.0e3);
        cfg->bias_rw[j] = cfg->bias_std0[j] / hf_sqrt(HF_R(1000.0) * t_hull);
        cfg->vel_std0[j] = vessel->max_speed[j] > HF_R(0.0) ? vessel->max_speed[j] : HF_R(0.1);
    }
    cfg->gate_chi2 = HF_R(25.0);
    cfg->vel_meas_std = HF_R(0.05);
    cfg->yaw_rate_meas_std = HF_R(0.05) * deg;
    cfg->max_consecutive_rejects = 50U;
    return HF_OK;
}

static void set_pattern(hf_ekf_t *self)
{
    static const uint8_t lf[9][5] = {
        /* count, columns (besides the diagonal, which every row has) */
        {3, IPSI, IU, IV, 0},   /* x */
        {3, IPSI, IU, IV, 0},   /* y */
        {1, IR, 0, 0, 0},       /* psi */
        {3, IPSI, IBX, IBY, 0}, /* u */
        {3, IPSI, IBX, IBY, 0}, /* v */
        {1, IBN, 0, 0, 0},      /* r */
        {0, 0, 0, 0, 0},        /* biases: random walk */
        {0, 0, 0, 0, 0},        {0, 0, 0, 0, 0},
    };
    for (unsigned i = 0; i < HF_EKF_N; ++i) {
        for (unsigned k = 0; k < HF_EKF_N; ++k) {
            self->f[i][k] = i == k ? HF_R(1.0) : HF_R(0.0);
        }
        self->nz_cnt[i] = 1;
        self->nz_col[i][0] = (uint8_t)i;
        if (i < 9U) {
            for (unsigned k = 0; k < lf[i][0]; ++k) {
                self->nz_col[i][1U + k] = lf[i][1U + k];
            }
            self->nz_cnt[i] = (uint8_t)(1U + lf[i][0]);
        } else {
            /* wave rows couple p_j and w_j */
            self->nz_col[i][1] = (uint8_t)(((i - IWAVE) % 2U == 0U) ? i + 1U : i - 1U);
            self->nz_cnt[i] = 2;
        }
    }
}

hf_status_t hf_ekf_init(hf_ekf_t *self, const hf_ekf_config_t *cfg)
{
    if (self == NULL) {
        return HF_E_ARG;
    }
    self->configured = false;
    self->initialised = false;
    if (cfg == NULL || !hf_isfinite(cfg->dt_s) || !hf_isfinite(cfg->wave_omega_rad_s) ||
        !hf_isfinite(cfg->wave_zeta) || !hf_isfinite(cfg->gate_chi2) ||
        !hf_isfinite(cfg->vel_meas_std) || !hf_isfinite(cfg->yaw_rate_meas_std)) {
        return HF_E_ARG;
    }
    for (unsigned j = 0; j < HF_DOF; ++j) {
        const hf_real_t v[] = {cfg->mass[j],     cfg->damp[j],      cfg->meas_std[j],
                               cfg->wave_std[j], cfg->acc_noise[j], cfg->bias_rw[j],
                               cfg->vel_std0[j], cfg->bias_std0[j]};
        for (unsigned k = 0; k < sizeof v / sizeof v[0]; ++k) {
            if (!hf_isfinite(v[k])) {
                return HF_E_ARG;
            }
            if (k == 1U ? v[k] < HF_R(0.0) : !(v[k] > HF_R(0.0))) {
                return HF_E_RANGE;
            }
        }
    }
    if (!(cfg->dt_s > HF_R(0.0)) || !(cfg->wave_omega_rad_s > HF_R(0.0)) ||
        !(cfg->wave_zeta > HF_R(0.0)) || !(cfg->wave_zeta < HF_R(1.0)) ||
        !(cfg->gate_chi2 > HF_R(0.0)) || cfg->max_consecutive_rejects < 1U ||
        !(cfg->vel_meas_std > HF_R(0.0)) || !(cfg->yaw_rate_meas_std > HF_R(0.0))) {
        return HF_E_RANGE;
    }
    self->cfg = *cfg;
    const hf_real_t dt = cfg->dt_s;
    const hf_real_t w0 = cfg->wave_omega_rad_s;
    const hf_real_t zeta = cfg->wave_zeta;

    /* Exact transition of x'' + 2 zeta w0 x' + w0^2 x = 0 (underdamped) over dt. */
    const hf_real_t a = zeta * w0;
    const hf_real_t wd = w0 * hf_sqrt(HF_R(1.0) - zeta * zeta);
    const hf_real_t ea = hf_exp(-a * dt);
    const hf_real_t cw = hf_cos(wd * dt);
    const hf_real_t sw = hf_sin(wd * dt);
    self->phi_w[0][0] = ea * (cw + a / wd * sw);
    self->phi_w[0][1] = ea * sw / wd;
    self->phi_w[1][0] = -ea * w0 * w0 / wd * sw;
    self->phi_w[1][1] = ea * (cw - a / wd * sw);

    /* Velocity decay over dt, exact for the linear damping (explicit Euler, 1 - dt d/m, goes
     * unstable for dt d/m > 2: a ROV in its quadratic-damping regime reaches that at 10 Hz).
     * nu(t + dt) = phi nu + g a for a constant acceleration a: phi = e^(-k dt), g = (1 - phi)/k,
     * k = d/m. */
    for (unsigned j = 0; j < HF_DOF; ++j) {
        const hf_real_t k = cfg->damp[j] / cfg->mass[j];
        if (k * dt > HF_R(1e-6)) {
            self->vel_phi[j] = hf_exp(-k * dt);
            self->vel_gain[j] = (HF_R(1.0) - self->vel_phi[j]) / k;
        } else {
            self->vel_phi[j] = HF_R(1.0) - k * dt;
            self->vel_gain[j] = dt;
        }
    }
    self->vel_scale[0] = HF_R(1.0);
    self->vel_scale[1] = cfg->mass[0] / cfg->mass[1];
    self->vel_scale[2] = HF_R(1.0);
    for (unsigned j = 0; j < HF_DOF; ++j) {
        const hf_real_t bscale = j < 2U ? cfg->mass[0] : cfg->mass[2];
        self->r_diag[j] = sq(cfg->meas_std[j]);
        self->p0_diag[j] = sq(cfg->meas_std[j]);
        self->p0_diag[IU + j] = sq(cfg->vel_std0[j]);
        self->p0_diag[IBX + j] = sq(cfg->bias_std0[j] / bscale);
        self->p0_diag[wave_p(j)] = sq(cfg->wave_std[j] / w0);
        self->p0_diag[wave_w(j)] = sq(cfg->wave_std[j]);
        self->q_diag[j] = HF_R(0.0);
        self->q_diag[IU + j] = sq(cfg->acc_noise[j]) * dt;
        self->q_diag[IBX + j] = sq(cfg->bias_rw[j] / bscale) * dt;
        self->q_diag[wave_p(j)] = HF_R(0.0);
        /* Stationary var(w) = q / (4 zeta w0) for this oscillator: q from the expected std. */
        self->q_diag[wave_w(j)] = HF_R(4.0) * zeta * w0 * sq(cfg->wave_std[j]) * dt;
    }
    /* Auxiliary measurements: sensor noise plus the WF motion this filter does not model as
     * a velocity (its std about w0 wave_std). */
    self->r_aux[0] = self->r_diag[2];
    self->r_aux[1] = sq(cfg->vel_meas_std) + sq(w0 * cfg->wave_std[0]);
    self->r_aux[2] = sq(cfg->vel_meas_std) + sq(w0 * cfg->wave_std[1]);
    self->r_aux[3] = sq(cfg->yaw_rate_meas_std) + sq(w0 * cfg->wave_std[2]);
    set_pattern(self);
    self->configured = true;
    hf_ekf_reset(self);
    return HF_OK;
}

static void reset_covariance(hf_ekf_t *self)
{
    for (unsigned i = 0; i < HF_EKF_N; ++i) {
        for (unsigned k = 0; k < HF_EKF_N; ++k) {
            self->p[i][k] = i == k ? self->p0_diag[i] : HF_R(0.0);
        }
    }
}

void hf_ekf_reset(hf_ekf_t *self)
{
    self->initialised = false;
    for (unsigned i = 0; i < HF_EKF_N; ++i) {
        self->x[i] = HF_R(0.0);
    }
    if (self->configured) {
        reset_covariance(self);
    }
    self->n_fused = 0;
    self->n_missing = 0;
    self->n_nan = 0;
    self->n_gated = 0;
    self->n_reinit = 0;
    self->n_bad_tau = 0;
    self->n_cov_reset = 0;
    self->consecutive_rejects = 0;
    self->n_psi_gated = 0;
    self->n_psi_reinit = 0;
    self->consecutive_psi_rejects = 0;
    self->n_aux_fused = 0;
    self->n_aux_gated = 0;
    self->n_aux_nan = 0;
    self->tried_fix = false;
    self->fresh_start = false;
}

/// Prediction over dt with the thrust tau ([DP-tanker] eq. 1-2 linearised at low speed).
static void predict(hf_ekf_t *self, const hf_real_t tau[HF_DOF])
{
    const hf_ekf_config_t *c = &self->cfg;
    const hf_real_t dt = c->dt_s;
    hf_real_t *x = self->x;
    const hf_real_t cs = hf_cos(x[IPSI]);
    const hf_real_t sn = hf_sin(x[IPSI]);
    const hf_real_t u = x[IU], v = x[IV], r = x[IR];
    const hf_real_t bx = x[IBX], by = x[IBY], bn = x[IBN];
    const hf_real_t k0 = self->vel_scale[0], k1 = self->vel_scale[1];
    hf_real_t(*f)[HF_EKF_N] = self->f;

    /* Jacobian F = I + dt df/dx on the LF states (pattern set at init). */
    f[IX][IPSI] = dt * (-sn * u - cs * v);
    f[IX][IU] = dt * cs;
    f[IX][IV] = -dt * sn;
    f[IY][IPSI] = dt * (cs * u - sn * v);
    f[IY][IU] = dt * sn;
    f[IY][IV] = dt * cs;
    f[IPSI][IR] = dt;
    const hf_real_t *ph = self->vel_phi, *g = self->vel_gain;
    f[IU][IU] = ph[0];
    f[IU][IPSI] = g[0] * k0 * (-sn * bx + cs * by);
    f[IU][IBX] = g[0] * k0 * cs;
    f[IU][IBY] = g[0] * k0 * sn;
    f[IV][IV] = ph[1];
    f[IV][IPSI] = g[1] * k1 * (-cs * bx - sn * by);
    f[IV][IBX] = -g[1] * k1 * sn;
    f[IV][IBY] = g[1] * k1 * cs;
    f[IR][IR] = ph[2];
    f[IR][IBN] = g[2];
    for (unsigned j = 0; j < HF_DOF; ++j) {
        const unsigned ip = wave_p(j), iw = wave_w(j);
        f[ip][ip] = self->phi_w[0][0];
        f[ip][iw] = self->phi_w[0][1];
        f[iw][ip] = self->phi_w[1][0];
        f[iw][iw] = self->phi_w[1][1];
    }

    /* State: eta' = R nu; M nu' = -D nu + R^T b + tau (b = scaled bias); wave exact. */
    x[IX] += dt * (cs * u - sn * v);
    x[IY] += dt * (sn * u + cs * v);
    x[IPSI] = hf_wrap_pi(x[IPSI] + dt * r);
    x[IU] = ph[0] * u + g[0] * (tau[0] / c->mass[0] + k0 * (cs * bx + sn * by));
    x[IV] = ph[1] * v + g[1] * (tau[1] / c->mass[1] + k1 * (-sn * bx + cs * by));
    x[IR] = ph[2] * r + g[2] * (tau[2] / c->mass[2] + bn);
    for (unsigned j = 0; j < HF_DOF; ++j) {
        const unsigned ip = wave_p(j), iw = wave_w(j);
        const hf_real_t p = x[ip], w = x[iw];
        x[ip] = self->phi_w[0][0] * p + self->phi_w[0][1] * w;
        x[iw] = self->phi_w[1][0] * p + self->phi_w[1][1] * w;
    }

    /* P <- F P F^T + Q, with F's fixed sparse pattern: FP first, then (FP) F^T (upper half,
     * mirrored). */
    for (unsigned i = 0; i < HF_EKF_N; ++i) {
        for (unsigned l = 0; l < HF_EKF_N; ++l) {
            hf_real_t s = HF_R(0.0);
            for (unsigned q = 0; q < self->nz_cnt[i]; ++q) {
                const unsigned k = self->nz_col[i][q];
                s += f[i][k] * self->p[k][l];
            }
            self->fp[i][l] = s;
        }
    }
    for (unsigned i = 0; i < HF_EKF_N; ++i) {
        for (unsigned l = i; l < HF_EKF_N; ++l) {
            hf_real_t s = HF_R(0.0);
            for (unsigned q = 0; q < self->nz_cnt[l]; ++q) {
                const unsigned k = self->nz_col[l][q];
                s += self->fp[i][k] * f[l][k];
            }
            if (l == i) {
                s += self->q_diag[i];
            }
            self->p[i][l] = s;
            self->p[l][i] = s;
        }
    }
}

/// Inverse of a symmetric 3 x 3 matrix; false if it is not positive definite with a
/// determinant above det_min (or not finite).
static bool inv3_spd(hf_real_t s[3][3], hf_real_t det_min, hf_real_t inv[3][3])
{
    const hf_real_t c00 = s[1][1] * s[2][2] - s[1][2] * s[2][1];
    const hf_real_t c01 = s[1][2] * s[2][0] - s[1][0] * s[2][2];
    const hf_real_t c02 = s[1][0] * s[2][1] - s[1][1] * s[2][0];
    const hf_real_t det = s[0][0] * c00 + s[0][1] * c01 + s[0][2] * c02;
    if (!(s[0][0] > HF_R(0.0)) || !(s[0][0] * s[1][1] - s[0][1] * s[1][0] > HF_R(0.0)) ||
        !(det > det_min) || !hf_isfinite(det)) {
        return false;
    }
    const hf_real_t id = HF_R(1.0) / det;
    inv[0][0] = c00 * id;
    inv[0][1] = (s[0][2] * s[2][1] - s[0][1] * s[2][2]) * id;
    inv[0][2] = (s[0][1] * s[1][2] - s[0][2] * s[1][1]) * id;
    inv[1][0] = c01 * id;
    inv[1][1] = (s[0][0] * s[2][2] - s[0][2] * s[2][0]) * id;
    inv[1][2] = (s[0][2] * s[1][0] - s[0][0] * s[1][2]) * id;
    inv[2][0] = c02 * id;
    inv[2][1] = (s[0][1] * s[2][0] - s[0][0] * s[2][1]) * id;
    inv[2][2] = (s[0][0] * s[1][1] - s[0][1] * s[1][0]) * id;
    return true;
}

/// Put the filter on the measurement: LF pose = z, WF states zero, their covariance P0 and
/// no correlation with the rest (velocity and bias estimates are kept).
static void restart_on(hf_ekf_t *self, const hf_real_t z[HF_EKF_M], bool keep_lf_dynamics)
{
    for (unsigned j = 0; j < HF_DOF; ++j) {
        self->x[j] = j == 2U ? hf_wrap_pi(z[j]) : z[j];
        self->x[wave_p(j)] = HF_R(0.0);
        self->x[wave_w(j)] = HF_R(0.0);
    }
    if (!keep_lf_dynamics) {
        reset_covariance(self);
        return;
    }
    static const uint8_t idx[9] = {IX,        IY,        IPSI,      IWAVE,    IWAVE + 1,
                                   IWAVE + 2, IWAVE + 3, IWAVE + 4, IWAVE + 5};
    for (unsigned q = 0; q < 9U; ++q) {
        const unsigned i = idx[q];
        for (unsigned k = 0; k < HF_EKF_N; ++k) {
            self->p[i][k] = HF_R(0.0);
            self->p[k][i] = HF_R(0.0);
        }
        self->p[i][i] = self->p0_diag[i];
    }
}

/// The measurement update (z = eta + eta_wf + noise). Returns the outcome; *nis is set.
static hf_ekf_meas_t update(hf_ekf_t *self, const hf_real_t z[HF_EKF_M], hf_real_t *nis)
{
    hf_real_t innov[HF_EKF_M];
    hf_real_t s[3][3];
    hf_real_t si[3][3];
    *nis = HF_R(0.0);
    for (unsigned j = 0; j < HF_EKF_M; ++j) {
        innov[j] = z[j] - (self->x[j] + self->x[wave_w(j)]);
    }
    innov[2] = hf_wrap_pi(innov[2]);
    /* P H^T (H picks eta_j + w_j) into fp[:, 0..2]. */
    for (unsigned i = 0; i < HF_EKF_N; ++i) {
        for (unsigned j = 0; j < HF_EKF_M; ++j) {
            self->fp[i][j] = self->p[i][j] + self->p[i][wave_w(j)];
        }
    }
    for (unsigned j = 0; j < HF_EKF_M; ++j) {
        for (unsigned k = 0; k < HF_EKF_M; ++k) {
            s[j][k] = self->fp[j][k] + self->fp[wave_w(j)][k];
        }
        s[j][j] += self->r_diag[j];
    }
    /* S = H P H^T + R with P positive semi-definite has det(S) >= det(R) (and S_jj >= R_jj
     * below): a determinant under half of det(R) cannot happen with a healthy P (R > 0), and is
     * treated as a broken covariance. The bound also keeps S^-1 within 2 / det(R) times its
     * cofactors, which is what lets Frama-C EVA bound the gain (docs/eva.md). */
    if (!inv3_spd(s, HF_R(0.5) * self->r_diag[0] * self->r_diag[1] * self->r_diag[2], si)) {
        /* Cannot happen with a healthy P (R > 0); treat as a broken covariance. */
        self->n_cov_reset++;
        reset_covariance(self);
        return HF_EKF_MEAS_GATED;
    }
    hf_real_t d2 = HF_R(0.0);
    for (unsigned j = 0; j < HF_EKF_M; ++j) {
        for (unsigned k = 0; k < HF_EKF_M; ++k) {
            d2 += innov[j] * si[j][k] * innov[k];
        }
    }
    *nis = d2;
    if (!(d2 <= self->cfg.gate_chi2)) {
        return HF_EKF_MEAS_GATED;
    }
    /* K = P H^T S^-1 into fp[:, 3..5]. */
    for (unsigned i = 0; i < HF_EKF_N; ++i) {
        for (unsigned j = 0; j < HF_EKF_M; ++j) {
            self->fp[i][3U + j] =
                self->fp[i][0] * si[0][j] + self->fp[i][1] * si[1][j] + self->fp[i][2] * si[2][j];
        }
    }
    for (unsigned i = 0; i < HF_EKF_N; ++i) {
        self->x[i] +=
            self->fp[i][3] * innov[0] + self->fp[i][4] * innov[1] + self->fp[i][5] * innov[2];
    }
    self->x[IPSI] = hf_wrap_pi(self->x[IPSI]);
    /* P <- P - K (H P), H P = (P H^T)^T; upper half, mirrored. */
    for (unsigned i = 0; i < HF_EKF_N; ++i) {
        for (unsigned l = i; l < HF_EKF_N; ++l) {
            const hf_real_t v =
                self->p[i][l] - (self->fp[i][3] * self->fp[l][0] + self->fp[i][4] * self->fp[l][1] +
                                 self->fp[i][5] * self->fp[l][2]);
            self->p[i][l] = v;
            self->p[l][i] = v;
        }
    }
    return HF_EKF_MEAS_FUSED;
}

/// The position-only update (z_x, z_y = eta_j + w_j + noise; the heading not used), gated on
/// the 2-DOF squared Mahalanobis distance at gate_chi2. Returns the outcome; *nis is set.
static hf_ekf_meas_t update_pos(hf_ekf_t *self, const hf_real_t z[2], hf_real_t *nis)
{
    hf_real_t innov[2];
    hf_real_t s[2][2];
    for (unsigned j = 0; j < 2U; ++j) {
        innov[j] = z[j] - (self->x[j] + self->x[wave_w(j)]);
    }
    for (unsigned i = 0; i < HF_EKF_N; ++i) {
        for (unsigned j = 0; j < 2U; ++j) {
            self->fp[i][j] = self->p[i][j] + self->p[i][wave_w(j)];
        }
    }
    for (unsigned j = 0; j < 2U; ++j) {
        for (unsigned k = 0; k < 2U; ++k) {
            s[j][k] = self->fp[j][k] + self->fp[wave_w(j)][k];
        }
        s[j][j] += self->r_diag[j];
    }
    const hf_real_t det = s[0][0] * s[1][1] - s[0][1] * s[1][0];
    *nis = HF_R(0.0);
    if (!(det > HF_R(0.5) * self->r_diag[0] * self->r_diag[1]) || !hf_isfinite(det)) {
        self->n_cov_reset++; /* as in update: det(S) >= det(R) with a healthy P */
        reset_covariance(self);
        return HF_EKF_MEAS_GATED;
    }
    const hf_real_t si[2][2] = {{s[1][1] / det, -s[0][1] / det}, {-s[1][0] / det, s[0][0] / det}};
    const hf_real_t d2 = innov[0] * (si[0][0] * innov[0] + si[0][1] * innov[1]) +
                         innov[1] * (si[1][0] * innov[0] + si[1][1] * innov[1]);
    *nis = d2;
    if (!(d2 <= self->cfg.gate_chi2)) {
        return HF_EKF_MEAS_GATED;
    }
    for (unsigned i = 0; i < HF_EKF_N; ++i) {
        self->fp[i][3] = self->fp[i][0] * si[0][0] + self->fp[i][1] * si[1][0];
        self->fp[i][4] = self->fp[i][0] * si[0][1] + self->fp[i][1] * si[1][1];
    }
    for (unsigned i = 0; i < HF_EKF_N; ++i) {
        self->x[i] += self->fp[i][3] * innov[0] + self->fp[i][4] * innov[1];
    }
    self->x[IPSI] = hf_wrap_pi(self->x[IPSI]);
    for (unsigned i = 0; i < HF_EKF_N; ++i) {
        for (unsigned l = i; l < HF_EKF_N; ++l) {
            const hf_real_t v =
                self->p[i][l] - (self->fp[i][3] * self->fp[l][0] + self->fp[i][4] * self->fp[l][1]);
            self->p[i][l] = v;
            self->p[l][i] = v;
        }
    }
    return HF_EKF_MEAS_FUSED;
}

/// Scalar update z = x[i] (+ x[k] when k < HF_EKF_N) + noise of variance r; the innovation is
/// wrapped for a heading. Gated at gate_chi2 (1 DOF). Returns true when fused.
static bool scalar_update(hf_ekf_t *self, unsigned i, unsigned k, hf_real_t z, hf_real_t r,
                          bool wrap)
{
    hf_real_t innov = z - self->x[i] - (k < HF_EKF_N ? self->x[k] : HF_R(0.0));
    if (wrap) {
        innov = hf_wrap_pi(innov);
    }
    /* P h into fp[:, 0]; S = h P h + r. */
    for (unsigned q = 0; q < HF_EKF_N; ++q) {
        self->fp[q][0] = self->p[q][i] + (k < HF_EKF_N ? self->p[q][k] : HF_R(0.0));
    }
    const hf_real_t sv = self->fp[i][0] + (k < HF_EKF_N ? self->fp[k][0] : HF_R(0.0)) + r;
    /* S >= r with a healthy P (as in update); below r / 2 the covariance is broken. */
    if (!(sv > HF_R(0.5) * r) || !(innov * innov <= self->cfg.gate_chi2 * sv)) {
        self->n_aux_gated++;
        return false;
    }
    const hf_real_t inv = HF_R(1.0) / sv;
    for (unsigned q = 0; q < HF_EKF_N; ++q) {
        self->x[q] += self->fp[q][0] * inv * innov;
    }
    self->x[IPSI] = hf_wrap_pi(self->x[IPSI]);
    for (unsigned q = 0; q < HF_EKF_N; ++q) {
        for (unsigned l = q; l < HF_EKF_N; ++l) {
            const hf_real_t v = self->p[q][l] - self->fp[q][0] * self->fp[l][0] * inv;
            self->p[q][l] = v;
            self->p[l][q] = v;
        }
    }
    self->n_aux_fused++;
    return true;
}

/// The auxiliary measurements of this tick (heading without a fix, velocity, yaw rate).
static void update_aux(hf_ekf_t *self, const hf_ekf_aux_t *a)
{
    if (a->psi_valid && !self->tried_fix) {
        if (hf_isfinite(a->psi_rad)) {
            /* a compass sees the WF yaw too: h picks psi + w_psi */
            (void)scalar_update(self, IPSI, wave_w(2), a->psi_rad, self->r_aux[0], true);
        } else {
            self->n_aux_nan++;
        }
    }
    if (a->vel_valid) {
        if (hf_isfinite(a->vel_m_s[0]) && hf_isfinite(a->vel_m_s[1])) {
            (void)scalar_update(self, IU, HF_EKF_N, a->vel_m_s[0], self->r_aux[1], false);
            (void)scalar_update(self, IV, HF_EKF_N, a->vel_m_s[1], self->r_aux[2], false);
        } else {
            self->n_aux_nan++;
        }
    }
    if (a->r_valid) {
        if (hf_isfinite(a->r_rad_s)) {
            (void)scalar_update(self, IR, HF_EKF_N, a->r_rad_s, self->r_aux[3], false);
        } else {
            self->n_aux_nan++;
        }
    }
}

/// A covariance with a non-finite or non-positive diagonal entry (or a non-finite state) is
/// reset; this is a guard against float round-off, not part of the filter.
static void guard(hf_ekf_t *self)
{
    /* The first failing entry resets (the same outcome as testing them all). Written as a
     * return from the loop, unrolled, so that Frama-C EVA (docs/eva.md) sees every p[i][i] > 0
     * and finite, and every x[i] finite, after it. */
    /*@ loop unroll HF_EKF_N; */
    for (unsigned i = 0; i < HF_EKF_N; ++i) {
        if (!(hf_isfinite(self->x[i]) && self->p[i][i] > HF_R(0.0) && hf_isfinite(self->p[i][i]))) {
            self->n_cov_reset++;
            for (unsigned k = 0; k < HF_EKF_N; ++k) {
                if (!hf_isfinite(self->x[k])) {
                    self->x[k] = HF_R(0.0);
                }
            }
            reset_covariance(self);
            return;
        }
    }
}

static void fill_output(const hf_ekf_t *self, hf_ekf_meas_t meas, hf_real_t nis,
                        hf_ekf_output_t *out)
{
    out->initialised = self->initialised;
    out->meas = meas;
    out->nis = nis;
    for (unsigned j = 0; j < HF_DOF; ++j) {
        out->eta[j] = self->x[j];
        out->nu[j] = self->x[IU + j];
        out->eta_wf[j] = self->x[wave_w(j)];
        out->eta_std[j] = hf_sqrt(self->p[j][j]);
    }
    out->bias[0] = self->x[IBX] * self->cfg.mass[0];
    out->bias[1] = self->x[IBY] * self->cfg.mass[0];
    out->bias[2] = self->x[IBN] * self->cfg.mass[2];
}

/// A position block that was not fused (gated): count it; after max_consecutive_rejects
/// the reference really moved (or the filter lost it): restart the pose on z.
static void pos_outcome(hf_ekf_t *self, hf_ekf_meas_t pm, const hf_real_t z[HF_EKF_M],
                        hf_ekf_meas_t *meas)
{
    if (pm == HF_EKF_MEAS_FUSED) {
        self->n_fused++;
        self->consecutive_rejects = 0;
        *meas = HF_EKF_MEAS_FUSED;
        return;
    }
    self->n_gated++;
    *meas = HF_EKF_MEAS_GATED;
    if (++self->consecutive_rejects >= self->cfg.max_consecutive_rejects) {
        hf_real_t zz[HF_EKF_M] = {z[0], z[1], z[2]};
        if (!hf_isfinite(zz[2])) {
            zz[2] = self->x[IPSI]; /* keep the heading estimate */
        }
        restart_on(self, zz, true);
        self->n_reinit++;
        self->consecutive_rejects = 0;
        self->consecutive_psi_rejects = 0;
        *meas = HF_EKF_MEAS_REINIT;
    }
}

/// The heading of a fix on its own (1 DOF at gate_chi2, z = psi + w_psi); after
/// max_consecutive_rejects rejected headings the heading alone restarts on the measurement.
static hf_ekf_meas_t psi_update(hf_ekf_t *self, hf_real_t psi)
{
    const uint32_t gated0 = self->n_aux_gated, fused0 = self->n_aux_fused;
    const bool ok = scalar_update(self, IPSI, wave_w(2), psi, self->r_diag[2], true);
    self->n_aux_gated = gated0; /* not an auxiliary measurement */
    self->n_aux_fused = fused0;
    if (ok) {
        self->consecutive_psi_rejects = 0;
        return HF_EKF_MEAS_FUSED;
    }
    self->n_psi_gated++;
    if (++self->consecutive_psi_rejects >= self->cfg.max_consecutive_rejects) {
        self->x[IPSI] = hf_wrap_pi(psi);
        self->x[wave_p(2)] = HF_R(0.0);
        self->x[wave_w(2)] = HF_R(0.0);
        static const uint8_t idx[3] = {IPSI, IWAVE + 4, IWAVE + 5};
        for (unsigned q = 0; q < 3U; ++q) {
            const unsigned i = idx[q];
            for (unsigned k = 0; k < HF_EKF_N; ++k) {
                self->p[i][k] = HF_R(0.0);
                self->p[k][i] = HF_R(0.0);
            }
            self->p[i][i] = self->p0_diag[i];
        }
        self->n_psi_reinit++;
        self->consecutive_psi_rejects = 0;
        return HF_EKF_MEAS_REINIT;
    }
    return HF_EKF_MEAS_GATED;
}

void hf_ekf_step(hf_ekf_t *self, const hf_ekf_input_t *in, hf_ekf_output_t *out)
{
    hf_real_t nis = HF_R(0.0);
    hf_ekf_meas_t meas = HF_EKF_MEAS_MISSING;
    if (!self->configured) {
        hf_ekf_reset(self);
        fill_output(self, meas, nis, out);
        out->psi_meas = meas;
        for (unsigned j = 0; j < HF_DOF; ++j) {
            out->eta_std[j] = HF_R(0.0);
        }
        return;
    }
    if (self->initialised) {
        hf_real_t tau[HF_DOF];
        for (unsigned j = 0; j < HF_DOF; ++j) {
            tau[j] = in->tau_prev[j];
            if (!hf_isfinite(tau[j])) {
                tau[j] = HF_R(0.0);
                self->n_bad_tau++;
            }
        }
        predict(self, tau);
    }
    const bool pos_fin = hf_isfinite(in->z[0]) && hf_isfinite(in->z[1]);
    const bool psi_fin = hf_isfinite(in->z[2]);
    hf_ekf_meas_t psi_meas = HF_EKF_MEAS_MISSING;
    if (!in->z_valid) {
        self->n_missing++;
    } else if (!pos_fin) {
        /* A non-finite position: the fix is NAN; a finite heading is fused on its own. */
        meas = HF_EKF_MEAS_NAN;
        self->n_nan++;
        psi_meas = psi_fin ? HF_EKF_MEAS_MISSING : HF_EKF_MEAS_NAN;
        if (self->initialised && psi_fin) {
            psi_meas = psi_update(self, in->z[2]);
        }
    } else if (!psi_fin) {
        /* A position without a (trusted) heading: fused as a position only; before the
         * filter has started it cannot start on it. */
        psi_meas = HF_EKF_MEAS_NAN;
        if (self->initialised) {
            const hf_ekf_meas_t pm = update_pos(self, in->z, &nis);
            pos_outcome(self, pm, in->z, &meas);
        } else {
            meas = HF_EKF_MEAS_NAN;
            self->n_nan++;
        }
    } else if (!self->initialised) {
        restart_on(self, in->z, false);
        self->initialised = true;
        meas = HF_EKF_MEAS_INIT;
        psi_meas = HF_EKF_MEAS_INIT;
    } else {
        meas = update(self, in->z, &nis);
        psi_meas = meas;
        if (meas == HF_EKF_MEAS_FUSED) {
            self->n_fused++;
            self->consecutive_rejects = 0;
            self->consecutive_psi_rejects = 0;
        } else {
            /* The joint gate failed: one channel may be good on its own (a DGPS jump with a
             * good compass, a frozen compass with a good fix). Position first (2 DOF), then
             * the heading (1 DOF), each at gate_chi2; each has its own consecutive-reject
             * count. */
            hf_real_t nis_pos = HF_R(0.0);
            const hf_ekf_meas_t pm = update_pos(self, in->z, &nis_pos);
            if (pm == HF_EKF_MEAS_FUSED) {
                meas = HF_EKF_MEAS_FUSED;
                self->n_fused++;
                self->consecutive_rejects = 0;
            } else {
                pos_outcome(self, pm, in->z, &meas);
            }
            psi_meas = meas == HF_EKF_MEAS_REINIT ? HF_EKF_MEAS_REINIT : psi_update(self, in->z[2]);
        }
    }
    self->tried_fix = meas != HF_EKF_MEAS_MISSING;
    self->fresh_start = meas == HF_EKF_MEAS_INIT || meas == HF_EKF_MEAS_REINIT;
    guard(self);
    fill_output(self, meas, nis, out);
    out->psi_meas = psi_meas;
}

void hf_ekf_update_aux(hf_ekf_t *self, const hf_ekf_aux_t *aux, hf_ekf_output_t *out)
{
    if (!self->configured || !self->initialised || self->fresh_start) {
        return;
    }
    update_aux(self, aux);
    guard(self);
    fill_output(self, out->meas, out->nis, out);
}
