#pragma once
// Text forms shared by the command line and the configuration.

#include <array>
#include <optional>
#include <string_view>

namespace sonopilot {

/// "x,y,z,rx,ry,rz": exactly six finite numbers separated by commas, blanks allowed around them (a pose in mm
/// and degrees). Empty otherwise.
[[nodiscard]] std::optional<std::array<double, 6>> parseSixNumbers(std::string_view text);

}  // namespace sonopilot
