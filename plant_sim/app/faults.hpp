/// @file faults.hpp
/// The fault list of one hf-plant run: the scenario's failure schedule plus the faults arriving
/// over LCM (fault_injection_t), applied to the plant in time order.
#pragma once

#include "scenario.hpp"

#include "hfplant/plant.hpp"

#include <holdfast/fault_injection_t.hpp>

#include <cstddef>
#include <cstdint>
#include <vector>

namespace hfapp
{

/// Applies due faults to one plant and keeps the power-lost mask.
class FaultSchedule
{
  public:
    /// The schedule starts as sc.failures; `quiet` silences the per-fault notes on stderr.
    FaultSchedule(const Scenario &sc, std::size_t n_thrusters, bool quiet);
    /// Apply every fault due at or before t (s, with 1e-9 s slack), in time order.
    void apply_due(double t, hfplant::Plant &plant);
    /// Check an LCM fault_injection_t (action, sensor, mask or power group, derate factor);
    /// add it to the schedule, or count it rejected with a message on stderr.
    void add_from_lcm(const holdfast::fault_injection_t &m);
    /// Bit i: thruster index i lost its power group (FAULT_POWER_LOST).
    uint32_t power_lost_mask() const
    {
        return power_lost_;
    }
    /// Faults applied so far (schedule + LCM).
    uint64_t applied() const
    {
        return applied_;
    }
    /// LCM faults refused.
    uint64_t rejected() const
    {
        return rejected_;
    }

  private:
    void apply(const Fault &f, double t, hfplant::Plant &plant);
    const Scenario &sc_;
    std::size_t n_;
    bool quiet_;
    std::vector<Fault> faults_;
    std::size_t next_ = 0;
    uint32_t power_lost_ = 0;
    uint64_t applied_ = 0, rejected_ = 0;
};

} // namespace hfapp
