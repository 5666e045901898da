/// @file hf_geometry.h
/// Vessel geometry -> configuration matrix T (3 x m) over generalised thrusts, the effectiveness
/// part of allocation, kept apart from the methods (PX4's ActuatorEffectiveness vs allocators).
///
/// Columns, per thruster in file order (vertical thrusters give none):
///  - TUNNEL, FIXED: one column HF_COL_AXIAL, thrust along direction_rad:
///        [cos a, sin a, x sin a - y cos a]^T
///  - AZIMUTH, MAIN_RUDDER: two columns HF_COL_FX = [1, 0, -y]^T and HF_COL_FY = [0, 1, x]^T
/// tau = [X (N), Y (N), N (N m)]^T = T f.
#ifndef HF_GEOMETRY_H
#define HF_GEOMETRY_H

#include "hf_vessel.h"

#ifdef __cplusplus
extern "C" {
#endif

/// Kind of a generalised-thrust column.
typedef enum { HF_COL_AXIAL = 0, HF_COL_FX = 1, HF_COL_FY = 2 } hf_col_kind_t;

/// Configuration matrix and the column <-> thruster maps.
typedef struct {
    uint32_t m;                         ///< number of columns (generalised thrusts)
    hf_real_t t[HF_DOF][HF_MAX_GEN];    ///< T, row-major, columns 0..m-1 valid
    uint8_t col_thr[HF_MAX_GEN];        ///< column -> thruster index (into hf_vessel_t.thr)
    uint8_t col_kind[HF_MAX_GEN];       ///< column -> hf_col_kind_t
    uint8_t thr_col[HF_MAX_THRUSTERS];  ///< thruster -> first column (valid if thr_ncol > 0)
    uint8_t thr_ncol[HF_MAX_THRUSTERS]; ///< thruster -> 0, 1 or 2 columns
} hf_cfgmat_t;

/// Build T from the vessel. Returns HF_E_ARG on NULL or a non-finite geometry value,
/// HF_E_CAPACITY if the columns would exceed HF_MAX_GEN. Cost: O(n_thrusters).
hf_status_t hf_cfgmat_build(hf_cfgmat_t *self, const hf_vessel_t *vessel);

/// Column mask (bit j = column j of T) of the thrusters in thr_mask (bit i = thruster index i):
/// the one conversion between the two kinds of set. Vertical thrusters have no column.
hf_col_mask_t hf_cfgmat_columns_of(const hf_cfgmat_t *self, hf_thr_mask_t thr_mask);

/// Rank of T restricted to the columns in col_mask (0..3), by Gaussian elimination with a
/// relative tolerance. Used to refuse layouts that cannot act in surge, sway and yaw.
uint32_t hf_cfgmat_rank(const hf_cfgmat_t *self, hf_col_mask_t col_mask);

/// Thruster mask (bit i = thruster index i) of the thrusters in the given power group.
hf_thr_mask_t hf_vessel_group_mask(const hf_vessel_t *vessel, int32_t power_group);

/// Index of the thruster with this id, or -1.
int32_t hf_vessel_find_id(const hf_vessel_t *vessel, int32_t id);

#ifdef __cplusplus
}
#endif
#endif
