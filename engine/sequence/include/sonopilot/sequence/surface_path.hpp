#pragma once
// The scanning path over the neck: the probe poses recorded at the surface points (Fig. 6a), interpolated so
// that along it the probe keeps contact with the skin at a right angle. Poses are T_base_probe at first
// contact; the path parameter s runs from 0 (the first point) to size() - 1 (the last).

#include <array>

#include <Eigen/Geometry>

namespace sonopilot::sequence {

class SurfacePath {
public:
    static constexpr int kMaxPoints = 8;

    void clear() noexcept { count_ = 0; }
    /// Returns false when the path is full.
    bool add(const Eigen::Isometry3d& pose);
    [[nodiscard]] int size() const noexcept { return count_; }
    [[nodiscard]] double end() const noexcept { return count_ > 0 ? count_ - 1.0 : 0.0; }
    /// The pose at s (clamped to the path): positions by a Catmull-Rom spline through the points, so the
    /// path bends with the neck; orientations by slerp between neighbouring points.
    [[nodiscard]] Eigen::Isometry3d at(double s) const;
    /// The pose at s, within the path as `at`, and beyond its ends continued along the end's tangent, turning
    /// as the last stretch turned: on a convex neck that line runs above the skin, never into it.
    [[nodiscard]] Eigen::Isometry3d continued(double s) const;
    /// Path length per unit of s near s, in mm; beyond the ends, the end's.
    [[nodiscard]] double mmPerUnit(double s) const;

private:
    std::array<Eigen::Isometry3d, kMaxPoints> points_{};
    int count_ = 0;
};

}  // namespace sonopilot::sequence
