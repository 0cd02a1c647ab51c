#include "sonopilot/motion/limits.hpp"

#include <string>

#include "sonopilot/core/config.hpp"
#include "sonopilot/core/errors.hpp"
#include "sonopilot/core/units.hpp"

namespace sonopilot::motion {
namespace {

double bounded(const config::Config& c, const char* key, double ceilingValue) {
    const double value = c.getNumber(key);
    if (!(value > 0.0) || value > ceilingValue) {
        throw ConfigError(
            key, std::to_string(value),
            "number in (0, " + std::to_string(ceilingValue) + "] (the ceiling in motion/limits.hpp)",
            "configuration");
    }
    return value;
}

}  // namespace

SafetyLimits defaultLimits(Mechanism mechanism) {
    SafetyLimits limits;
    if (mechanism == Mechanism::Rus) {
        // Crank rates in rad: the 30 mm cranks turn about 1/30 rad per mm of rod travel.
        limits.joint = {8.0, 160.0, 8000.0};
    }
    return limits;
}

SafetyLimits limitsFromConfig(const config::Config& c, Mechanism mechanism) {
    using namespace ceiling;
    using units::degToRad;
    SafetyLimits l = defaultLimits(mechanism);
    l.workspaceHalfMm = bounded(c, "safety.workspace_mm", kWorkspaceHalfMm);
    l.coneRad = degToRad(bounded(c, "safety.cone_deg", kConeDeg));
    l.translation = {bounded(c, "safety.speed_mm_s", kSpeedMmPerS),
                     bounded(c, "safety.accel_mm_s2", kAccelMmPerS2),
                     bounded(c, "safety.jerk_mm_s3", kJerkMmPerS3)};
    l.rotation = {degToRad(bounded(c, "safety.angular_speed_deg_s", kAngularSpeedDegPerS)),
                  degToRad(bounded(c, "safety.angular_accel_deg_s2", kAngularAccelDegPerS2)),
                  degToRad(bounded(c, "safety.angular_jerk_deg_s3", kAngularJerkDegPerS3))};
    l.maxIndentationMm = bounded(c, "safety.max_indentation_mm", kIndentationMm);
    l.maxForceN = bounded(c, "safety.max_force_n", kForceN);
    l.maxCycleGapS = units::msToS(bounded(c, "safety.max_cycle_gap_ms", kCycleGapMs));
    return l;
}

}  // namespace sonopilot::motion
