#pragma once
// The lumen's apparent diameter along a scan, and where it peaks. A plane cutting a tube at a distance y from
// its axis shows a chord of 2 sqrt(R^2 - y^2), so the squared diameter is a parabola in y with its top on the
// axis; and turning the array about the beam, the mean chord is widest when the array is aligned with the
// artery. The peak is found by a least-squares parabola through the samples around the largest one, which
// averages out the frame-to-frame noise of the diameter (speckle) that a plain maximum would keep.

#include <array>
#include <cstddef>
#include <optional>

namespace sonopilot::sequence {

class LumenProfile {
public:
    static constexpr std::size_t kCapacity = 512;

    void clear() noexcept { count_ = 0; }
    /// A sample at scan position `pos` (mm or rad), with the frame's intima score; a frame without the vessel
    /// is a gap (diameter 0). Beyond the capacity samples are dropped.
    void add(double pos, double diameterMm, int score = 0) noexcept;
    /// The best score of the samples within `halfWidth` of `pos`.
    [[nodiscard]] int bestScoreNear(double pos, double halfWidth) const noexcept;
    [[nodiscard]] std::size_t size() const noexcept { return count_; }
    /// The position of the widest lumen of the vessel seen nearest `anchor` (the one being followed); empty
    /// without enough samples. The fit covers that vessel's run of samples: it ends at a gap, or where the
    /// diameter jumps (another vessel), so a neighbouring vessel is left out.
    [[nodiscard]] std::optional<double> peak(double anchor) const;

private:
    std::array<double, kCapacity> pos_{};
    std::array<double, kCapacity> diameter_{};
    std::array<int, kCapacity> score_{};
    std::size_t count_ = 0;
};

}  // namespace sonopilot::sequence
