/// @file wind.hpp
/// Wind gusts: standard wind-speed spectra (NPD / ISO 19901-1, Davenport) and their realisation
/// as a sum of cosines with random frequencies, the turbulent part of the wind that
/// [DP-tanker] eq. 12 turns into a load. docs/plant-model.md "Wind gusts".
///
/// Frequencies f in Hz and spectra S(f) in (m/s)^2 / Hz (one-sided, int_0^inf S df = the
/// variance), as the standards write them. The mean wind U is the 1-hour mean at 10 m.
#pragma once

#include "hfplant/plant.hpp"

#include <cstdint>
#include <vector>

namespace hfplant
{

/// The gust band, Hz: periods from one hour (the averaging time of the mean wind; slower
/// variations belong to the mean) down to 2 s (no DP effect above).
constexpr double kGustBandLowHz = 1.0 / 3600.0;
constexpr double kGustBandHighHz = 0.5;

/// NPD (Froya) spectrum of the longitudinal gust at 10 m, ISO 19901-1 / DNV-RP-C205:
/// S(f) = 320 (U/10)^2 / (1 + ft^n)^(5 / (3 n)), ft = 172 f (U/10)^-0.75, n = 0.468.
/// U >= 0 m/s, f > 0 Hz; 0 for f <= 0 or U == 0. Cost: two pow.
double npd_spectrum(double u10_m_s, double f_hz);

/// Turbulence intensity of the NPD model at 10 m, I = 0.06 (1 + 0.043 U) (ISO 19901-1).
double npd_turbulence_intensity(double u10_m_s);

/// Davenport spectrum at 10 m, the normalised form of DNV-RP-C205:
/// S(f) = (2/3) sigma^2 / f x^2 / (1 + x^2)^(4/3), x = L f / U, L = 1200 m, with
/// sigma = I U and I = npd_turbulence_intensity(U) (its integral over (0, inf) is sigma^2).
double davenport_spectrum(double u10_m_s, double f_hz);

/// The spectrum a WindGust selects (0 for GustSpectrum::None).
double gust_spectrum(GustSpectrum s, double u10_m_s, double f_hz);

/// One realised component: g(t) = sum a_j cos(2 pi f_j t + e_j).
struct GustComponent {
    double f_hz;
    double amplitude_m_s; ///< a_j = sqrt(2 m0 / N): equal energy
    double phase_rad;
};

/// Discretise a gust spectrum over [kGustBandLowHz, kGustBandHighHz] into n equal-energy
/// components at frequencies drawn independently from S / m0 (inverse of the cumulative
/// integral on a log-spaced grid of 8192 intervals, trapezoid), phases uniform; sorted by
/// frequency. The frequencies are incommensurate: the record never repeats. Empty if U == 0
/// or s == None. Throws Error if n is outside 1..HF_PLANT_MAX_GUST_COMPONENTS. Cost O(n + 8192).
std::vector<GustComponent> discretise_gust(GustSpectrum s, double u10_m_s, int n, uint64_t seed);

/// Seed of the gust's random stream from the scenario's wave seed: a fixed mix (splitmix64 of
/// the seed xor "WINDGUST"), so the gusts are deterministic and independent of the wave stream.
uint64_t gust_seed(uint64_t wave_seed, uint64_t stream);

/// The gust velocity (longitudinal u along the mean wind, transverse v to its right) as a
/// function of time: two independent component sets. Samples on a fixed grid of dt_sample are
/// advanced by one complex rotation per component (re-seeded from sin/cos every 2048 samples);
/// any other time is evaluated directly (exact, O(N) trigonometry).
class WindGustSeries
{
  public:
    /// No gust (u = v = 0).
    WindGustSeries() = default;
    /// From the environment's wind and wind_gust, the seed from env.wave_seed. Throws Error on
    /// bad settings (components out of range, transverse ratio outside [0, 1]).
    WindGustSeries(const Environment &env, double dt_sample_s);
    /// True when a gust is realised.
    bool active() const
    {
        return !u_.empty();
    }
    /// Gust components at time t, m/s.
    void evaluate(double t_s, double &u_m_s, double &v_m_s);
    /// Direct evaluation (reference), m/s.
    void evaluate_direct(double t_s, double &u_m_s, double &v_m_s) const;
    /// The components (longitudinal, transverse).
    const std::vector<GustComponent> &longitudinal() const
    {
        return u_;
    }
    const std::vector<GustComponent> &transverse() const
    {
        return v_;
    }

  private:
    void seed_at(int64_t g);
    double dt_ = 0.025;
    double vscale_ = 0.0;
    std::vector<GustComponent> u_, v_;
    std::vector<double> zr_, zi_, rr_, ri_, amp_; // u then v, amp_ with vscale_ folded in
    std::size_t nu_ = 0;
    int64_t g_ = -10;
    int64_t since_seed_ = 0;
    double cu_ = 0.0, cv_ = 0.0;
};

} // namespace hfplant
