#pragma once
// What the probe sequence needs of one analysed B-mode frame: a small value that crosses from the analysis
// workers to the control thread through a latest-value slot (no allocation, no pointers into the analyzer).

#include <cstdint>
#include <optional>

#include "sonopilot/ultrasound/partial_cca.hpp"
#include "sonopilot/ultrasound/results.hpp"

namespace sonopilot::sequence {

/// What the sequence tells the analysis about the frames to come (it crosses back from the control thread).
struct AnalysisCue {
    std::uint32_t scanEpoch = 0;  ///< the partial-CCA locus restarts when it changes
    /// The identified CCA's depth below the face (mm), once the IJV test has passed it: the analysis follows
    /// that vessel rather than another one in the same frame.
    std::optional<double> followDepthMm;
    /// The depth of the last vein the IJV test rejected: the analysis passes over it where another vessel
    /// shows.
    std::optional<double> avoidDepthMm;
    /// The imaging depth the sequence asks of the scanner (mm); none: the preset's.
    std::optional<double> imagingDepthMm;
    /// The sequence's state reads the intima score (readsIntima): the analysis finds the far wall's layers
    /// only then.
    bool intimaWanted = true;
    /// The sequence's state reads the tissue's slide along the array (readsTissueSlide): the analysis
    /// measures it (a phase correlation of each frame against the one before, some milliseconds a frame)
    /// only then.
    bool slideWanted = false;
};

struct ImageFeedback {
    std::uint64_t frameIndex = 0;
    double frameS = 0.0;     ///< the source's time stamp of the frame
    double analysedS = 0.0;  ///< when its analysis finished
    bool ok = false;         ///< analysed; false for a corrupt or unreadable frame
    // Contact (eq. 4) and partial contact
    bool contactEvent = false;
    bool tissueVisible = false;
    ultrasound::Side gapSide = ultrasound::Side::None;  ///< a dark vertical band at this end of the image
    // The CCA
    bool vessel = false;                   ///< a longitudinal section of a vessel
    bool clear = false;                    ///< penalty below 20% of the width
    const char* noVesselReason = nullptr;  ///< why no vessel was found (the analysis' static text)
    double diameterMm = 0.0;
    double centreOffsetMm = 0.0;  ///< of the lumen's centre from the image's centre column, along probe x
    double depthMm = 0.0;         ///< of the lumen's centre below the face
    int intimaScore = 0;          ///< the far wall's (the paper's score)
    int doubleLineScore = 0;      ///< the far wall's, of the columns showing both lines (WallLayers)
    /// The quadratic coefficient of the squared diameter along the array, d^2(x) = a + b x + c x^2 (x in mm
    /// from the image centre): a plane at an angle t to a tube of radius R cuts it at a distance growing
    /// with x sin t, so c = -4 sin^2 t, whatever the plane's offset. Near 0 when aligned; none without
    /// enough columns.
    std::optional<double> chordCurvature;
    /// The dark band nearest the cue's followed depth (within the analysis' follow tolerance), whether or
    /// not it passed as a vessel: a followed artery whose wall band the vein beside it darkens still shows
    /// here, a collapsed vein does not (or as a sliver). None when nothing was followed or nothing is there.
    std::optional<double> followedDiameterMm;
    double followedDepthMm = 0.0;
    bool followedIsVessel = false;  ///< that band is the vessel this frame shows
    bool partialCca = false;        ///< a wide locus of a small dark zone during this scan
    std::uint32_t scanEpoch = 0;    ///< the scan the partial-CCA locus belongs to
    /// How far the tissue moved along the array (probe x) since the stream's previous frame
    /// (ultrasound::TissueMotion); none where it could not be measured.
    std::optional<double> tissueAlongMm;
};

/// The frame shows the vessel a sequence holds: the vessel shown is the followed one (the analysis prefers
/// it), or nothing is followed (`following`: the frame was analysed with AnalysisCue::followDepthMm). The
/// hold and the scan's judge both read frames so.
[[nodiscard]] inline bool showsFollowedVessel(const ImageFeedback& f, bool following) noexcept {
    return f.vessel && (!following || f.followedIsVessel);
}

/// Condenses one analysis. `spacingMm` is the working spacing of the analysis.
[[nodiscard]] ImageFeedback feedbackFrom(const ultrasound::FrameAnalysis& analysis,
                                         const ultrasound::PartialCcaResult& partial,
                                         std::uint64_t frameIndex, double frameS, double analysedS,
                                         const AnalysisCue& cue);

}  // namespace sonopilot::sequence
