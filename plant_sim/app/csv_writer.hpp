/// @file csv_writer.hpp
/// hf-plant's ground-truth CSV (--csv FILE): one row per measurement instant, columns in
/// docs/scenarios.md.
#pragma once

#include "hfplant/plant.hpp"

#include <holdfast/ground_truth_t.hpp>

#include <array>
#include <cstdint>
#include <cstdio>
#include <string>

namespace hfapp
{

/// The CSV header line (without newline) for a vessel with n thrusters (docs/scenarios.md).
std::string csv_header(unsigned n_thrusters);

/// An open CSV file with its header written. Rows are buffered by stdio; the destructor closes
/// (and so flushes) the file.
class CsvWriter
{
  public:
    /// Create/truncate `path` and write the header. Throws std::runtime_error on failure.
    CsvWriter(const std::string &path, unsigned n_thrusters);
    ~CsvWriter();
    CsvWriter(const CsvWriter &) = delete;
    CsvWriter &operator=(const CsvWriter &) = delete;
    /// One row: time, state, control point and its error, the loads / thruster values of the
    /// ground-truth message g, the wave-frequency motion and the fault flags (n_thrusters).
    void row(double t_s, const hfplant::State &s, const std::array<double, 2> &cp, double cp_err_m,
             const holdfast::ground_truth_t &g, const hfplant::WaveMotion &wm,
             const int32_t *flags);

  private:
    std::FILE *f_ = nullptr;
    unsigned n_;
};

} // namespace hfapp
