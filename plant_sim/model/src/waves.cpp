// Waves: JONSWAP, discretisation, slow drift ([DP-tanker] eq. 13), WF motion.
#include "hfplant/waves.hpp"

#include "cdf_draw.hpp"

#include <algorithm>
#include <cmath>
#include <random>

namespace hfplant
{

namespace
{

constexpr double kPi = 3.14159265358979323846;

double interp(const std::vector<double> &x, const std::vector<double> &y, double xv)
{
    if (x.empty() || !(xv >= x.front()) || !(xv <= x.back())) {
        return 0.0;
    }
    auto it = std::upper_bound(x.begin(), x.end(), xv);
    if (it == x.end()) {
        return y.back();
    }
    const std::size_t i = static_cast<std::size_t>(it - x.begin());
    if (i == 0) {
        return y.front();
    }
    const double t = (xv - x[i - 1]) / (x[i] - x[i - 1]);
    return y[i - 1] + t * (y[i] - y[i - 1]);
}

double sinc_half(double x)
{
    // sin(x/2) / (x/2); series near 0
    const double h = 0.5 * x;
    if (std::fabs(h) < 1e-4) {
        return 1.0 - h * h / 6.0;
    }
    return std::sin(h) / h;
}

} // namespace

// ---- JONSWAP ---------------------------------------------------------------------------------

Jonswap::Jonswap(double hs_m, double tp_s, double gamma)
    : hs_(hs_m), wp_(0.0), gamma_(gamma), scale_(0.0)
{
    if (!std::isfinite(hs_m) || hs_m < 0.0) {
        throw Error("waves: hs_m must be finite and >= 0");
    }
    if (!std::isfinite(tp_s) || tp_s <= 0.0) {
        throw Error("waves: tp_s must be finite and > 0");
    }
    if (!std::isfinite(gamma) || gamma < 1.0 || gamma > 10.0) {
        throw Error("waves: gamma must be in [1, 10]");
    }
    wp_ = 2.0 * kPi / tp_s;
    // m0 of the unscaled shape: Simpson on [0.1 wp, 10 wp] (below: < 1e-5000 of the peak) and
    // the analytic omega^-5 tail above (the peak enhancement is 1 there to 1e-300).
    const int n = 20000;
    const double a = 0.1 * wp_, b = 10.0 * wp_, h = (b - a) / n;
    double s = shape(a) + shape(b);
    for (int i = 1; i < n; ++i) {
        s += shape(a + i * h) * ((i % 2) ? 4.0 : 2.0);
    }
    double m0 = s * h / 3.0;
    // tail: shape ~ w^-5 exp(-1.25 (wp/w)^4) ~ w^-5 (1 - 1.25e-4): integral b^-4/4
    m0 += std::pow(b, -4.0) / 4.0 * std::exp(-1.25 * std::pow(wp_ / b, 4.0));
    scale_ = (hs_ * hs_ / 16.0) / m0;
}

double Jonswap::shape(double w) const
{
    if (!(w > 0.0) || !std::isfinite(w)) {
        return 0.0;
    }
    const double x = wp_ / w;
    const double sigma = (w <= wp_) ? 0.07 : 0.09;
    const double d = (w - wp_) / (sigma * wp_);
    const double x4 = x * x * x * x;
    const double base = std::exp(-1.25 * x4) / (w * w * w * w * w);
    if (gamma_ == 1.0) {
        return base;
    }
    return base * std::pow(gamma_, std::exp(-0.5 * d * d));
}

double Jonswap::operator()(double w) const
{
    return scale_ * shape(w);
}

std::vector<WaveComponent> discretise(const Environment &env)
{
    std::vector<WaveComponent> out;
    if (!std::isfinite(env.hs_m) || env.hs_m < 0.0) {
        throw Error("environment: hs_m must be finite and >= 0");
    }
    if (env.hs_m == 0.0) {
        return out;
    }
    const Jonswap S(env.hs_m, env.tp_s, env.gamma);
    if (env.wave_components < 1 || env.wave_components > HF_PLANT_MAX_WAVE_COMPONENTS) {
        throw Error("environment: wave_components must be in 1.." +
                    std::to_string(HF_PLANT_MAX_WAVE_COMPONENTS));
    }
    double lo = env.omega_min_rad_s, hi = env.omega_max_rad_s;
    if (!std::isfinite(lo) || !std::isfinite(hi) || lo < 0.0 || hi < 0.0) {
        throw Error("environment: omega_min/omega_max must be finite and >= 0");
    }
    if (lo == 0.0) {
        lo = 0.5 * S.omega_peak();
    }
    if (hi == 0.0) {
        hi = 3.5 * S.omega_peak();
    }
    if (!(hi > lo)) {
        throw Error("environment: omega_max must exceed omega_min");
    }
    // Equal-energy random frequencies: each of the n components carries m0_band / n of the
    // band's variance (A = sqrt(2 m0_band / n)), its frequency drawn independently from the
    // spectrum's own density S / m0_band (inverse of its cumulative integral, trapezoid on a
    // fine grid). Independent draws make the expected line spectrum of every sum and difference
    // frequency the continuous one, down to 0 rad/s (a slow-drift force reaches below the DP
    // resonance); equal bins put no pair closer than about half a bin.
    const int n = env.wave_components;
    const int grid = 8192;
    std::vector<double> wg(grid + 1), cdf(grid + 1);
    const double h = (hi - lo) / grid;
    cdf[0] = 0.0;
    wg[0] = lo;
    double prev = S(lo);
    for (int i = 1; i <= grid; ++i) {
        wg[static_cast<std::size_t>(i)] = lo + i * h;
        const double cur = S(wg[static_cast<std::size_t>(i)]);
        cdf[static_cast<std::size_t>(i)] =
            cdf[static_cast<std::size_t>(i - 1)] + 0.5 * (prev + cur) * h;
        prev = cur;
    }
    const double m0 = cdf.back();
    if (!(m0 > 0.0)) {
        throw Error("environment: the wave spectrum has no energy in [omega_min, omega_max]");
    }
    const double amp = std::sqrt(2.0 * m0 / n);
    // No two components closer than one cycle per 3-hour record (2 pi / 10800 s): every
    // difference frequency then completes a cycle within a record instead of posing as a
    // mean offset. A draw that violates it is redrawn (bounded; the band holds thousands).
    const double min_gap = std::min(2.0 * kPi / 10800.0, 0.1 * (hi - lo) / n);
    std::mt19937_64 rng(env.wave_seed);
    std::uniform_real_distribution<double> u01(0.0, 1.0);
    out.reserve(static_cast<std::size_t>(n));
    for (int j = 0; j < n; ++j) {
        WaveComponent c{};
        for (int attempt = 0; attempt < 1000; ++attempt) {
            const CdfDraw d = cdf_draw(cdf, u01(rng) * m0);
            c.omega_rad_s = wg[d.i - 1] + d.frac * h;
            bool clear = true;
            for (const auto &o : out) {
                if (std::fabs(o.omega_rad_s - c.omega_rad_s) < min_gap) {
                    clear = false;
                    break;
                }
            }
            if (clear) {
                break;
            }
        }
        c.amplitude_m = amp;
        c.phase_rad = 2.0 * kPi * u01(rng);
        c.k_rad_m = c.omega_rad_s * c.omega_rad_s / kGravity;
        out.push_back(c);
    }
    std::sort(out.begin(), out.end(), [](const WaveComponent &a, const WaveComponent &b) {
        return a.omega_rad_s < b.omega_rad_s;
    });
    return out;
}

double wave_elevation(const std::vector<WaveComponent> &c, double t)
{
    double z = 0.0;
    for (const auto &w : c) {
        z += w.amplitude_m * std::cos(w.omega_rad_s * t + w.phase_rad);
    }
    return z;
}

// ---- drift coefficients ----------------------------------------------------------------------

double drift_coeff(const DriftParams &p, int dof, double omega)
{
    const std::vector<double> &y = dof == 0 ? p.dx_N_m2 : (dof == 1 ? p.dy_N_m2 : p.dn_Nm_m2);
    return interp(p.omega_rad_s, y, omega);
}

double drift_heading(const DriftParams &p, int dof, double psi_r)
{
    // wrap to [-pi, pi), then fold to [0, pi] with the port/starboard symmetry
    double a = std::remainder(psi_r, 2.0 * kPi);
    double sign = 1.0;
    if (a < 0.0) {
        a = -a;
        sign = (dof == 0) ? 1.0 : -1.0;
    }
    const std::vector<double> &y = dof == 0 ? p.hx : (dof == 1 ? p.hy : p.hn);
    return sign * interp(p.psi_rad, y, a);
}

// ---- slow drift ------------------------------------------------------------------------------

SlowDrift::SlowDrift(const std::vector<WaveComponent> &comps, const DriftParams &p,
                     SecondOrder mode, double dt_sample_s)
    : mode_(mode), dt_(dt_sample_s), c_(comps)
{
    if (!std::isfinite(dt_sample_s) || dt_sample_s <= 0.0) {
        throw Error("slow drift: sample interval must be > 0");
    }
    if (mode_ == SecondOrder::None || c_.empty()) {
        mode_ = SecondOrder::None;
        return;
    }
    const std::size_t n = c_.size();
    std::vector<double> d[3];
    for (int i = 0; i < 3; ++i) {
        d[i].resize(n);
        for (std::size_t j = 0; j < n; ++j) {
            d[i][j] = drift_coeff(p, i, c_[j].omega_rad_s);
        }
    }
    for (std::size_t j = 0; j < n; ++j) {
        const double a2 = c_[j].amplitude_m * c_[j].amplitude_m;
        for (int i = 0; i < 3; ++i) {
            mean_[static_cast<std::size_t>(i)] += a2 * d[i][j];
        }
    }
    if (mode_ == SecondOrder::Newman) {
        dx_ = d[0];
        dy_ = d[1];
        dn_ = d[2];
        qr_.resize(n);
        qi_.resize(n);
        sr_.resize(n);
        si_.resize(n);
        for (std::size_t j = 0; j < n; ++j) {
            sr_[j] = std::cos(c_[j].omega_rad_s * dt_);
            si_[j] = std::sin(c_[j].omega_rad_s * dt_);
        }
    } else {
        const std::size_t np = n * (n - 1) / 2;
        for (auto *v : {&pr_, &pi_, &rr_, &ri_, &cr_, &ci_, &wx_, &wy_, &wn_, &wd_, &ed_}) {
            v->reserve(np);
        }
        for (std::size_t j = 0; j < n; ++j) {
            for (std::size_t k = 0; k < j; ++k) {
                const double wd = c_[j].omega_rad_s - c_[k].omega_rad_s;
                const double dk = c_[j].k_rad_m - c_[k].k_rad_m;
                const double amp =
                    2.0 * c_[j].amplitude_m * c_[k].amplitude_m * sinc_half(dk * p.qtf_length_m);
                // q = amp/2-weights * exp(i wd tau); term = qR cos + qI sin = Re(conj(q) z)
                const double ph = wd * p.qtf_lag_s;
                cr_.push_back(amp * std::cos(ph));
                ci_.push_back(-amp * std::sin(ph));
                wx_.push_back(0.5 * (d[0][j] + d[0][k]));
                wy_.push_back(0.5 * (d[1][j] + d[1][k]));
                wn_.push_back(0.5 * (d[2][j] + d[2][k]));
                rr_.push_back(std::cos(wd * dt_));
                ri_.push_back(std::sin(wd * dt_));
                wd_.push_back(wd);
                ed_.push_back(c_[j].phase_rad - c_[k].phase_rad);
                pr_.push_back(0.0);
                pi_.push_back(0.0);
            }
        }
    }
    seed_phasors(0);
}

void SlowDrift::seed_phasors(int64_t g)
{
    const double t = static_cast<double>(g) * dt_;
    if (mode_ == SecondOrder::Full) {
        for (std::size_t q = 0; q < pr_.size(); ++q) {
            const double a = std::fmod(wd_[q] * t, 2.0 * kPi) + ed_[q];
            pr_[q] = std::cos(a);
            pi_[q] = std::sin(a);
        }
    } else if (mode_ == SecondOrder::Newman) {
        for (std::size_t j = 0; j < c_.size(); ++j) {
            const double a = std::fmod(c_[j].omega_rad_s * t, 2.0 * kPi) + c_[j].phase_rad;
            qr_[j] = std::cos(a);
            qi_[j] = std::sin(a);
        }
    }
    g_ = g;
    since_seed_ = 0;
}

void SlowDrift::advance_one()
{
    if (mode_ == SecondOrder::Full) {
        const std::size_t n = pr_.size();
        double *__restrict zr = pr_.data();
        double *__restrict zi = pi_.data();
        const double *__restrict rr = rr_.data();
        const double *__restrict ri = ri_.data();
#pragma omp simd
        for (std::size_t q = 0; q < n; ++q) {
            const double a = zr[q] * rr[q] - zi[q] * ri[q];
            const double b = zr[q] * ri[q] + zi[q] * rr[q];
            zr[q] = a;
            zi[q] = b;
        }
    } else {
        for (std::size_t j = 0; j < qr_.size(); ++j) {
            const double a = qr_[j] * sr_[j] - qi_[j] * si_[j];
            const double b = qr_[j] * si_[j] + qi_[j] * sr_[j];
            qr_[j] = a;
            qi_[j] = b;
        }
    }
    ++g_;
    if (++since_seed_ >= 2048) {
        seed_phasors(g_);
    }
}

std::array<double, 3> SlowDrift::advance_and_sum()
{
    const std::size_t n = pr_.size();
    double *__restrict zr = pr_.data();
    double *__restrict zi = pi_.data();
    const double *__restrict rr = rr_.data();
    const double *__restrict ri = ri_.data();
    const double *__restrict cr = cr_.data();
    const double *__restrict ci = ci_.data();
    const double *__restrict wx = wx_.data();
    const double *__restrict wy = wy_.data();
    const double *__restrict wn = wn_.data();
    double sx = 0.0, sy = 0.0, sn = 0.0;
#pragma omp simd reduction(+ : sx, sy, sn)
    for (std::size_t q = 0; q < n; ++q) {
        const double a = zr[q] * rr[q] - zi[q] * ri[q];
        const double b = zr[q] * ri[q] + zi[q] * rr[q];
        zr[q] = a;
        zi[q] = b;
        const double t = cr[q] * a - ci[q] * b;
        sx += wx[q] * t;
        sy += wy[q] * t;
        sn += wn[q] * t;
    }
    ++g_;
    ++since_seed_;
    return {mean_[0] + sx, mean_[1] + sy, mean_[2] + sn};
}

std::array<double, 3> SlowDrift::sum_now() const
{
    std::array<double, 3> s = mean_;
    if (mode_ == SecondOrder::Full) {
        const std::size_t n = pr_.size();
        const double *__restrict zr = pr_.data();
        const double *__restrict zi = pi_.data();
        const double *__restrict cr = cr_.data();
        const double *__restrict ci = ci_.data();
        const double *__restrict wx = wx_.data();
        const double *__restrict wy = wy_.data();
        const double *__restrict wn = wn_.data();
        double sx = 0.0, sy = 0.0, sn = 0.0;
#pragma omp simd reduction(+ : sx, sy, sn)
        for (std::size_t q = 0; q < n; ++q) {
            const double t = cr[q] * zr[q] - ci[q] * zi[q];
            sx += wx[q] * t;
            sy += wy[q] * t;
            sn += wn[q] * t;
        }
        s[0] += sx;
        s[1] += sy;
        s[2] += sn;
    } else if (mode_ == SecondOrder::Newman) {
        // sum_jk A_j A_k (d_j + d_k)/2 cos(phi_j - phi_k) = Re(P_i conj(P_0)), diagonal included
        double p0r = 0.0, p0i = 0.0;
        double pr[3] = {0.0, 0.0, 0.0}, pim[3] = {0.0, 0.0, 0.0};
        for (std::size_t j = 0; j < qr_.size(); ++j) {
            const double a = c_[j].amplitude_m;
            p0r += a * qr_[j];
            p0i += a * qi_[j];
            pr[0] += a * dx_[j] * qr_[j];
            pim[0] += a * dx_[j] * qi_[j];
            pr[1] += a * dy_[j] * qr_[j];
            pim[1] += a * dy_[j] * qi_[j];
            pr[2] += a * dn_[j] * qr_[j];
            pim[2] += a * dn_[j] * qi_[j];
        }
        for (std::size_t i = 0; i < 3; ++i) {
            s[i] = pr[i] * p0r + pim[i] * p0i;
        }
    }
    return s;
}

std::array<double, 3> SlowDrift::sample_at(int64_t g)
{
    for (std::size_t i = 0; i < 4; ++i) {
        if (cache_g_[i] == g) {
            return cache_v_[i];
        }
    }
    if (g < g_) {
        seed_phasors(g);
    }
    while (g_ < g - 1) {
        advance_one();
    }
    std::array<double, 3> v;
    if (g_ == g - 1 && mode_ == SecondOrder::Full && since_seed_ + 1 < 2048) {
        v = advance_and_sum(); // one pass over the pairs: rotate and accumulate
    } else {
        if (g_ < g) {
            advance_one();
        }
        v = sum_now();
    }
    // replace the oldest entry
    std::size_t oldest = 0;
    for (std::size_t i = 1; i < 4; ++i) {
        if (cache_g_[i] < cache_g_[oldest]) {
            oldest = i;
        }
    }
    cache_g_[oldest] = g;
    cache_v_[oldest] = v;
    return v;
}

std::array<double, 3> SlowDrift::evaluate(double t)
{
    if (mode_ == SecondOrder::None) {
        return {0.0, 0.0, 0.0};
    }
    if (!(t >= 0.0) || !std::isfinite(t)) {
        t = 0.0;
    }
    const double x = t / dt_;
    const double xr = std::nearbyint(x);
    if (std::fabs(x - xr) < 1e-9 * std::max(1.0, std::fabs(x))) {
        return sample_at(static_cast<int64_t>(xr));
    }
    // cubic Lagrange on g0-1 .. g0+2 (g0-1 clamped at 0)
    int64_t g0 = static_cast<int64_t>(std::floor(x));
    int64_t gs = std::max<int64_t>(0, g0 - 1);
    const double u = x - static_cast<double>(gs);
    std::array<double, 3> out{0.0, 0.0, 0.0};
    std::array<std::array<double, 3>, 4> v;
    for (int i = 0; i < 4; ++i) {
        v[static_cast<std::size_t>(i)] = sample_at(gs + i);
    }
    for (int i = 0; i < 4; ++i) {
        double l = 1.0;
        for (int m = 0; m < 4; ++m) {
            if (m != i) {
                l *= (u - m) / static_cast<double>(i - m);
            }
        }
        for (std::size_t d = 0; d < 3; ++d) {
            out[d] += l * v[static_cast<std::size_t>(i)][d];
        }
    }
    return out;
}

std::array<double, 3> SlowDrift::evaluate_direct(double t) const
{
    std::array<double, 3> s{0.0, 0.0, 0.0};
    if (mode_ == SecondOrder::None) {
        return s;
    }
    // eq. 13 literally, both orders (j, k) and (k, j), diagonal included
    const std::size_t n = c_.size();
    std::size_t q = 0;
    s = mean_;
    if (mode_ == SecondOrder::Newman) {
        for (std::size_t j = 0; j < n; ++j) {
            for (std::size_t k = 0; k < n; ++k) {
                if (j == k) {
                    continue;
                }
                const double a =
                    (c_[j].omega_rad_s - c_[k].omega_rad_s) * t + c_[j].phase_rad - c_[k].phase_rad;
                const double aa = c_[j].amplitude_m * c_[k].amplitude_m * std::cos(a);
                s[0] += aa * 0.5 * (dx_[j] + dx_[k]);
                s[1] += aa * 0.5 * (dy_[j] + dy_[k]);
                s[2] += aa * 0.5 * (dn_[j] + dn_[k]);
            }
        }
        return s;
    }
    for (std::size_t j = 0; j < n; ++j) {
        for (std::size_t k = 0; k < j; ++k, ++q) {
            const double a = wd_[q] * t + ed_[q];
            // pair (j,k) and (k,j) together: 2 Re(conj(q) z) = cr cos - ci sin (cr, ci include 2)
            const double term = cr_[q] * std::cos(a) - ci_[q] * std::sin(a);
            s[0] += wx_[q] * term;
            s[1] += wy_[q] * term;
            s[2] += wn_[q] * term;
        }
    }
    return s;
}

// ---- 1st-order motion ------------------------------------------------------------------------

WaveMotion wf_motion(const std::vector<WaveComponent> &c, const RaoParams &p, double psi_r,
                     double t)
{
    WaveMotion m{};
    if (c.empty()) {
        return m;
    }
    const double cp = std::cos(psi_r), sp = std::sin(psi_r);
    const double lp = p.length_m * std::fabs(cp) + p.beam_m * std::fabs(sp);
    const double s2 = std::sin(2.0 * psi_r);
    double xi = 0.0, xid = 0.0, ya = 0.0, yad = 0.0, z = 0.0;
    for (const auto &w : c) {
        const double th = w.omega_rad_s * t + w.phase_rad;
        const double s = std::sin(th), co = std::cos(th);
        z += w.amplitude_m * co;
        // horizontal particle excursion A sin(th) averaged over the hull (sinc over the
        // projected length) and over the draft (e^{-k d/2})
        const double g = sinc_half(w.k_rad_m * lp) * std::exp(-0.5 * w.k_rad_m * p.draft_m);
        xi += w.amplitude_m * g * s;
        xid += w.amplitude_m * g * w.omega_rad_s * co;
        // yaw: slope k A times the oblique-wave factor sin(2 psi_r)/2 and a length average
        const double gy = p.yaw_gain * 0.5 * s2 * w.k_rad_m * sinc_half(w.k_rad_m * p.length_m);
        ya += w.amplitude_m * gy * co;
        yad -= w.amplitude_m * gy * w.omega_rad_s * s;
    }
    m.surge_m = xi * cp;
    m.sway_m = xi * sp;
    m.surge_m_s = xid * cp;
    m.sway_m_s = xid * sp;
    m.yaw_rad = ya;
    m.yaw_rad_s = yad;
    m.elevation_m = z;
    return m;
}

} // namespace hfplant
