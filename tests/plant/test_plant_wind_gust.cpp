// Wind gusts (hfplant/wind.hpp): the NPD and Davenport spectra against scipy, the realised gust's
// spectrum against the NPD band variances, the mean wind kept, the wind load's STD as predicted
// (about 2 I F_wind), "none" identical to a plant without gusts, seeding, bad input refused.
#include "hfplant/plant.hpp"
#include "hfplant/vessel_data.hpp"
#include "hfplant/wind.hpp"
#include "ref/ref_wind.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <cstdio>
#include <cstring>
#include <vector>

namespace
{
constexpr double kPi = 3.14159265358979323846;
const std::string kTanker = std::string(HF_SOURCE_DIR) + "/config/vessels/shuttle_tanker.toml";

hfplant::Environment gust_env(hfplant::GustSpectrum s, int n, uint64_t seed, double ratio = 0.0)
{
    hfplant::Environment e;
    e.wind_speed_m_s = 21.0;
    e.wind_from_rad = kPi;
    e.wind_gust.spectrum = s;
    e.wind_gust.components = n;
    e.wind_gust.transverse_ratio = ratio;
    e.wave_seed = seed;
    return e;
}

// Iterative radix-2 FFT (the test's own, independent of the plant).
void fft(std::vector<std::complex<double>> &a)
{
    const std::size_t n = a.size();
    for (std::size_t i = 1, j = 0; i < n; ++i) {
        std::size_t bit = n >> 1;
        for (; j & bit; bit >>= 1) {
            j ^= bit;
        }
        j ^= bit;
        if (i < j) {
            std::swap(a[i], a[j]);
        }
    }
    for (std::size_t len = 2; len <= n; len <<= 1) {
        const double ang = -2.0 * kPi / static_cast<double>(len);
        const std::complex<double> wl(std::cos(ang), std::sin(ang));
        for (std::size_t i = 0; i < n; i += len) {
            std::complex<double> w(1.0, 0.0);
            for (std::size_t k = 0; k < len / 2; ++k) {
                const std::complex<double> u = a[i + k], v = a[i + k + len / 2] * w;
                a[i + k] = u + v;
                a[i + k + len / 2] = u - v;
                w *= wl;
            }
        }
    }
}

double mean_of(const std::vector<double> &x)
{
    double s = 0.0;
    for (double v : x) {
        s += v;
    }
    return s / static_cast<double>(x.size());
}

double std_of(const std::vector<double> &x)
{
    const double m = mean_of(x);
    double s = 0.0;
    for (double v : x) {
        s += (v - m) * (v - m);
    }
    return std::sqrt(s / static_cast<double>(x.size()));
}

} // namespace

TEST(wind_gust, test_wind_gust__npd_and_davenport_spectra_match_scipy_reference)
{
    using namespace hfplant_ref_wind;
    for (int iu = 0; iu < 3; ++iu) {
        for (int i = 0; i < kN; ++i) {
            EXPECT_NEAR(hfplant::npd_spectrum(kU[iu], kF[i]), kNpd[iu][i], 1e-12 * kNpd[iu][i]);
            EXPECT_NEAR(hfplant::davenport_spectrum(kU[iu], kF[i]), kDavenport[iu][i],
                        1e-12 * kDavenport[iu][i]);
        }
    }
    EXPECT_EQ(hfplant::npd_spectrum(21.0, 0.0), 0.0);
    EXPECT_EQ(hfplant::npd_spectrum(0.0, 0.1), 0.0);
    EXPECT_EQ(hfplant::npd_spectrum(21.0, std::nan("")), 0.0);
    // the equal-energy components carry the band's variance (trapezoid cdf, 8192 log steps)
    for (auto s : {hfplant::GustSpectrum::Npd, hfplant::GustSpectrum::Davenport}) {
        const auto c = hfplant::discretise_gust(s, 21.0, 200, 7);
        double var = 0.0;
        for (const auto &g : c) {
            var += 0.5 * g.amplitude_m_s * g.amplitude_m_s;
            EXPECT_GE(g.f_hz, hfplant::kGustBandLowHz);
            EXPECT_LE(g.f_hz, hfplant::kGustBandHighHz);
        }
        const double ref = s == hfplant::GustSpectrum::Npd ? kNpdVar21 : kDavenportVar21;
        std::printf("%s: band variance of the components %.5f (m/s)^2, scipy %.5f; I = %.4f "
                    "(ISO intensity formula %.4f)\n",
                    s == hfplant::GustSpectrum::Npd ? "NPD" : "Davenport", var, ref,
                    std::sqrt(var) / 21.0, hfplant::npd_turbulence_intensity(21.0));
        EXPECT_NEAR(var, ref, 1e-4 * ref);
    }
}

// The realised gust (a 4.55 h record at 0.5 s, Hann-windowed periodogram) puts into each of six
// log sub-bands the NPD formula's variance of that band. The tolerance is the estimate's own
// statistics: a band's power in one finite record fluctuates (few resolution cells at the low
// end, random lines interfering within the window's main lobe; 5-30 % per record), so over 16
// seeds the mean ratio must be 1 within 3 standard errors of the seeds' spread, plus 5 % for the
// window's leakage across band edges.
TEST(wind_gust, test_wind_gust__realised_spectrum_matches_npd_band_variances)
{
    using namespace hfplant_ref_wind;
    const std::size_t nt = 1u << 15;
    const double dt = 0.5;
    const int ncomp = 400, nseed = 16;
    std::vector<std::vector<double>> ratio(7);
    for (int s = 1; s <= nseed; ++s) {
        hfplant::WindGustSeries g(gust_env(hfplant::GustSpectrum::Npd, ncomp, 100 + s), dt);
        std::vector<std::complex<double>> x(nt);
        double w2 = 0.0;
        for (std::size_t i = 0; i < nt; ++i) {
            double u, v;
            g.evaluate(static_cast<double>(i) * dt, u, v);
            const double w =
                0.5 - 0.5 * std::cos(2.0 * kPi * static_cast<double>(i) / static_cast<double>(nt));
            x[i] = u * w;
            w2 += w * w;
        }
        fft(x);
        std::vector<double> band(6, 0.0);
        double total = 0.0;
        for (std::size_t k = 1; k < nt / 2; ++k) {
            const double f = static_cast<double>(k) / (static_cast<double>(nt) * dt);
            const double p = 2.0 * std::norm(x[k]) / (static_cast<double>(nt) * w2);
            total += p;
            std::size_t b = 0;
            while (b < 5 && f >= kEdges[b + 1]) {
                ++b;
            }
            band[b] += p;
        }
        for (std::size_t b = 0; b < 6; ++b) {
            ratio[b].push_back(band[b] / kNpdBand21[b]);
        }
        ratio[6].push_back(total / kNpdVar21);
    }
    for (std::size_t b = 0; b < 7; ++b) {
        const double m = mean_of(ratio[b]);
        const double se = std_of(ratio[b]) * std::sqrt(nseed / (nseed - 1.0)) / std::sqrt(nseed);
        const double tol = 3.0 * se + 0.05;
        if (b < 6) {
            std::printf("NPD band %.2e..%.2e Hz: realised / formula %.3f (seeds' std %.3f, "
                        "tolerance %.3f), formula %.4f (m/s)^2\n",
                        kEdges[b], kEdges[b + 1], m, std_of(ratio[b]), tol, kNpdBand21[b]);
        } else {
            std::printf("NPD whole band: realised / formula %.3f (tolerance %.3f), formula %.4f "
                        "(m/s)^2\n",
                        m, tol, kNpdVar21);
        }
        EXPECT_NEAR(m, 1.0, tol);
        EXPECT_LT(se, 0.15); // the test can tell a 50 % error in any band
    }
}

// The incremental (phasor) evaluation on the sample grid equals the direct sum, also across the
// re-seeds every 2048 samples and after a jump back in time.
TEST(wind_gust, test_wind_gust__incremental_equals_direct)
{
    hfplant::WindGustSeries g(gust_env(hfplant::GustSpectrum::Npd, 200, 3, 0.8), 0.025);
    double worst = 0.0;
    for (int i = 0; i < 10000; ++i) {
        const double t = (i < 5000 ? i : i - 4000) * 0.025;
        double u, v, ud, vd;
        g.evaluate(t, u, v);
        g.evaluate_direct(t, ud, vd);
        worst = std::max({worst, std::fabs(u - ud), std::fabs(v - vd)});
    }
    std::printf("incremental vs direct: max difference %.2e m/s\n", worst);
    EXPECT_LT(worst, 1e-9);
}

// Zero-mean cosines: the record's mean speed is the mean wind within the bound
// sum a_j / (pi f_j T) of the cosines' partial cycles; the plant reports that wind.
TEST(wind_gust, test_wind_gust__mean_wind_unchanged)
{
    const hfplant::VesselData d = hfplant::load_vessel_data(kTanker);
    for (uint64_t seed : {1u, 2u, 3u}) {
        const hfplant::Environment e = gust_env(hfplant::GustSpectrum::Npd, 200, seed);
        hfplant::Plant p(d, e);
        hfplant::WindGustSeries g(e, 0.5);
        double bound = 0.0;
        const double T = 10800.0;
        for (const auto &c : g.longitudinal()) {
            bound += c.amplitude_m_s * std::min(1.0, 1.0 / (kPi * c.f_hz * T));
        }
        std::vector<double> speed;
        for (int i = 0; i < 10800; ++i) {
            hfplant::State s;
            s.time_s = i;
            s.psi_rad = kPi;
            p.set_state(s);
            speed.push_back(p.loads().wind_speed_m_s);
            EXPECT_NEAR(p.loads().wind_from_rad, kPi, 1e-12); // no transverse gust
        }
        const double m = mean_of(speed);
        std::printf("seed %llu: mean wind over 3 h %.4f m/s (mean 21, bound %.4f), std %.3f m/s\n",
                    static_cast<unsigned long long>(seed), m, bound, std_of(speed));
        EXPECT_LE(std::fabs(m - 21.0), bound);
        EXPECT_GT(std_of(speed), 1.5); // it does gust
    }
}

// Head wind on a vessel at rest: F = k (U + u)^2, so std(F) = k sqrt(4 U^2 s^2 + 2 s^4) for a
// Gaussian u of std s, about 2 I F_wind (I = s / U). Checked against the scipy band variance
// and the steady plant's load.
TEST(wind_gust, test_wind_gust__wind_load_std_is_about_2_I_F)
{
    const hfplant::VesselData d = hfplant::load_vessel_data(kTanker);
    hfplant::Environment steady = gust_env(hfplant::GustSpectrum::None, 200, 1);
    hfplant::Plant ps(d, steady);
    hfplant::State s0;
    s0.psi_rad = kPi;
    ps.set_state(s0);
    const double f_steady = ps.loads().wind[0];
    const double sig = std::sqrt(hfplant_ref_wind::kNpdVar21), U = 21.0;
    const double predicted =
        std::fabs(f_steady) * std::sqrt(4.0 * sig * sig / (U * U) + 2.0 * std::pow(sig / U, 4));
    std::vector<double> fx_all;
    for (uint64_t seed : {1u, 2u, 3u, 4u}) {
        hfplant::Plant p(d, gust_env(hfplant::GustSpectrum::Npd, 200, seed));
        std::vector<double> fx, sp;
        for (int i = 0; i < 10800; ++i) {
            hfplant::State s = s0;
            s.time_s = i;
            p.set_state(s); // at rest: the load is the wind's alone
            p.step(0.05);
            fx.push_back(p.loads().wind[0]);
            sp.push_back(p.loads().wind_speed_m_s);
        }
        // against the record's own gust: F / F_steady = (V / U)^2 up to the vessel's 1 mm/s
        std::vector<double> v2;
        for (double v : sp) {
            v2.push_back(f_steady * v * v / (U * U));
        }
        const double sd = std_of(fx);
        std::printf("seed %llu: std(X_wind) %.1f kN, from the record's speed %.1f kN; mean %.1f "
                    "kN (steady %.1f); 2 I F = %.1f kN, predicted %.1f kN\n",
                    static_cast<unsigned long long>(seed), sd / 1e3, std_of(v2) / 1e3,
                    mean_of(fx) / 1e3, f_steady / 1e3, 2.0 * sig / U * std::fabs(f_steady) / 1e3,
                    predicted / 1e3);
        EXPECT_NEAR(sd / std_of(v2), 1.0, 0.01);
        fx_all.insert(fx_all.end(), fx.begin(), fx.end());
    }
    // the four 3-hour records together: within 15 % of the prediction (the slowest components
    // have periods up to 1 h, so one record's variance still fluctuates)
    const double sd_all = std_of(fx_all);
    std::printf("4 records: std(X_wind) %.1f kN against predicted %.1f kN (ratio %.3f)\n",
                sd_all / 1e3, predicted / 1e3, sd_all / predicted);
    EXPECT_NEAR(sd_all / predicted, 1.0, 0.15);
}

// Transverse gust: the direction's std is about ratio * sigma_u / U; the longitudinal series is
// the same as without it (its own stream).
TEST(wind_gust, test_wind_gust__transverse_turns_the_direction)
{
    const double sig = std::sqrt(hfplant_ref_wind::kNpdVar21);
    hfplant::WindGustSeries a(gust_env(hfplant::GustSpectrum::Npd, 200, 5, 0.0), 0.5);
    hfplant::WindGustSeries b(gust_env(hfplant::GustSpectrum::Npd, 200, 5, 0.8), 0.5);
    const hfplant::VesselData d = hfplant::load_vessel_data(kTanker);
    hfplant::Plant p(d, gust_env(hfplant::GustSpectrum::Npd, 200, 5, 0.8));
    std::vector<double> dir, vv;
    for (int k = 0; k < 4; ++k) {
        hfplant::WindGustSeries c(gust_env(hfplant::GustSpectrum::Npd, 200, 50 + k, 0.8), 0.5);
        for (int i = 0; i < 10800; ++i) {
            double u, v;
            c.evaluate(i, u, v);
            vv.push_back(v);
        }
    }
    for (int i = 0; i < 10800; ++i) {
        double ua, va, ub, vb;
        a.evaluate(i, ua, va);
        b.evaluate(i, ub, vb);
        ASSERT_EQ(ua, ub);
        ASSERT_EQ(va, 0.0);
        hfplant::State s;
        s.time_s = i;
        p.set_state(s);
        dir.push_back(std::remainder(p.loads().wind_from_rad - kPi, 2.0 * kPi));
        EXPECT_NEAR(dir.back(), std::atan2(vb, 21.0 + ub), 1e-12);
    }
    std::printf("transverse 0.8: std v %.3f m/s (0.8 sigma_u %.3f), direction std %.2f deg\n",
                std_of(vv), 0.8 * sig, std_of(dir) * 180.0 / kPi);
    EXPECT_NEAR(std_of(vv) / (0.8 * sig), 1.0, 0.15);
}

// "none" (and gusts on a windless run) leave the plant as it was without the gust settings:
// bit-identical states over 2000 steps with waves, wind and current.
TEST(wind_gust, test_wind_gust__none_is_bit_identical_to_no_gust_settings)
{
    const hfplant::VesselData d = hfplant::load_vessel_data(kTanker);
    hfplant::Environment base;
    base.wind_speed_m_s = 21.0;
    base.wind_from_rad = kPi;
    base.current_speed_m_s = 1.1;
    base.current_from_rad = 2.8;
    base.hs_m = 0.5;
    base.tp_s = 8.64;
    base.wave_from_rad = kPi;
    base.second_order = hfplant::SecondOrder::Full;
    base.first_order = true;
    hfplant::Environment none = base;
    none.wind_gust.spectrum = hfplant::GustSpectrum::None;
    none.wind_gust.transverse_ratio = 0.8;
    none.wind_gust.components = 17;
    hfplant::Environment calm = base, calm_gust = base;
    calm.wind_speed_m_s = calm_gust.wind_speed_m_s = 0.0;
    calm_gust.wind_gust.spectrum = hfplant::GustSpectrum::Npd;
    hfplant::Plant p0(d, base), p1(d, none), p2(d, calm), p3(d, calm_gust);
    hfplant::Environment gusty = base;
    gusty.wind_gust.spectrum = hfplant::GustSpectrum::Npd;
    hfplant::Plant p4(d, gusty);
    for (int i = 0; i < 2000; ++i) {
        p0.step(0.1);
        p1.step(0.1);
        p2.step(0.1);
        p3.step(0.1);
        p4.step(0.1);
    }
    const auto same = [](const hfplant::State &a, const hfplant::State &b) {
        return std::memcmp(&a, &b, sizeof a) == 0;
    };
    EXPECT_TRUE(same(p0.state(), p1.state()));
    EXPECT_TRUE(same(p2.state(), p3.state()));
    EXPECT_FALSE(same(p0.state(), p4.state())); // and the gust does change the run
    EXPECT_EQ(p0.wave_motion().elevation_m, p4.wave_motion().elevation_m); // waves untouched
    EXPECT_EQ(p0.loads().wind_speed_m_s, 21.0);
}

TEST(wind_gust, test_wind_gust__seeded_deterministic_and_independent_of_the_wave_stream)
{
    hfplant::WindGustSeries a(gust_env(hfplant::GustSpectrum::Npd, 200, 9), 0.5);
    hfplant::WindGustSeries b(gust_env(hfplant::GustSpectrum::Npd, 200, 9), 0.5);
    hfplant::WindGustSeries c(gust_env(hfplant::GustSpectrum::Npd, 200, 10), 0.5);
    int differ = 0;
    for (int i = 0; i < 1000; ++i) {
        double ua, va, ub, vb, uc, vc;
        a.evaluate(i, ua, va);
        b.evaluate(i, ub, vb);
        c.evaluate(i, uc, vc);
        ASSERT_EQ(ua, ub);
        differ += ua != uc;
    }
    EXPECT_EQ(differ, 1000);
    // not the wave stream: the wave generator seeded with the same seed gives other numbers
    EXPECT_NE(hfplant::gust_seed(9, 0), 9u);
    EXPECT_NE(hfplant::gust_seed(9, 0), hfplant::gust_seed(9, 1));
}

TEST(wind_gust, test_wind_gust__bad_settings_refused)
{
    const hfplant::VesselData d = hfplant::load_vessel_data(kTanker);
    auto refused = [&](const hfplant::Environment &e, const char *what) {
        try {
            hfplant::Plant p(d, e);
        } catch (const hfplant::Error &err) {
            EXPECT_NE(std::string(err.what()).find(what), std::string::npos) << err.what();
            return true;
        }
        return false;
    };
    EXPECT_TRUE(refused(gust_env(hfplant::GustSpectrum::Npd, 200, 1, 1.5), "transverse_ratio"));
    EXPECT_TRUE(
        refused(gust_env(hfplant::GustSpectrum::Npd, 200, 1, std::nan("")), "transverse_ratio"));
    EXPECT_TRUE(refused(gust_env(hfplant::GustSpectrum::Npd, 0, 1), "components"));
    EXPECT_TRUE(refused(gust_env(hfplant::GustSpectrum::Npd, 1001, 1), "components"));
    EXPECT_THROW(hfplant::gust_spectrum_from_name("harris"), hfplant::Error);
    EXPECT_EQ(hfplant::gust_spectrum_from_name("npd"), hfplant::GustSpectrum::Npd);
    EXPECT_EQ(hfplant::gust_spectrum_from_name("davenport"), hfplant::GustSpectrum::Davenport);
    EXPECT_EQ(hfplant::gust_spectrum_from_name("none"), hfplant::GustSpectrum::None);
}
