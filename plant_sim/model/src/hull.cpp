// Hull models: tanker 3 DOF ([DP-tanker] eq. 1-12), ROV 4 DOF.
#include "hfplant/hull.hpp"

#include <cmath>

namespace hfplant
{

namespace
{
constexpr double kPi = 3.14159265358979323846;

// int_a^b f over one piece where f is a polynomial of degree <= 3: 2-point Gauss-Legendre
template <typename F> double gl2(F f, double a, double b)
{
    const double c = 0.5 * (a + b), h = 0.5 * (b - a);
    const double d = h * 0.57735026918962576451; // 1/sqrt(3)
    return h * (f(c - d) + f(c + d));
}
} // namespace

void crossflow_integrals(double v, double r, double L, double &i2, double &i6)
{
    const double a = -0.5 * L, b = 0.5 * L;
    const double vv = v * std::fabs(v);
    auto f2 = [&](double x) {
        const double s = v + x * r;
        return s * std::fabs(s) - vv;
    };
    auto f6 = [&](double x) {
        const double s = v + x * r;
        return x * (s * std::fabs(s) - vv);
    };
    // the only kink of s|s| is at s = 0, x0 = -v / r
    if (r != 0.0 && std::isfinite(r) && std::isfinite(v)) {
        const double x0 = -v / r;
        if (x0 > a && x0 < b) {
            i2 = gl2(f2, a, x0) + gl2(f2, x0, b);
            i6 = gl2(f6, a, x0) + gl2(f6, x0, b);
            return;
        }
    }
    i2 = gl2(f2, a, b);
    i6 = gl2(f6, a, b);
}

void current_body(double speed, double from_rad, double psi, double &uc, double &vc)
{
    // the paper's beta_c is the direction the current goes to: beta = from + pi
    const double beta = from_rad + kPi;
    uc = speed * std::cos(beta - psi);
    vc = speed * std::sin(beta - psi);
}

// ---- tanker ------------------------------------------------------------------------------------

TankerModel::TankerModel(const TankerParams &p) : p_(p)
{
    // eq. 3: M = M_RB + A(0), symmetric (Y_rdot used for N_vdot as in the paper)
    const double m = p.mass_kg;
    m_[0][0] = m - p.x_udot;
    m_[1][1] = m - p.y_vdot;
    m_[1][2] = m_[2][1] = m * p.xg_m - p.y_rdot;
    m_[2][2] = p.iz_kg_m2 - p.n_rdot;
    const double det = m_[1][1] * m_[2][2] - m_[1][2] * m_[2][1];
    if (!(m_[0][0] > 0.0) || !(m_[1][1] > 0.0) || !(det > 0.0)) {
        throw Error("tanker: M_RB + A(0) is not positive definite");
    }
    minv_[0][0] = 1.0 / m_[0][0];
    minv_[1][1] = m_[2][2] / det;
    minv_[2][2] = m_[1][1] / det;
    minv_[1][2] = minv_[2][1] = -m_[1][2] / det;
}

Force4 TankerModel::wind_load(double u, double v, double psi, const Environment &env) const
{
    Force4 f{0.0, 0.0, 0.0, 0.0};
    if (!(env.wind_speed_m_s > 0.0)) {
        return f;
    }
    double uw, vw;
    current_body(env.wind_speed_m_s, env.wind_from_rad, psi, uw, vw);
    const double ur = u - uw, vr = v - vw;
    const double v2 = ur * ur + vr * vr;
    // gamma_w = atan2(v - v_w, u - u_w): the angle the relative wind comes from (0 = ahead)
    const double g = std::atan2(vr, ur);
    double cx, cy, cn;
    p_.wind.eval(g, cx, cy, cn);
    const double q = 0.5 * p_.rho_air_kg_m3 * v2;
    // eq. 12
    f[0] = -q * p_.wind_af_m2 * cx;
    f[1] = -q * p_.wind_as_m2 * cy;
    f[3] = -q * p_.wind_as_m2 * p_.length_m * cn;
    return f;
}

StateVec TankerModel::deriv(const StateVec &s, const Force4 &tau, const Environment &env,
                            HullLoads *loads) const
{
    const double psi = s[3], u = s[4], v = s[5], r = s[7];
    const double cps = std::cos(psi), sps = std::sin(psi);
    double uc = 0.0, vc = 0.0;
    if (env.current_speed_m_s > 0.0) {
        current_body(env.current_speed_m_s, env.current_from_rad, psi, uc, vc);
    }
    const double ur = u - uc, vr = v - vc;
    const double m = p_.mass_kg, xg = p_.xg_m;

    // eq. 4: C_RB(nu) nu
    const double crb0 = -m * (xg * r + v) * r;
    const double crb1 = m * u * r;
    const double crb2 = m * (xg * r + v) * u - m * u * v;
    // eq. 5: C_A(nu_r) nu_r (Munk moment in the third row)
    const double a13 = p_.y_vdot * vr + p_.y_rdot * r;
    const double ca0 = a13 * r;
    const double ca1 = -p_.x_udot * ur * r;
    const double ca2 = -a13 * ur + p_.x_udot * ur * vr;
    // eq. 6 on the relative velocity: D(0) nu_r
    const double d0 = -p_.x_u * ur;
    const double d1 = -p_.y_v * vr - p_.y_r * r;
    const double d2l = -p_.n_v * vr - p_.n_r * r;
    // eq. 7-9: OCIMF-type current coefficients against the angle of attack
    const double vrc2 = ur * ur + vr * vr;
    double cx = 0.0, cy = 0.0, cn = 0.0;
    if (vrc2 > 0.0) {
        p_.current.eval(std::atan2(vr, ur), cx, cy, cn);
    }
    const double q = 0.5 * p_.rho_water_kg_m3 * vrc2;
    const double L = p_.length_m, T = p_.draft_m, B = p_.beam_m;
    // eq. 10-11: cross-flow drag of the yaw motion beyond the uniform part
    double i2, i6;
    crossflow_integrals(vr, r, L, i2, i6);
    const double kcf = 0.5 * p_.rho_water_kg_m3 * T * p_.cy_crossflow;
    // loads on the hull (right-hand side): eq. 7 moved across with the paper's eq. 12 signs
    Force4 cur{-q * B * T * cx, -q * L * T * cy - kcf * i2, 0.0, -q * L * L * T * cn - kcf * i6};
    const Force4 wind = wind_load(u, v, psi, env);
    // d/dt of the body-frame current (constant in {e}): M_A nu_c' keeps eq. 2 exact in a
    // current (Fossen 2011, property 8.1)
    const double ucd = r * vc, vcd = -r * uc;
    const double ma0 = -p_.x_udot * ucd;
    const double ma1 = -p_.y_vdot * vcd;
    const double ma2 = -p_.y_rdot * vcd;

    const double f0 = tau[0] + cur[0] + wind[0] - crb0 - ca0 - d0 + ma0;
    const double f1 = tau[1] + cur[1] + wind[1] - crb1 - ca1 - d1 + ma1;
    const double f2 = tau[3] + cur[3] + wind[3] - crb2 - ca2 - d2l + ma2;

    StateVec ds{};
    ds[0] = cps * u - sps * v; // eq. 1
    ds[1] = sps * u + cps * v;
    ds[2] = 0.0;
    ds[3] = r;
    ds[4] = minv_[0][0] * f0;
    ds[5] = minv_[1][1] * f1 + minv_[1][2] * f2;
    ds[6] = 0.0;
    ds[7] = minv_[2][1] * f1 + minv_[2][2] * f2;
    if (loads) {
        loads->current = cur;
        loads->wind = wind;
        loads->linear_damping = {-d0, -d1, 0.0, -d2l};
        loads->coriolis = {-crb0 - ca0 + ma0, -crb1 - ca1 + ma1, 0.0, -crb2 - ca2 + ma2};
    }
    return ds;
}

double TankerModel::kinetic_energy(const StateVec &s) const
{
    const double nu[3] = {s[4], s[5], s[7]};
    double e = 0.0;
    for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) {
            e += nu[i] * m_[i][j] * nu[j];
        }
    }
    return 0.5 * e;
}

// ---- ROV ---------------------------------------------------------------------------------------

RovModel::RovModel(const RovParams &p) : p_(p)
{
    m_[0] = p.mass_kg - p.x_udot;
    m_[1] = p.mass_kg - p.y_vdot;
    m_[2] = p.mass_kg - p.z_wdot;
    m_[3] = p.iz_kg_m2 - p.n_rdot;
    for (double mi : m_) {
        if (!(mi > 0.0)) {
            throw Error("rov: mass + added mass must be > 0 in every DOF");
        }
    }
}

StateVec RovModel::deriv(const StateVec &s, const Force4 &tau, const Environment &env,
                         HullLoads *loads) const
{
    const double psi = s[3], u = s[4], v = s[5], w = s[6], r = s[7];
    const double cps = std::cos(psi), sps = std::sin(psi);
    double uc = 0.0, vc = 0.0;
    if (env.current_speed_m_s > 0.0) {
        current_body(env.current_speed_m_s, env.current_from_rad, psi, uc, vc);
    }
    const double ur = u - uc, vr = v - vc;
    const double m = p_.mass_kg;
    // rigid-body and added-mass Coriolis of the horizontal plane (CG at the origin)
    const double c0 = -m * v * r + p_.y_vdot * vr * r;
    const double c1 = m * u * r - p_.x_udot * ur * r;
    const double c3 = -p_.y_vdot * vr * ur + p_.x_udot * ur * vr; // Munk moment
    // damping on the relative velocity: linear + quadratic (SNAME derivatives are negative)
    const Force4 lin{p_.x_u * ur, p_.y_v * vr, p_.z_w * w, p_.n_r * r};
    const Force4 quad{p_.x_uu * std::fabs(ur) * ur, p_.y_vv * std::fabs(vr) * vr,
                      p_.z_ww * std::fabs(w) * w, p_.n_rr * std::fabs(r) * r};
    const double ucd = r * vc, vcd = -r * uc;
    const double f0 = tau[0] - c0 + lin[0] + quad[0] - p_.x_udot * ucd;
    const double f1 = tau[1] - c1 + lin[1] + quad[1] - p_.y_vdot * vcd;
    const double f2 = tau[2] + lin[2] + quad[2] - p_.net_buoyancy_N;
    const double f3 = tau[3] - c3 + lin[3] + quad[3];
    StateVec ds{};
    ds[0] = cps * u - sps * v;
    ds[1] = sps * u + cps * v;
    ds[2] = w;
    ds[3] = r;
    ds[4] = f0 / m_[0];
    ds[5] = f1 / m_[1];
    ds[6] = f2 / m_[2];
    ds[7] = f3 / m_[3];
    if (loads) {
        loads->current = quad;
        loads->wind = {0.0, 0.0, 0.0, 0.0};
        loads->linear_damping = lin;
        loads->coriolis = {-c0 - p_.x_udot * ucd, -c1 - p_.y_vdot * vcd, 0.0, -c3};
    }
    return ds;
}

double RovModel::kinetic_energy(const StateVec &s) const
{
    return 0.5 *
           (m_[0] * s[4] * s[4] + m_[1] * s[5] * s[5] + m_[2] * s[6] * s[6] + m_[3] * s[7] * s[7]);
}

} // namespace hfplant
