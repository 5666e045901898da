/// @file hf_geometry.c
#include "hf_geometry.h"
#include "hf_math.h"

static void set_col(hf_cfgmat_t *self, uint32_t j, hf_real_t a, hf_real_t b, hf_real_t c)
{
    self->t[0][j] = a;
    self->t[1][j] = b;
    self->t[2][j] = c;
}

hf_status_t hf_cfgmat_build(hf_cfgmat_t *self, const hf_vessel_t *vessel)
{
    if (self == NULL || vessel == NULL || vessel->n_thrusters > HF_MAX_THRUSTERS) {
        return HF_E_ARG;
    }
    uint32_t m = 0;
    for (uint32_t i = 0; i < vessel->n_thrusters; ++i) {
        const hf_thruster_cfg_t *th = &vessel->thr[i];
        if (!hf_isfinite(th->x_m) || !hf_isfinite(th->y_m) || !hf_isfinite(th->direction_rad)) {
            return HF_E_ARG;
        }
        self->thr_col[i] = (uint8_t)m;
        switch (th->type) {
        case HF_THR_TUNNEL:
        case HF_THR_FIXED: {
            /* Snap the rounding residue of cos/sin at multiples of 90 deg (cos(pi/2) =
             * 6e-17) to an exact zero, so a tunnel's column has no phantom surge entry. */
            hf_real_t ca = hf_cos(th->direction_rad);
            hf_real_t sa = hf_sin(th->direction_rad);
            ca = hf_fabs(ca) < HF_R(4.0) * HF_REAL_EPS ? HF_R(0.0) : ca;
            sa = hf_fabs(sa) < HF_R(4.0) * HF_REAL_EPS ? HF_R(0.0) : sa;
            if (m + 1U > HF_MAX_GEN) {
                return HF_E_CAPACITY;
            }
            set_col(self, m, ca, sa, th->x_m * sa - th->y_m * ca);
            self->col_thr[m] = (uint8_t)i;
            self->col_kind[m] = HF_COL_AXIAL;
            self->thr_ncol[i] = 1;
            m += 1U;
            break;
        }
        case HF_THR_AZIMUTH:
        case HF_THR_MAIN_RUDDER:
            if (m + 2U > HF_MAX_GEN) {
                return HF_E_CAPACITY;
            }
            set_col(self, m, HF_R(1.0), HF_R(0.0), -th->y_m);
            set_col(self, m + 1U, HF_R(0.0), HF_R(1.0), th->x_m);
            self->col_thr[m] = (uint8_t)i;
            self->col_thr[m + 1U] = (uint8_t)i;
            self->col_kind[m] = HF_COL_FX;
            self->col_kind[m + 1U] = HF_COL_FY;
            self->thr_ncol[i] = 2;
            m += 2U;
            break;
        case HF_THR_VERTICAL:
            self->thr_ncol[i] = 0;
            break;
        case HF_THR_TYPE_COUNT:
        default:
            return HF_E_CONFIG;
        }
    }
    self->m = m;
    return HF_OK;
}

hf_col_mask_t hf_cfgmat_columns_of(const hf_cfgmat_t *self, hf_thr_mask_t thr_mask)
{
    hf_col_mask_t cols = 0;
    for (uint32_t j = 0; j < self->m; ++j) {
        if ((thr_mask >> self->col_thr[j]) & 1U) {
            cols |= (hf_col_mask_t)1 << j;
        }
    }
    return cols;
}

uint32_t hf_cfgmat_rank(const hf_cfgmat_t *self, hf_col_mask_t col_mask)
{
    /* Rank of the 3 x k matrix by row reduction on the columns in col_mask; the tolerance is
     * relative to the largest entry so that metres and newtons mix safely. The `loop unroll`
     * comments are for Frama-C EVA (docs/eva.md): it then follows every column on its own. */
    hf_real_t a[HF_DOF][HF_MAX_GEN];
    uint32_t k = 0;
    hf_real_t scale[HF_DOF] = {HF_R(0.0), HF_R(0.0), HF_R(0.0)};
    /*@ loop unroll HF_MAX_GEN; */
    for (uint32_t j = 0; j < self->m; ++j) {
        if ((col_mask >> j) & 1U) {
            /*@ loop unroll HF_DOF; */
            for (uint32_t r = 0; r < HF_DOF; ++r) {
                a[r][k] = self->t[r][j];
                scale[r] = hf_max(scale[r], hf_fabs(self->t[r][j]));
            }
            ++k;
        }
    }
    /* Row-scale so that each axis (force vs moment) counts equally. */
    /*@ loop unroll HF_DOF; */
    for (uint32_t r = 0; r < HF_DOF; ++r) {
        /*@ loop unroll HF_MAX_GEN; */
        for (uint32_t j = 0; j < k; ++j) {
            a[r][j] = scale[r] > HF_R(0.0) ? a[r][j] / scale[r] : HF_R(0.0);
        }
    }
    uint32_t rank = 0;
    /*@ loop unroll HF_MAX_GEN; */
    for (uint32_t col = 0; col < k && rank < HF_DOF; ++col) {
        uint32_t piv = rank;
        /*@ loop unroll HF_DOF; */
        for (uint32_t r = rank + 1U; r < HF_DOF; ++r) {
            if (hf_fabs(a[r][col]) > hf_fabs(a[piv][col])) {
                piv = r;
            }
        }
        if (hf_fabs(a[piv][col]) <= HF_R(1e-6)) {
            continue;
        }
        /*@ loop unroll HF_MAX_GEN; */
        for (uint32_t j = 0; j < k; ++j) {
            const hf_real_t tmp = a[rank][j];
            a[rank][j] = a[piv][j];
            a[piv][j] = tmp;
        }
        /*@ loop unroll HF_DOF; */
        for (uint32_t r = rank + 1U; r < HF_DOF; ++r) {
            const hf_real_t f = a[r][col] / a[rank][col];
            /*@ loop unroll HF_MAX_GEN; */
            for (uint32_t j = col; j < k; ++j) {
                a[r][j] -= f * a[rank][j];
            }
        }
        ++rank;
    }
    return rank;
}

hf_thr_mask_t hf_vessel_group_mask(const hf_vessel_t *vessel, int32_t power_group)
{
    hf_thr_mask_t mask = 0;
    for (uint32_t i = 0; i < vessel->n_thrusters; ++i) {
        if (vessel->thr[i].power_group == power_group) {
            mask |= (hf_thr_mask_t)1U << i;
        }
    }
    return mask;
}

int32_t hf_vessel_find_id(const hf_vessel_t *vessel, int32_t id)
{
    for (uint32_t i = 0; i < vessel->n_thrusters; ++i) {
        if (vessel->thr[i].id == id) {
            return (int32_t)i;
        }
    }
    return -1;
}
