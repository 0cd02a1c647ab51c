#pragma once
// Joint values between the motion library (Eigen vectors) and the drives (plain arrays): the same numbers, in
// the mechanism's unit (mm for 6-UPS legs, rad for 6-RUS cranks).

#include "sonopilot/devices/robot.hpp"
#include "sonopilot/motion/geometry.hpp"

namespace sonopilot::runtime {

[[nodiscard]] inline devices::JointArray toArray(const motion::Joints& q) {
    devices::JointArray a{};
    for (std::size_t i = 0; i < a.size(); ++i) {
        a[i] = q[static_cast<Eigen::Index>(i)];
    }
    return a;
}

[[nodiscard]] inline motion::Joints toJoints(const devices::JointArray& a) {
    motion::Joints q;
    for (std::size_t i = 0; i < a.size(); ++i) {
        q[static_cast<Eigen::Index>(i)] = a[i];
    }
    return q;
}

}  // namespace sonopilot::runtime
