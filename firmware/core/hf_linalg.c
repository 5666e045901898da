/// @file hf_linalg.c
#include "hf_linalg.h"
#include "hf_math.h"

hf_status_t hf_chol3_factor(const hf_mat3_t *a, hf_real_t tol_rel, hf_mat3_t *l)
{
    const hf_real_t dmax = hf_max(hf_max(a->m[0][0], a->m[1][1]), a->m[2][2]);
    if (!hf_isfinite(dmax) || !(dmax > HF_R(0.0))) {
        return HF_E_SINGULAR;
    }
    const hf_real_t tol = tol_rel * dmax;
    for (uint32_t j = 0; j < HF_DOF; ++j) {
        hf_real_t d = a->m[j][j];
        for (uint32_t k = 0; k < j; ++k) {
            d -= l->m[j][k] * l->m[j][k];
        }
        /* The negated test also catches NaN. */
        if (!(d > tol)) {
            return HF_E_SINGULAR;
        }
        const hf_real_t ljj = hf_sqrt(d);
        l->m[j][j] = ljj;
        for (uint32_t i = j + 1U; i < HF_DOF; ++i) {
            hf_real_t s = a->m[i][j];
            for (uint32_t k = 0; k < j; ++k) {
                s -= l->m[i][k] * l->m[j][k];
            }
            l->m[i][j] = s / ljj;
            /* a_ii = sum_k l_ik^2 for a positive definite a: an entry with l_ij^2 > a_ii makes
             * the pivot of row i negative, so a is not positive definite. Returned here (the
             * outcome the pivot test of row i would give, tol >= 0), this also bounds every
             * |l_ij| by sqrt(a_ii) for Frama-C EVA (docs/eva.md). The negated test catches NaN. */
            if (!(hf_fabs(l->m[i][j]) <= hf_sqrt(hf_max(a->m[i][i], HF_R(0.0))))) {
                return HF_E_SINGULAR;
            }
        }
        for (uint32_t i = 0; i < j; ++i) {
            l->m[i][j] = HF_R(0.0);
        }
    }
    return HF_OK;
}

void hf_chol3_solve(const hf_mat3_t *l, const hf_real_t b[HF_DOF], hf_real_t x[HF_DOF])
{
    /* Forward substitution L z = b, then back substitution L^T x = z, written out for 3x3
     * (also avoids a down-counting loop that GCC 12 -O2 mis-optimised in the float build). */
    const hf_real_t z0 = b[0] / l->m[0][0];
    const hf_real_t z1 = (b[1] - l->m[1][0] * z0) / l->m[1][1];
    const hf_real_t z2 = (b[2] - l->m[2][0] * z0 - l->m[2][1] * z1) / l->m[2][2];
    const hf_real_t x2 = z2 / l->m[2][2];
    const hf_real_t x1 = (z1 - l->m[2][1] * x2) / l->m[1][1];
    const hf_real_t x0 = (z0 - l->m[1][0] * x1 - l->m[2][0] * x2) / l->m[0][0];
    x[0] = x0;
    x[1] = x1;
    x[2] = x2;
}

void hf_chol3_inverse(const hf_mat3_t *l, hf_mat3_t *inv)
{
    for (uint32_t j = 0; j < HF_DOF; ++j) {
        hf_real_t e[HF_DOF] = {HF_R(0.0), HF_R(0.0), HF_R(0.0)};
        hf_real_t x[HF_DOF];
        e[j] = HF_R(1.0);
        hf_chol3_solve(l, e, x);
        for (uint32_t i = 0; i < HF_DOF; ++i) {
            inv->m[i][j] = x[i];
        }
    }
    /* Symmetrise: the three solves round differently. */
    for (uint32_t i = 0; i < HF_DOF; ++i) {
        for (uint32_t j = i + 1U; j < HF_DOF; ++j) {
            const hf_real_t s = HF_R(0.5) * (inv->m[i][j] + inv->m[j][i]);
            inv->m[i][j] = s;
            inv->m[j][i] = s;
        }
    }
}

void hf_sym3_eig(const hf_mat3_t *a, hf_real_t w[HF_DOF], hf_mat3_t *v)
{
    hf_mat3_t b;
    for (uint32_t i = 0; i < HF_DOF; ++i) {
        for (uint32_t j = 0; j < HF_DOF; ++j) {
            b.m[i][j] = HF_R(0.5) * (a->m[i][j] + a->m[j][i]);
            v->m[i][j] = (i == j) ? HF_R(1.0) : HF_R(0.0);
        }
    }
    for (uint32_t sweep = 0; sweep < HF_LINALG_JACOBI_SWEEPS; ++sweep) {
        const hf_real_t off = hf_fabs(b.m[0][1]) + hf_fabs(b.m[0][2]) + hf_fabs(b.m[1][2]);
        const hf_real_t dia = hf_fabs(b.m[0][0]) + hf_fabs(b.m[1][1]) + hf_fabs(b.m[2][2]);
        if (!(off > HF_REAL_EPS * HF_R(0.01) * dia)) {
            break;
        }
        for (uint32_t p = 0; p < HF_DOF - 1U; ++p) {
            for (uint32_t q = p + 1U; q < HF_DOF; ++q) {
                const hf_real_t apq = b.m[p][q];
                if (!(hf_fabs(apq) > HF_R(1e-30) * dia)) {
                    continue;
                }
                /* Jacobi rotation zeroing b[p][q] (Golub & Van Loan, Alg. 8.5.1). */
                const hf_real_t theta = (b.m[q][q] - b.m[p][p]) / (HF_R(2.0) * apq);
                const hf_real_t sgn = theta >= HF_R(0.0) ? HF_R(1.0) : HF_R(-1.0);
                const hf_real_t t = sgn / (hf_fabs(theta) + hf_sqrt(theta * theta + HF_R(1.0)));
                const hf_real_t c = HF_R(1.0) / hf_sqrt(t * t + HF_R(1.0));
                const hf_real_t s = t * c;
                for (uint32_t k = 0; k < HF_DOF; ++k) {
                    const hf_real_t bkp = b.m[k][p];
                    const hf_real_t bkq = b.m[k][q];
                    b.m[k][p] = c * bkp - s * bkq;
                    b.m[k][q] = s * bkp + c * bkq;
                }
                for (uint32_t k = 0; k < HF_DOF; ++k) {
                    const hf_real_t bpk = b.m[p][k];
                    const hf_real_t bqk = b.m[q][k];
                    b.m[p][k] = c * bpk - s * bqk;
                    b.m[q][k] = s * bpk + c * bqk;
                }
                for (uint32_t k = 0; k < HF_DOF; ++k) {
                    const hf_real_t vkp = v->m[k][p];
                    const hf_real_t vkq = v->m[k][q];
                    v->m[k][p] = c * vkp - s * vkq;
                    v->m[k][q] = s * vkp + c * vkq;
                }
            }
        }
    }
    for (uint32_t i = 0; i < HF_DOF; ++i) {
        w[i] = b.m[i][i];
    }
    /* Sort descending (selection sort on three entries), permuting the eigenvector columns. */
    for (uint32_t i = 0; i < HF_DOF - 1U; ++i) {
        uint32_t best = i;
        for (uint32_t j = i + 1U; j < HF_DOF; ++j) {
            if (w[j] > w[best]) {
                best = j;
            }
        }
        if (best != i) {
            const hf_real_t tw = w[i];
            w[i] = w[best];
            w[best] = tw;
            for (uint32_t k = 0; k < HF_DOF; ++k) {
                const hf_real_t tv = v->m[k][i];
                v->m[k][i] = v->m[k][best];
                v->m[k][best] = tv;
            }
        }
    }
}

uint32_t hf_sym3_pinv(const hf_mat3_t *a, hf_real_t tol_rel, hf_mat3_t *pinv)
{
    hf_real_t w[HF_DOF];
    hf_mat3_t v;
    for (uint32_t i = 0; i < HF_DOF; ++i) {
        for (uint32_t j = 0; j < HF_DOF; ++j) {
            pinv->m[i][j] = HF_R(0.0);
        }
    }
    for (uint32_t i = 0; i < HF_DOF; ++i) {
        for (uint32_t j = 0; j < HF_DOF; ++j) {
            if (!hf_isfinite(a->m[i][j])) {
                return 0;
            }
        }
    }
    hf_sym3_eig(a, w, &v);
    /* The largest eigenvalue is at least the largest diagonal entry (a Rayleigh quotient; each
     * Jacobi rotation only raises the larger of its two diagonal entries), so below half of it
     * the decomposition failed. The test also bounds 1 / w[k] below for Frama-C EVA. */
    const hf_real_t dmax = hf_max(hf_max(a->m[0][0], a->m[1][1]), a->m[2][2]);
    if (!(w[0] > HF_R(0.0)) || !(w[0] >= HF_R(0.5) * dmax)) {
        return 0;
    }
    uint32_t rank = 0;
    for (uint32_t k = 0; k < HF_DOF; ++k) {
        if (!(w[k] > tol_rel * w[0])) {
            continue;
        }
        ++rank;
        const hf_real_t inv = HF_R(1.0) / w[k];
        for (uint32_t i = 0; i < HF_DOF; ++i) {
            for (uint32_t j = 0; j < HF_DOF; ++j) {
                pinv->m[i][j] += v.m[i][k] * v.m[j][k] * inv;
            }
        }
    }
    return rank;
}

void hf_mat3_vec(const hf_mat3_t *a, const hf_real_t x[HF_DOF], hf_real_t y[HF_DOF])
{
    for (uint32_t i = 0; i < HF_DOF; ++i) {
        y[i] = a->m[i][0] * x[0] + a->m[i][1] * x[1] + a->m[i][2] * x[2];
    }
}
