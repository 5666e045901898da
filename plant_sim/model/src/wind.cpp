// Wind gusts: NPD / Davenport spectra and their random-frequency realisation.
#include "hfplant/wind.hpp"

#include "cdf_draw.hpp"

#include <algorithm>
#include <cmath>
#include <random>

namespace hfplant
{

namespace
{
constexpr double kPi = 3.14159265358979323846;
constexpr int kSeedEvery = 2048;

uint64_t splitmix64(uint64_t x)
{
    x += 0x9E3779B97F4A7C15ull;
    x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
    x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
    return x ^ (x >> 31);
}
} // namespace

GustSpectrum gust_spectrum_from_name(const std::string &name)
{
    if (name == "none") {
        return GustSpectrum::None;
    }
    if (name == "npd") {
        return GustSpectrum::Npd;
    }
    if (name == "davenport") {
        return GustSpectrum::Davenport;
    }
    throw Error("must be \"none\", \"npd\" or \"davenport\", got \"" + name + "\"");
}

double npd_spectrum(double u, double f)
{
    if (!(f > 0.0) || !(u > 0.0) || !std::isfinite(f) || !std::isfinite(u)) {
        return 0.0;
    }
    const double n = 0.468;
    const double ft = 172.0 * f * std::pow(u / 10.0, -0.75);
    return 320.0 * (u / 10.0) * (u / 10.0) / std::pow(1.0 + std::pow(ft, n), 5.0 / (3.0 * n));
}

double npd_turbulence_intensity(double u)
{
    return 0.06 * (1.0 + 0.043 * u);
}

double davenport_spectrum(double u, double f)
{
    if (!(f > 0.0) || !(u > 0.0) || !std::isfinite(f) || !std::isfinite(u)) {
        return 0.0;
    }
    const double sigma = npd_turbulence_intensity(u) * u;
    const double x = 1200.0 * f / u;
    return 2.0 / 3.0 * sigma * sigma / f * x * x / std::pow(1.0 + x * x, 4.0 / 3.0);
}

double gust_spectrum(GustSpectrum s, double u, double f)
{
    switch (s) {
    case GustSpectrum::Npd:
        return npd_spectrum(u, f);
    case GustSpectrum::Davenport:
        return davenport_spectrum(u, f);
    case GustSpectrum::None:
        break;
    }
    return 0.0;
}

uint64_t gust_seed(uint64_t wave_seed, uint64_t stream)
{
    return splitmix64(wave_seed ^ 0x57494E4447555354ull /* "WINDGUST" */ ^ splitmix64(stream + 1));
}

std::vector<GustComponent> discretise_gust(GustSpectrum s, double u, int n, uint64_t seed)
{
    std::vector<GustComponent> out;
    if (n < 1 || n > HF_PLANT_MAX_GUST_COMPONENTS) {
        throw Error("environment: wind gust components must be in 1.." +
                    std::to_string(HF_PLANT_MAX_GUST_COMPONENTS));
    }
    if (s == GustSpectrum::None || !(u > 0.0)) {
        return out;
    }
    // cumulative integral on a log grid (the spectra span three decades)
    const int grid = 8192;
    const double l0 = std::log(kGustBandLowHz), l1 = std::log(kGustBandHighHz);
    std::vector<double> fg(grid + 1), cdf(grid + 1);
    fg[0] = kGustBandLowHz;
    cdf[0] = 0.0;
    double prev = gust_spectrum(s, u, fg[0]);
    for (std::size_t i = 1; i <= static_cast<std::size_t>(grid); ++i) {
        fg[i] = std::exp(l0 + (l1 - l0) * static_cast<double>(i) / grid);
        const double cur = gust_spectrum(s, u, fg[i]);
        cdf[i] = cdf[i - 1] + 0.5 * (prev + cur) * (fg[i] - fg[i - 1]);
        prev = cur;
    }
    const double m0 = cdf.back();
    const double amp = std::sqrt(2.0 * m0 / n);
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> u01(0.0, 1.0);
    out.reserve(static_cast<std::size_t>(n));
    for (int j = 0; j < n; ++j) {
        const CdfDraw d = cdf_draw(cdf, u01(rng) * m0);
        GustComponent c{};
        c.f_hz = fg[d.i - 1] + d.frac * (fg[d.i] - fg[d.i - 1]);
        c.amplitude_m_s = amp;
        c.phase_rad = 2.0 * kPi * u01(rng);
        out.push_back(c);
    }
    std::sort(out.begin(), out.end(),
              [](const GustComponent &a, const GustComponent &b) { return a.f_hz < b.f_hz; });
    return out;
}

WindGustSeries::WindGustSeries(const Environment &env, double dt_sample_s) : dt_(dt_sample_s)
{
    const WindGust &g = env.wind_gust;
    if (!(dt_sample_s > 0.0) || !std::isfinite(dt_sample_s)) {
        throw Error("wind gust: sample interval must be > 0");
    }
    if (!(g.transverse_ratio >= 0.0) || !(g.transverse_ratio <= 1.0)) {
        throw Error("environment: wind gust transverse_ratio must be in [0, 1]");
    }
    if (g.components < 1 || g.components > HF_PLANT_MAX_GUST_COMPONENTS) {
        throw Error("environment: wind gust components must be in 1.." +
                    std::to_string(HF_PLANT_MAX_GUST_COMPONENTS));
    }
    if (g.spectrum == GustSpectrum::None || !(env.wind_speed_m_s > 0.0)) {
        return;
    }
    u_ = discretise_gust(g.spectrum, env.wind_speed_m_s, g.components, gust_seed(env.wave_seed, 0));
    vscale_ = g.transverse_ratio;
    if (vscale_ > 0.0) {
        v_ = discretise_gust(g.spectrum, env.wind_speed_m_s, g.components,
                             gust_seed(env.wave_seed, 1));
    }
    nu_ = u_.size();
    for (const auto *set : {&u_, &v_}) {
        const double sc = set == &u_ ? 1.0 : vscale_;
        for (const GustComponent &c : *set) {
            const double w = 2.0 * kPi * c.f_hz;
            rr_.push_back(std::cos(w * dt_));
            ri_.push_back(std::sin(w * dt_));
            amp_.push_back(sc * c.amplitude_m_s);
        }
    }
    zr_.assign(amp_.size(), 0.0);
    zi_.assign(amp_.size(), 0.0);
}

void WindGustSeries::seed_at(int64_t g)
{
    const double t = static_cast<double>(g) * dt_;
    std::size_t q = 0;
    for (const auto *set : {&u_, &v_}) {
        for (const GustComponent &c : *set) {
            const double a = std::fmod(2.0 * kPi * c.f_hz * t, 2.0 * kPi) + c.phase_rad;
            zr_[q] = std::cos(a);
            zi_[q] = std::sin(a);
            ++q;
        }
    }
    g_ = g;
    since_seed_ = 0;
}

void WindGustSeries::evaluate_direct(double t, double &u, double &v) const
{
    u = 0.0;
    v = 0.0;
    for (const GustComponent &c : u_) {
        u += c.amplitude_m_s * std::cos(std::fmod(2.0 * kPi * c.f_hz * t, 2.0 * kPi) + c.phase_rad);
    }
    for (const GustComponent &c : v_) {
        v += c.amplitude_m_s * std::cos(std::fmod(2.0 * kPi * c.f_hz * t, 2.0 * kPi) + c.phase_rad);
    }
    v *= vscale_;
}

void WindGustSeries::evaluate(double t, double &u, double &v)
{
    if (!active()) {
        u = v = 0.0;
        return;
    }
    const double gd = t / dt_;
    const double gr = std::nearbyint(gd);
    if (!(std::fabs(gd - gr) < 1e-6) || !(gr >= 0.0) || gr > 9.0e15) {
        evaluate_direct(t, u, v); // off the grid: exact, O(N) trigonometry
        return;
    }
    const auto g = static_cast<int64_t>(gr);
    if (g != g_) {
        if (g == g_ + 1 && since_seed_ + 1 < kSeedEvery) {
            const std::size_t n = amp_.size();
            for (std::size_t q = 0; q < n; ++q) {
                const double a = zr_[q] * rr_[q] - zi_[q] * ri_[q];
                zi_[q] = zr_[q] * ri_[q] + zi_[q] * rr_[q];
                zr_[q] = a;
            }
            g_ = g;
            ++since_seed_;
        } else {
            seed_at(g);
        }
        double su = 0.0, sv = 0.0;
        for (std::size_t q = 0; q < nu_; ++q) {
            su += amp_[q] * zr_[q];
        }
        for (std::size_t q = nu_; q < amp_.size(); ++q) {
            sv += amp_[q] * zr_[q];
        }
        cu_ = su;
        cv_ = sv;
    }
    u = cu_;
    v = cv_;
}

} // namespace hfplant
