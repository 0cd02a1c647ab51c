#pragma once
// The one safety limiter every motion command passes before a drive sees it (libfranka's rate limiter and
// finite checks are the model).
//
// It turns a target probe pose (T_base_probe) into the setpoint of this cycle. It fails closed:
// - a non-finite or invalid target, a non-finite measurement, a clock that did not advance by at least
//   minCycleGapS, or a gap longer than maxCycleGapS means no motion: the setpoint stays where it was
//   (Rejected);
// - a target outside the workspace box, the orientation cone or the indentation limit is clamped into them;
// - the step towards the target obeys the per-axis speed, acceleration and jerk limits;
// - the resulting setpoint is then verified against every limit (workspace, cone, indentation, inverse
//   kinematics, actuator range, singularity, Cartesian and joint rates, force, actuators measured out of
//   range); if any fails, it is Rejected and the setpoint stays where it was.
// A Rejected command is a stop: the limiter's rate state returns to rest, so the setpoints that follow start
// again from standstill and respect the limits from there.

#include <cstdint>
#include <optional>
#include <string>

#include "sonopilot/motion/kinematics.hpp"
#include "sonopilot/motion/limits.hpp"

namespace sonopilot::motion {

enum class Verdict : std::uint8_t {
    Passed,    ///< the setpoint is the target
    Limited,   ///< the setpoint moves towards the target within the limits (clamped or rate-limited)
    Rejected,  ///< no motion: the setpoint is the previous one
};

/// Why a command was limited or rejected; a bit set.
enum class Reason : std::uint32_t {
    None = 0,
    NotInitialised = 1U << 0,
    NonFinite = 1U << 1,
    InvalidPose = 1U << 2,  ///< the rotation is not a rotation
    BadClock = 1U << 3,     ///< the time did not advance (by minCycleGapS) or is not finite
    StaleClock = 1U << 4,   ///< longer than maxCycleGapS since the previous command
    Workspace = 1U << 5,
    Orientation = 1U << 6,
    Indentation = 1U << 7,
    Speed = 1U << 8,
    Acceleration = 1U << 9,
    Jerk = 1U << 10,
    Unreachable = 1U << 11,  ///< no inverse kinematics solution
    JointRange = 1U << 12,
    JointRate = 1U << 13,
    Singular = 1U << 14,
    ActuatorOutOfRange =
        1U << 15,      ///< a measured actuator is beyond its range and the command does not bring it back
    Force = 1U << 16,  ///< the contact force is over the limit and the command does not relieve it
    Hold = 1U << 17,   ///< an explicit stop
};

[[nodiscard]] constexpr std::uint32_t bit(Reason r) noexcept {
    return static_cast<std::uint32_t>(r);
}
/// "workspace, speed": the names of the reasons in a set.
[[nodiscard]] std::string reasonsText(std::uint32_t reasons);

/// The skin plane where the probe first touched, for the indentation limit.
struct SkinContact {
    Eigen::Vector3d pointMm = Eigen::Vector3d::Zero();         ///< probe tip at first contact, robot base
    Eigen::Vector3d outwardNormal = Eigen::Vector3d::UnitZ();  ///< unit, out of the skin, robot base
    /// How far `tipMm` lies below the contact plane.
    [[nodiscard]] double depthMm(const Eigen::Vector3d& tipMm) const {
        return (pointMm - tipMm).dot(outwardNormal);
    }
};

struct LimiterInput {
    double tS = 0.0;  ///< this cycle's clock time
    Eigen::Isometry3d target = Eigen::Isometry3d::Identity();
    std::optional<Joints> measured;  ///< actuator positions read this cycle
    std::optional<double> forceN;    ///< contact force estimate, where one exists
};

struct LimiterOutput {
    Verdict verdict = Verdict::Rejected;
    std::uint32_t reasons = 0;      ///< everything that limited or stopped this command
    std::uint32_t rejectedFor = 0;  ///< for Rejected: the checks that failed (a subset of reasons)
    Eigen::Isometry3d setpoint = Eigen::Isometry3d::Identity();
    Joints joints = Joints::Zero();
};

class SafetyLimiter {
public:
    SafetyLimiter(Kinematics kinematics, SafetyLimits limits);

    /// Starts from `pose` at rest at time tS (the measured pose when the drives are enabled). Returns false,
    /// and stays uninitialised, if the pose itself violates a static limit.
    [[nodiscard]] bool reset(const Eigen::Isometry3d& pose, double tS);
    [[nodiscard]] bool initialised() const noexcept { return initialised_; }
    /// Back to uninitialised (the drives were disabled): reset() again before any motion.
    void release() noexcept { initialised_ = false; }
    [[nodiscard]] LimiterOutput limit(const LimiterInput& input);
    /// An explicit stop: the setpoint stays, the rate state returns to rest.
    [[nodiscard]] LimiterOutput hold(double tS);

    void setSkinContact(std::optional<SkinContact> contact) noexcept { contact_ = contact; }
    [[nodiscard]] const std::optional<SkinContact>& skinContact() const noexcept { return contact_; }
    [[nodiscard]] const SafetyLimits& limits() const noexcept { return limits_; }
    [[nodiscard]] const Kinematics& kinematics() const noexcept { return kinematics_; }
    [[nodiscard]] const Eigen::Isometry3d& setpoint() const noexcept { return setpoint_; }

    /// Where a target would be clamped to (workspace, cone, indentation), before rate limiting.
    [[nodiscard]] Eigen::Isometry3d clampedTarget(const Eigen::Isometry3d& target) const;
    /// The pose's coordinates the limits act on: position minus the home position (mm), and the rotation
    /// vector from the home orientation (rad).
    [[nodiscard]] Twist coordinates(const Eigen::Isometry3d& pose) const;
    [[nodiscard]] Eigen::Isometry3d poseAt(const Twist& coordinates) const;

private:
    [[nodiscard]] LimiterOutput reject(std::uint32_t failed, std::uint32_t limitedBy = 0);
    [[nodiscard]] std::uint32_t clampTarget(Twist& x) const;
    [[nodiscard]] std::uint32_t verify(const Twist& x, const Eigen::Isometry3d& pose, const Joints& q,
                                       const Twist& v, const Twist& a, const Joints& qd, const Joints& qdd,
                                       const LimiterInput& in, double dtS) const;
    void toRest();

    Kinematics kinematics_;
    SafetyLimits limits_;
    Eigen::Isometry3d home_;
    std::optional<SkinContact> contact_;
    bool initialised_ = false;
    double lastT_ = 0.0;
    Eigen::Isometry3d setpoint_ = Eigen::Isometry3d::Identity();
    Twist x_ = Twist::Zero();  ///< coordinates of the setpoint
    Twist v_ = Twist::Zero();
    Twist a_ = Twist::Zero();
    Joints q_ = Joints::Zero();
    Joints qd_ = Joints::Zero();
    Joints qdd_ = Joints::Zero();
};

}  // namespace sonopilot::motion
