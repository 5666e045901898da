// Inverse-CDF draw from a tabulated cumulative spectrum, shared by the wave and the gust
// realisations (equal-energy components at random frequencies).
#pragma once

#include <algorithm>
#include <cstddef>
#include <vector>

namespace hfplant
{

/// Where `target` (0..cdf.back()) falls in a cumulative table cdf[0..n] (cdf[0] = 0,
/// non-decreasing): the interval i (1..n, between grid points i-1 and i) and the fraction
/// 0..1 across it (0.5 in an empty interval). The caller interpolates its own grid.
struct CdfDraw {
    std::size_t i;
    double frac;
};

inline CdfDraw cdf_draw(const std::vector<double> &cdf, double target)
{
    auto it = std::lower_bound(cdf.begin() + 1, cdf.end(), target);
    if (it == cdf.end()) {
        it = cdf.end() - 1;
    }
    const std::size_t i = static_cast<std::size_t>(it - cdf.begin());
    const double span = cdf[i] - cdf[i - 1];
    return {i, span > 0.0 ? (target - cdf[i - 1]) / span : 0.5};
}

} // namespace hfplant
