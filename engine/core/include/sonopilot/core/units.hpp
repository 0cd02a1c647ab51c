#pragma once
// Engine units: millimetres, radians, seconds, newtons. Other units appear only at the edges (config keys in
// degrees, the UI), and always in names (`yaw_deg`, `cycle_ms`). These helpers do the conversions in one
// place.

#include <numbers>

namespace sonopilot::units {

inline constexpr double kPi = std::numbers::pi;

[[nodiscard]] constexpr double degToRad(double deg) noexcept {
    return deg * kPi / 180.0;
}
[[nodiscard]] constexpr double radToDeg(double rad) noexcept {
    return rad * 180.0 / kPi;
}
[[nodiscard]] constexpr double msToS(double ms) noexcept {
    return ms / 1000.0;
}
[[nodiscard]] constexpr double sToMs(double s) noexcept {
    return s * 1000.0;
}
[[nodiscard]] constexpr double mToMm(double m) noexcept {
    return m * 1000.0;
}
[[nodiscard]] constexpr double mmToM(double mm) noexcept {
    return mm / 1000.0;
}

}  // namespace sonopilot::units
