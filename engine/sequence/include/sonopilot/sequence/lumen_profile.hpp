#pragma once
// The lumen along a scan: where the plane is on the artery's axis, and where the array is aligned with it.
// - Across (y): a plane cutting a tube at a distance y from its axis shows a chord of 2 sqrt(R^2 - y^2), so
//   the squared diameter is a parabola in y with its top on the axis. A least-squares parabola through the
//   vessel's samples averages out the frame-to-frame noise (speckle, pulse) that a plain maximum would keep.
// - About the beam (z): a plane at an angle t to the tube cuts it ever further from the axis along the array,
//   and the squared chord's curvature along the image is -4 sin^2 t (ImageFeedback::chordCurvature). Over a
//   turn that is -4 k (p - p0)^2 with its top where the array is aligned; fitting p0 (and k, which the
//   contour's smoothing lowers) places the alignment even outside the turn's range. The intima score, which
//   the paper uses here, only rises within a few degrees of alignment (the specular double line).

#include <array>
#include <cstddef>
#include <optional>
#include <utility>

namespace sonopilot::sequence {

class LumenProfile {
public:
    static constexpr std::size_t kCapacity = 512;

    /// One frame at scan position `pos` (mm or rad); a frame without the vessel is a gap (diameter 0).
    struct Sample {
        double pos = 0.0;
        double diameterMm = 0.0;
        double depthMm = 0.0;  ///< of the lumen's centre
        int score = 0;         ///< intima score
        int lineScore = 0;     ///< double-line score (ImageFeedback::doubleLineScore)
        std::optional<double> chordCurvature;
        /// Where the scores stand, where that is not `pos`: a median over the last frames is the middle
        /// frame's.
        std::optional<double> scorePos;
        [[nodiscard]] double scoreAt() const noexcept { return scorePos.value_or(pos); }
    };

    void clear() noexcept { count_ = 0; }
    /// Beyond the capacity samples are dropped, as are non-finite ones.
    void add(const Sample& sample) noexcept;
    /// The best score of the samples within `halfWidth` of `pos`.
    [[nodiscard]] int bestScoreNear(double pos, double halfWidth) const noexcept;
    [[nodiscard]] std::size_t size() const noexcept { return count_; }
    /// The position of the widest lumen of the vessel seen nearest `anchor` (the one being followed); empty
    /// without enough samples. The fit covers that vessel's run of samples: it ends at a gap, or where the
    /// diameter or the depth jumps (another vessel: the IJV beside or above the CCA), so a neighbouring
    /// vessel is left out.
    [[nodiscard]] std::optional<double> peak(double anchor) const;
    struct Extent {
        double from = 0.0;  ///< the first and last position of the vessel's run of samples
        double to = 0.0;
        double widestMm = 0.0;  ///< its largest diameter
        double depthMm = 0.0;   ///< the lumen centre's depth there
    };
    /// The run of the vessel seen nearest `anchor` (as `peak` takes it).
    [[nodiscard]] std::optional<Extent> extent(double anchor) const;
    /// A position in the longest run of one vessel, an anchor for `peak` and `extent`; empty where no run
    /// has enough samples.
    [[nodiscard]] std::optional<double> longestRun() const;
    struct ScorePeak {
        double pos = 0.0;      ///< where the intima score, averaged over a window, is highest
        double mean = 0.0;     ///< that average
        double typical = 0.0;  ///< the median score over the vessel's run
    };
    /// Where the intima score (or the one `score` names), averaged over `halfWidth` either side, is highest
    /// over the same vessel's run, among the samples within `within` of `around`.
    [[nodiscard]] std::optional<ScorePeak> scorePeak(double anchor, double halfWidth, double around,
                                                     double within,
                                                     int Sample::*score = &Sample::score) const;
    /// Where the array is aligned with the vessel (a turn's positions in rad), from the chord curvature over
    /// the vessel's run, searched within `within` of the turn's centre; empty without enough samples.
    [[nodiscard]] std::optional<double> alignment(double anchor, double within) const;

private:
    /// The first and last sample of the run of the vessel seen nearest `anchor`.
    [[nodiscard]] std::optional<std::pair<std::size_t, std::size_t>> run(double anchor) const;
    /// Neighbouring samples a and b show the same vessel: no gap, and no jump in diameter or depth.
    [[nodiscard]] bool sameVessel(std::size_t a, std::size_t b) const noexcept;
    /// The first and last sample of the run through sample i.
    [[nodiscard]] std::pair<std::size_t, std::size_t> runThrough(std::size_t i) const noexcept;

    std::array<Sample, kCapacity> samples_{};
    std::size_t count_ = 0;
};

}  // namespace sonopilot::sequence
