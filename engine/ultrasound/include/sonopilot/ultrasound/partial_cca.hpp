#pragma once
// Partial CCA (section IV): when artery and probe are not parallel, the CCA shows as an ellipsoid dark gap,
// hard to tell from other small dark gaps in one frame. While the probe scans, the artery's gap moves across
// the frame and the others stay; so the centres of small dark zones are traced over frames and the width of
// each locus is measured. A wide locus means a partial CCA.

#include <array>
#include <optional>

#include "sonopilot/ultrasound/results.hpp"

namespace sonopilot::ultrasound {

struct PartialCcaResult {
    int zones = 0;              ///< small dark zones in this frame
    double locusWidthPx = 0.0;  ///< widest horizontal extent of a traced centre locus
    std::optional<double> locusWidthMm;
    bool partialCca = false;  ///< the locus is wider than the configured fraction of the image width
};

class PartialCcaTracker {
public:
    /// `minLocusFraction`: locus width, over the image area's width, that marks a partial CCA.
    explicit PartialCcaTracker(double minLocusFraction = 0.25, int maxMissedFrames = 3);
    void reset();
    /// Adds one analysed frame (taken during a scan) and returns the tracker's state.
    const PartialCcaResult& update(const FrameAnalysis& frame);

private:
    struct Track {
        cv::Point2f last;
        float minX = 0.0F;
        float maxX = 0.0F;
        int missed = 0;
        bool live = false;
    };
    static constexpr std::size_t kMaxTracks = 16;
    std::array<Track, kMaxTracks> tracks_{};
    double minLocusFraction_;
    int maxMissedFrames_;
    PartialCcaResult result_;
};

}  // namespace sonopilot::ultrasound
