/// @file baselines.c
/// Reference implementations for the allocation benchmarks (see baselines.h).
#include "baselines.h"

#include <math.h>
#include <string.h>

#include <gsl/gsl_errno.h>
#include <gsl/gsl_linalg.h>

// ---- dense 4x3 ---------------------------------------------------------------------------------

void hf_bl_dense43_f64(const double p[4][3], const double tau[3], double f[4])
{
    for (int i = 0; i < 4; ++i) {
        f[i] = p[i][0] * tau[0] + p[i][1] * tau[1] + p[i][2] * tau[2];
    }
}

void hf_bl_dense43_f32(const float p[4][3], const float tau[3], float f[4])
{
    for (int i = 0; i < 4; ++i) {
        f[i] = p[i][0] * tau[0] + p[i][1] * tau[1] + p[i][2] * tau[2];
    }
}

static int32_t hf_bl_sat_q31(int64_t v)
{
    if (v > INT32_MAX) {
        return INT32_MAX;
    }
    if (v < INT32_MIN) {
        return INT32_MIN;
    }
    return (int32_t)v;
}

void hf_bl_dense43_q31(const int32_t p[4][3], int shift, const int32_t tau[3], int32_t f[4])
{
    for (int i = 0; i < 4; ++i) {
        const int64_t acc = (((int64_t)p[i][0] * tau[0]) >> 1) +
                            (((int64_t)p[i][1] * tau[1]) >> 1) + (((int64_t)p[i][2] * tau[2]) >> 1);
        f[i] = hf_bl_sat_q31(acc >> (30 - shift));
    }
}

// ---- GSL weighted pseudo-inverse ---------------------------------------------------------------

int hf_bl_wpinv_init(hf_bl_wpinv_t *self, size_t m, const double *t, const double *s)
{
    memset(self, 0, sizeof *self);
    if (m < 3 || m > HF_BL_MAX_COLS) {
        return -1;
    }
    gsl_set_error_handler_off();
    self->m = m;
    for (size_t r = 0; r < 3; ++r) {
        for (size_t j = 0; j < m; ++j) {
            self->t[r][j] = t[r * m + j];
        }
    }
    for (size_t j = 0; j < m; ++j) {
        self->s[j] = s[j];
    }
    self->rcond = 1e-12;
    self->a = gsl_matrix_alloc(m, 3);
    self->v = gsl_matrix_alloc(3, 3);
    self->sv = gsl_vector_alloc(3);
    self->work = gsl_vector_alloc(3);
    if (!self->a || !self->v || !self->sv || !self->work) {
        hf_bl_wpinv_free(self);
        return -1;
    }
    return 0;
}

int hf_bl_wpinv_solve(hf_bl_wpinv_t *self, const double tau[3], double *f)
{
    const size_t m = self->m;
    // A = (T S)^T, m x 3 (gsl_linalg_SV_decomp needs rows >= columns).
    for (size_t j = 0; j < m; ++j) {
        for (size_t r = 0; r < 3; ++r) {
            gsl_matrix_set(self->a, j, r, self->t[r][j] * self->s[j]);
        }
    }
    const int rc = gsl_linalg_SV_decomp(self->a, self->v, self->sv, self->work);
    if (rc != GSL_SUCCESS) {
        return rc;
    }
    // T S = V Sigma U^T, so pinv(T S) = U Sigma^-1 V^T: y = Sigma^-1 V^T tau, g = U y, f = S g.
    const double smax = gsl_vector_get(self->sv, 0);
    double y[3];
    for (size_t k = 0; k < 3; ++k) {
        const double sk = gsl_vector_get(self->sv, k);
        double d = 0.0;
        for (size_t r = 0; r < 3; ++r) {
            d += gsl_matrix_get(self->v, r, k) * tau[r];
        }
        y[k] = sk > self->rcond * smax ? d / sk : 0.0;
    }
    for (size_t j = 0; j < m; ++j) {
        double g = 0.0;
        for (size_t k = 0; k < 3; ++k) {
            g += gsl_matrix_get(self->a, j, k) * y[k];
        }
        f[j] = self->s[j] * g;
    }
    return GSL_SUCCESS;
}

int hf_bl_wpinv_matrix(hf_bl_wpinv_t *self, double *p)
{
    double col[HF_BL_MAX_COLS];
    for (size_t r = 0; r < 3; ++r) {
        double e[3] = {0.0, 0.0, 0.0};
        e[r] = 1.0;
        const int rc = hf_bl_wpinv_solve(self, e, col);
        if (rc != GSL_SUCCESS) {
            return rc;
        }
        for (size_t j = 0; j < self->m; ++j) {
            p[j * 3 + r] = col[j];
        }
    }
    return GSL_SUCCESS;
}

void hf_bl_wpinv_free(hf_bl_wpinv_t *self)
{
    if (self->a) {
        gsl_matrix_free(self->a);
    }
    if (self->v) {
        gsl_matrix_free(self->v);
    }
    if (self->sv) {
        gsl_vector_free(self->sv);
    }
    if (self->work) {
        gsl_vector_free(self->work);
    }
    self->a = self->v = NULL;
    self->sv = self->work = NULL;
}

// ---- NLopt SLSQP -------------------------------------------------------------------------------

// Cost sum_j w_j (scale_j x_j)^2, gradient 2 w_j scale_j^2 x_j.
static double hf_bl_obj(unsigned n, const double *x, double *grad, void *data)
{
    const hf_bl_slsqp_t *p = data;
    double c = 0.0;
    for (unsigned j = 0; j < n; ++j) {
        const double cj = p->w[j] * p->scale[j] * p->scale[j];
        c += cj * x[j] * x[j];
        if (grad) {
            grad[j] = 2.0 * cj * x[j];
        }
    }
    return c;
}

// Equality: ((T diag(scale) x)_r - tau_r) / tau_scale_r = 0, r = 0..2.
static void hf_bl_eq(unsigned mc, double *res, unsigned n, const double *x, double *grad,
                     void *data)
{
    const hf_bl_slsqp_t *p = data;
    for (unsigned r = 0; r < mc; ++r) {
        double s = 0.0;
        for (unsigned j = 0; j < n; ++j) {
            const double a = p->t[r][j] * p->scale[j] / p->tau_scale[r];
            s += a * x[j];
            if (grad) {
                grad[r * n + j] = a;
            }
        }
        res[r] = s - p->tau_n[r];
    }
}

// Thrust circle: ((scale_a x_a)^2 + (scale_b x_b)^2) / r^2 - 1 <= 0.
static double hf_bl_circle(unsigned n, const double *x, double *grad, void *data)
{
    const hf_bl_cref_t *c = data;
    const hf_bl_slsqp_t *p = c->p;
    const size_t a = p->circle_a[c->k], b = p->circle_b[c->k];
    const double r2 = p->circle_r[c->k] * p->circle_r[c->k];
    const double fa = p->scale[a] * x[a], fb = p->scale[b] * x[b];
    if (grad) {
        for (unsigned j = 0; j < n; ++j) {
            grad[j] = 0.0;
        }
        grad[a] = 2.0 * fa * p->scale[a] / r2;
        grad[b] = 2.0 * fb * p->scale[b] / r2;
    }
    return (fa * fa + fb * fb) / r2 - 1.0;
}

// Rudder cone, two half-planes: (+-f_y - tan * f_x) / scale_x <= 0 (k even: +, odd: -).
static double hf_bl_cone(unsigned n, const double *x, double *grad, void *data)
{
    const hf_bl_cref_t *c = data;
    const hf_bl_slsqp_t *p = c->p;
    const size_t k = c->k / 2;
    const double sign = (c->k % 2) ? -1.0 : 1.0;
    const size_t ix = p->cone_x[k], iy = p->cone_y[k];
    const double tn = p->cone_tan[k], sx = p->scale[ix];
    if (grad) {
        for (unsigned j = 0; j < n; ++j) {
            grad[j] = 0.0;
        }
        grad[iy] = sign * p->scale[iy] / sx;
        grad[ix] = -tn;
    }
    return (sign * p->scale[iy] * x[iy] - tn * sx * x[ix]) / sx;
}

int hf_bl_slsqp_init(hf_bl_slsqp_t *self)
{
    const unsigned n = (unsigned)self->m;
    if (self->m < 1 || self->m > HF_BL_MAX_COLS || self->n_circle > 8 || self->n_cone > 4) {
        return -1;
    }
    if (self->ftol_rel <= 0.0) {
        self->ftol_rel = 1e-12;
    }
    self->opt = nlopt_create(NLOPT_LD_SLSQP, n);
    if (!self->opt) {
        return -1;
    }
    for (size_t j = 0; j < self->m; ++j) {
        self->lo_n[j] = self->lo[j] / self->scale[j];
        self->hi_n[j] = self->hi[j] / self->scale[j];
    }
    int ok = nlopt_set_min_objective(self->opt, hf_bl_obj, self) > 0;
    ok = ok && nlopt_set_lower_bounds(self->opt, self->lo_n) > 0;
    ok = ok && nlopt_set_upper_bounds(self->opt, self->hi_n) > 0;
    const double eq_tol[3] = {1e-12, 1e-12, 1e-12};
    ok = ok && nlopt_add_equality_mconstraint(self->opt, 3, hf_bl_eq, self, eq_tol) > 0;
    for (size_t k = 0; k < self->n_circle; ++k) {
        self->circle_ref[k].p = self;
        self->circle_ref[k].k = k;
        ok = ok && nlopt_add_inequality_constraint(self->opt, hf_bl_circle, &self->circle_ref[k],
                                                   1e-12) > 0;
    }
    for (size_t k = 0; k < 2 * self->n_cone; ++k) {
        self->cone_ref[k].p = self;
        self->cone_ref[k].k = k;
        ok = ok &&
             nlopt_add_inequality_constraint(self->opt, hf_bl_cone, &self->cone_ref[k], 1e-12) > 0;
    }
    ok = ok && nlopt_set_ftol_rel(self->opt, self->ftol_rel) > 0;
    ok = ok && nlopt_set_xtol_rel(self->opt, 1e-10) > 0;
    ok = ok && nlopt_set_maxeval(self->opt, 1000) > 0;
    if (!ok) {
        hf_bl_slsqp_free(self);
        return -1;
    }
    return 0;
}

double hf_bl_slsqp_solve(hf_bl_slsqp_t *self, const double tau[3], double *f)
{
    for (size_t r = 0; r < 3; ++r) {
        self->tau_n[r] = tau[r] / self->tau_scale[r];
    }
    // Cold start: the origin, clipped into the bounds.
    for (size_t j = 0; j < self->m; ++j) {
        self->x[j] = fmin(fmax(0.0, self->lo_n[j]), self->hi_n[j]);
    }
    double minf = 0.0;
    self->last_result = (int)nlopt_optimize(self->opt, self->x, &minf);
    self->last_evals = nlopt_get_numevals(self->opt);
    double cost = 0.0;
    for (size_t j = 0; j < self->m; ++j) {
        f[j] = self->x[j] * self->scale[j];
        cost += self->w[j] * f[j] * f[j];
    }
    return self->last_result < 0 ? (double)NAN : cost;
}

double hf_bl_slsqp_residual(const hf_bl_slsqp_t *self, const double tau[3], const double *f)
{
    double worst = 0.0;
    for (size_t r = 0; r < 3; ++r) {
        double s = -tau[r];
        for (size_t j = 0; j < self->m; ++j) {
            s += self->t[r][j] * f[j];
        }
        worst = fmax(worst, fabs(s) / self->tau_scale[r]);
    }
    return worst;
}

void hf_bl_slsqp_free(hf_bl_slsqp_t *self)
{
    if (self->opt) {
        nlopt_destroy(self->opt);
    }
    self->opt = NULL;
}
