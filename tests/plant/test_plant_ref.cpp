// The plant against scipy reference vectors (tests/plant/ref/gen_ref_plant.py -> ref_plant.hpp):
// JONSWAP normalised by scipy.integrate.quad over (0, inf), cross-flow integrals of eq. 10-11 by
// adaptive quadrature.
#include "hfplant/hull.hpp"
#include "hfplant/waves.hpp"

#include "ref/ref_plant.hpp"

#include <gtest/gtest.h>

#include <cmath>

using namespace hfplant;

TEST(plant_ref, test_jonswap__matches_scipy_normalised_spectrum)
{
    for (int g = 0; g < 3; ++g) {
        const Jonswap S(2.0, 10.0, hfplant_ref::kJonswapGamma[g]);
        for (int i = 0; i < hfplant_ref::kJonswapN; ++i) {
            const double ref = hfplant_ref::kJonswapS[g][i];
            EXPECT_NEAR(S(hfplant_ref::kJonswapW[i]), ref, 1e-6 * ref + 1e-15)
                << "gamma " << hfplant_ref::kJonswapGamma[g] << " w " << hfplant_ref::kJonswapW[i];
        }
    }
}

TEST(plant_ref, test_crossflow__matches_scipy_quadrature)
{
    const double L = hfplant_ref::kCrossflowL;
    for (int k = 0; k < hfplant_ref::kCrossflowN; ++k) {
        const double v = hfplant_ref::kCrossflow[k][0], r = hfplant_ref::kCrossflow[k][1];
        double i2, i6;
        crossflow_integrals(v, r, L, i2, i6);
        const double scale = L * (v * v + (r * L) * (r * L));
        EXPECT_NEAR(i2, hfplant_ref::kCrossflow[k][2], 1e-10 * scale) << "v " << v << " r " << r;
        EXPECT_NEAR(i6, hfplant_ref::kCrossflow[k][3], 1e-10 * scale * L)
            << "v " << v << " r " << r;
    }
}
