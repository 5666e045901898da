/// @file clock.hpp
/// The two clocks of hf-plant: monotonic seconds for pacing and timeouts, wall-clock
/// microseconds for message timestamps.
#pragma once

#include <cstdint>
#include <ctime>

namespace hfapp
{

/// CLOCK_MONOTONIC in seconds (pacing, reply timeouts).
inline double mono_s()
{
    timespec ts{};
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

/// CLOCK_REALTIME in microseconds (timestamp_us of published messages).
inline int64_t wall_us()
{
    timespec ts{};
    clock_gettime(CLOCK_REALTIME, &ts);
    return static_cast<int64_t>(ts.tv_sec) * 1000000 + ts.tv_nsec / 1000;
}

} // namespace hfapp
