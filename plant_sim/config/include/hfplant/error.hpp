/// @file error.hpp
/// The one exception type of the plant simulator's readers and physics.
#pragma once

#include <stdexcept>
#include <string>

namespace hfplant
{

/// Any error while loading or checking plant data. Reader errors read
/// "file:line: table.key: what is wrong" (line omitted where none applies).
class Error : public std::runtime_error
{
  public:
    explicit Error(const std::string &what) : std::runtime_error(what) {}
};

} // namespace hfplant
