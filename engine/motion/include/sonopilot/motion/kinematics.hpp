#pragma once
// Kinematics of the parallel mechanism for the probe pose T_base_probe (robot base frame).
//
// Inverse kinematics is closed-form for both mechanisms. Forward kinematics is Newton's method on the inverse
// kinematics with the Jacobian, from a starting guess (the previous pose, or home), with a convergence check.
// The Jacobian maps the probe tip's twist in the base frame, [v (mm/s); w (rad/s)], to joint rates.

#include <optional>

#include "sonopilot/motion/geometry.hpp"

namespace sonopilot::motion {

using Jacobian = Eigen::Matrix<double, 6, 6>;
using Twist = Eigen::Matrix<double, 6, 1>;  ///< [v; w]: translation (mm) then rotation vector (rad)

enum class IkStatus { Ok, NonFinite, Unreachable };
enum class FkStatus { Ok, NonFinite, NotConverged, Singular };

struct IkResult {
    IkStatus status = IkStatus::Unreachable;
    Joints joints = Joints::Zero();
    int failedLeg = -1;  ///< the first leg with no solution, for Unreachable
};

struct FkResult {
    FkStatus status = FkStatus::NotConverged;
    Eigen::Isometry3d probe = Eigen::Isometry3d::Identity();
    int iterations = 0;
    double residual = 0.0;  ///< max |joint error| at the end, in joint units
};

class Kinematics {
public:
    explicit Kinematics(Geometry geometry);

    [[nodiscard]] const Geometry& geometry() const noexcept { return geometry_; }
    [[nodiscard]] Eigen::Isometry3d home() const { return geometry_.homeProbe(); }
    [[nodiscard]] IkResult inverse(const Eigen::Isometry3d& probe) const;
    /// Newton from `guess` (home if none), continued along the guess's assembly mode, until every joint error
    /// is below `toleranceJoint`.
    [[nodiscard]] FkResult forward(const Joints& joints, const std::optional<Eigen::Isometry3d>& guess = {},
                                   double toleranceJoint = 1e-11, int maxIterations = 40) const;
    /// dq = J [v; w] at `probe`. Empty when the pose is unreachable or a leg is at a singular configuration.
    [[nodiscard]] std::optional<Jacobian> jacobian(const Eigen::Isometry3d& probe) const;
    /// The same where the caller already solved `joints` = inverse(probe).joints (no second inverse).
    [[nodiscard]] std::optional<Jacobian> jacobian(const Eigen::Isometry3d& probe,
                                                   const Joints& joints) const;
    /// The condition number of the Jacobian with rotation scaled by the characteristic length (so that both
    /// halves are in mm); infinity when the Jacobian does not exist.
    [[nodiscard]] double condition(const Eigen::Isometry3d& probe) const;
    [[nodiscard]] double condition(const Eigen::Isometry3d& probe, const Joints& joints) const;
    [[nodiscard]] bool withinJointRange(const Joints& joints) const;

private:
    [[nodiscard]] FkResult newton(const Joints& joints, const Eigen::Isometry3d& start, double toleranceJoint,
                                  int maxIterations) const;
    Geometry geometry_;
    std::array<Eigen::Vector3d, 6> probeAnchorsMm_;  ///< platform anchors in the probe frame
    std::array<Eigen::Vector3d, 6> crankRadial_;     ///< RUS: unit crank direction at angle 0
    std::array<Eigen::Vector3d, 6> crankNormal_;     ///< RUS: unit crank direction at angle +90 deg
};

/// Moves a pose by a twist: translation added, rotation vector applied on the left (in the base frame).
[[nodiscard]] Eigen::Isometry3d applyTwist(const Eigen::Isometry3d& pose, const Twist& twist);
/// The twist that moves `from` to `to` (inverse of applyTwist).
[[nodiscard]] Twist twistBetween(const Eigen::Isometry3d& from, const Eigen::Isometry3d& to);
[[nodiscard]] bool isFinite(const Eigen::Isometry3d& pose);

}  // namespace sonopilot::motion
