#include "sonopilot/sequence/surface_path.hpp"

#include <algorithm>
#include <cmath>

namespace sonopilot::sequence {

bool SurfacePath::add(const Eigen::Isometry3d& pose) {
    if (count_ >= kMaxPoints) {
        return false;
    }
    points_[static_cast<std::size_t>(count_++)] = pose;
    return true;
}

Eigen::Isometry3d SurfacePath::at(double s) const {
    if (count_ == 0) {
        return Eigen::Isometry3d::Identity();
    }
    if (count_ == 1) {
        return points_[0];
    }
    s = std::clamp(s, 0.0, end());
    const int i = std::min(static_cast<int>(std::floor(s)), count_ - 2);
    const double u = s - i;
    const auto p = [&](int k) {
        return points_[static_cast<std::size_t>(std::clamp(k, 0, count_ - 1))].translation();
    };
    // Catmull-Rom through p(i) and p(i+1); at the ends the missing neighbour is mirrored.
    const Eigen::Vector3d p1 = p(i);
    const Eigen::Vector3d p2 = p(i + 1);
    const Eigen::Vector3d p0 = i > 0 ? p(i - 1) : Eigen::Vector3d(2.0 * p1 - p2);
    const Eigen::Vector3d p3 = i + 2 < count_ ? p(i + 2) : Eigen::Vector3d(2.0 * p2 - p1);
    const double u2 = u * u;
    const double u3 = u2 * u;
    const Eigen::Vector3d position =
        0.5 * ((2.0 * p1) + (-p0 + p2) * u + (2.0 * p0 - 5.0 * p1 + 4.0 * p2 - p3) * u2 +
               (-p0 + 3.0 * p1 - 3.0 * p2 + p3) * u3);
    const Eigen::Quaterniond q1(points_[static_cast<std::size_t>(i)].linear());
    const Eigen::Quaterniond q2(points_[static_cast<std::size_t>(i + 1)].linear());
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
    pose.linear() = q1.slerp(u, q2).toRotationMatrix();
    pose.translation() = position;
    return pose;
}

Eigen::Isometry3d SurfacePath::continued(double s) const {
    if (count_ < 2 || (s >= 0.0 && s <= end())) {
        return at(s);
    }
    const bool past = s > end();
    const auto endPoint = static_cast<std::size_t>(past ? count_ - 1 : 0);
    const auto inward = static_cast<std::size_t>(past ? count_ - 2 : 1);
    const double beyond = past ? s - end() : -s;  // in units of s, > 0
    const Eigen::Isometry3d& e = points_[endPoint];
    const Eigen::Isometry3d& n = points_[inward];
    // The turn from the neighbour to the end, continued in proportion.
    const Eigen::AngleAxisd turn(Eigen::Quaterniond(n.linear()).inverse() * Eigen::Quaterniond(e.linear()));
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
    pose.linear() = e.linear() * Eigen::AngleAxisd(beyond * turn.angle(), turn.axis()).toRotationMatrix();
    pose.translation() = e.translation() + beyond * (e.translation() - n.translation());
    return pose;
}

double SurfacePath::mmPerUnit(double s) const {
    if (count_ < 2) {
        return 1.0;
    }
    // Beyond the ends (continued) the end's rate holds.
    const double within = std::clamp(s, 0.0, end());
    const double a = std::clamp(within - 0.05, 0.0, end());
    const double b = std::clamp(within + 0.05, 0.0, end());
    return b > a ? std::max(1e-3, (at(b).translation() - at(a).translation()).norm() / (b - a)) : 1.0;
}

}  // namespace sonopilot::sequence
