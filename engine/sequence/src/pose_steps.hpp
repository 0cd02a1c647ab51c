#pragma once
// Moves of a probe pose in its own frame, shared by the sequence's state machine and its states.

#include <Eigen/Geometry>

namespace sonopilot::sequence::detail {

/// The pose moved by `probeFrameMm`, given in the probe's own frame.
[[nodiscard]] inline Eigen::Isometry3d translated(const Eigen::Isometry3d& pose,
                                                  const Eigen::Vector3d& probeFrameMm) {
    Eigen::Isometry3d p = pose;
    p.translation() += pose.linear() * probeFrameMm;
    return p;
}

/// The pose turned by `rad` about `probeAxis` (probe frame) through the probe tip.
[[nodiscard]] inline Eigen::Isometry3d rotated(const Eigen::Isometry3d& pose,
                                               const Eigen::Vector3d& probeAxis, double rad) {
    Eigen::Isometry3d p = pose;
    p.linear() = pose.linear() * Eigen::AngleAxisd(rad, probeAxis).toRotationMatrix();
    return p;
}

}  // namespace sonopilot::sequence::detail
