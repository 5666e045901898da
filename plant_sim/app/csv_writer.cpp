// hf-plant ground-truth CSV.
#include "csv_writer.hpp"

#include <cerrno>
#include <cstring>
#include <stdexcept>

namespace hfapp
{

std::string csv_header(unsigned n)
{
    std::string h = "t_s,x_m,y_m,psi_rad,u_m_s,v_m_s,r_rad_s,z_m,cp_x_m,cp_y_m,cp_err_m,"
                    "X_wind_N,Y_wind_N,N_wind_Nm,X_current_N,Y_current_N,N_current_Nm,"
                    "X_wave2_N,Y_wave2_N,N_wave2_Nm,X_thrust_N,Y_thrust_N,N_thrust_Nm,"
                    "wf_surge_m,wf_sway_m,wf_yaw_rad";
    for (const char *q : {"thrust_N", "angle_rad", "rpm", "faults"}) {
        for (unsigned i = 0; i < n; ++i) {
            h += ",thr" + std::to_string(i) + "_" + q;
        }
    }
    return h;
}

CsvWriter::CsvWriter(const std::string &path, unsigned n_thrusters) : n_(n_thrusters)
{
    f_ = std::fopen(path.c_str(), "w");
    if (f_ == nullptr) {
        throw std::runtime_error("cannot write CSV '" + path + "': " + std::strerror(errno));
    }
    (void)std::fprintf(f_, "%s\n", csv_header(n_).c_str());
}

CsvWriter::~CsvWriter()
{
    if (f_ != nullptr) {
        (void)std::fclose(f_);
    }
}

void CsvWriter::row(double t, const hfplant::State &s, const std::array<double, 2> &cp, double err,
                    const holdfast::ground_truth_t &g, const hfplant::WaveMotion &wm,
                    const int32_t *flags)
{
    (void)std::fprintf(f_, "%.3f,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g", t, s.x_m,
                       s.y_m, s.psi_rad, s.u_m_s, s.v_m_s, s.r_rad_s, s.z_m, cp[0], cp[1], err);
    for (const double *v : {g.tau_wind, g.tau_current, g.tau_wave, g.tau_thrust}) {
        (void)std::fprintf(f_, ",%.6g,%.6g,%.6g", v[0], v[1], v[2]);
    }
    (void)std::fprintf(f_, ",%.9g,%.9g,%.9g", wm.surge_m, wm.sway_m, wm.yaw_rad);
    for (const double *v : {g.thrust_N, g.angle_rad, g.rpm}) {
        for (unsigned i = 0; i < n_; ++i) {
            (void)std::fprintf(f_, ",%.6g", v[i]);
        }
    }
    for (unsigned i = 0; i < n_; ++i) {
        (void)std::fprintf(f_, ",%d", flags[i]);
    }
    (void)std::fputc('\n', f_);
}

} // namespace hfapp
