#pragma once
// Text forms shared by the command line and the configuration.

#include <array>
#include <cstddef>
#include <optional>
#include <span>
#include <string_view>

namespace sonopilot {

/// Exactly values.size() finite numbers separated by commas, blanks allowed around them, into `values`.
/// False (and `values` unspecified) otherwise.
[[nodiscard]] bool parseNumbers(std::string_view text, std::span<double> values);

/// "a,b,...": exactly N finite numbers separated by commas (parseNumbers). Empty otherwise.
template <std::size_t N>
[[nodiscard]] std::optional<std::array<double, N>> parseNumbers(std::string_view text) {
    std::array<double, N> values{};
    if (!parseNumbers(text, std::span<double>(values))) {
        return std::nullopt;
    }
    return values;
}

/// "x,y,z,rx,ry,rz": a pose in mm and degrees (parseNumbers<6>).
[[nodiscard]] inline std::optional<std::array<double, 6>> parseSixNumbers(std::string_view text) {
    return parseNumbers<6>(text);
}

}  // namespace sonopilot
