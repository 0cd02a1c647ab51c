#pragma once
// Every motion limit in one place. The constants are ceilings: the configuration (`safety.*`) sets the
// working limits and may lower them, never raise them past these (limitsFromConfig refuses). Cartesian rates
// bound the Euclidean norm of the probe tip's translation (robot base frame) and of the rate of its rotation
// vector relative to the home orientation (within the 20 deg cone that rate is within 1% of the angular
// velocity). Joint rates bound each actuator, in its unit: mm for 6-UPS legs, rad for 6-RUS cranks.

#include "sonopilot/core/units.hpp"
#include "sonopilot/motion/geometry.hpp"

namespace sonopilot::config {
class Config;
}

namespace sonopilot::motion {

namespace ceiling {
inline constexpr double kWorkspaceHalfMm = 40.0;
inline constexpr double kConeDeg = 30.0;
inline constexpr double kSpeedMmPerS = 100.0;
inline constexpr double kAccelMmPerS2 = 2000.0;
inline constexpr double kJerkMmPerS3 = 100000.0;
inline constexpr double kAngularSpeedDegPerS = 60.0;
inline constexpr double kAngularAccelDegPerS2 = 1200.0;
inline constexpr double kAngularJerkDegPerS3 = 60000.0;
inline constexpr double kIndentationMm = 15.0;  ///< below first skin contact
inline constexpr double kForceN = 20.0;
inline constexpr double kCycleGapMs =
    50.0;  ///< the longest time between two commands before the clock is stale
}  // namespace ceiling

struct RateLimits {
    double speed = 0.0;  ///< per s
    double accel = 0.0;  ///< per s^2
    double jerk = 0.0;   ///< per s^3
};

struct SafetyLimits {
    double workspaceHalfMm = 25.0;          ///< box half-size about the home probe position, each base axis
    double coneRad = 0.349065850398865915;  ///< 20 deg: the largest rotation away from the home orientation
    RateLimits translation{50.0, 500.0, 20000.0};  ///< mm
    RateLimits rotation{0.523598775598298873, 5.23598775598298873,
                        209.439510239319549};   ///< rad: 30, 300, 12000 deg
    RateLimits joint{200.0, 4000.0, 200000.0};  ///< mm (UPS) or rad (RUS): see limitsFor()
    double maxIndentationMm = 10.0;
    double maxForceN = 12.0;
    double maxCycleGapS = 0.02;
    /// A command sooner than this after the previous one means a faulty clock (the control cycle is 5 ms).
    double minCycleGapS = 0.001;
    /// Targets are clamped this far inside the workspace and the cone, so that the rate limiter's small
    /// overshoot when it settles never reaches the hard limit.
    double marginMm = 0.5;
    double marginRad = units::degToRad(0.5);
};

/// The defaults for a mechanism (the joint rates differ in unit between UPS and RUS).
[[nodiscard]] SafetyLimits defaultLimits(Mechanism mechanism);

/// The limits from `safety.*`. Throws ConfigError naming the key for a value above its ceiling.
[[nodiscard]] SafetyLimits limitsFromConfig(const config::Config& config, Mechanism mechanism);

}  // namespace sonopilot::motion
