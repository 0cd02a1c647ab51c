#pragma once
// The detection stage of the pipeline: a B-mode frame in, the sequence's ImageFeedback out. It owns the
// stream's analyzer (eq. 4 compares consecutive frames of one stream, so one stream has one analyzer) and the
// partial-CCA locus tracker, which restarts whenever the sequence starts a new scan (its scan epoch). It
// follows the vessel the sequence has identified (the cue's depth). Once the probe is on the skin it sets the
// scanner's gain and TGC, and where the tissue at the artery's depths stays at the noise its transmit
// frequency (ultrasound::AutoGain), where the source takes them. While the sequence holds it measures the
// tissue's slide along the array from each frame to the next (ultrasound::TissueMotion).

#include <cstdint>
#include <optional>

#include "sonopilot/devices/ultrasound_frame.hpp"
#include "sonopilot/devices/ultrasound_source.hpp"
#include "sonopilot/sequence/feedback.hpp"
#include "sonopilot/ultrasound/analyzer.hpp"
#include "sonopilot/ultrasound/auto_gain.hpp"
#include "sonopilot/ultrasound/partial_cca.hpp"
#include "sonopilot/ultrasound/tissue_motion.hpp"

namespace sonopilot::runtime {

class AnalysisStage {
public:
    explicit AnalysisStage(ultrasound::AnalysisParams params = {}, ultrasound::AutoGainParams gain = {});

    /// A corrupt or unreadable frame gives a result with ok = false (it still counts as the stream alive for
    /// nothing: the sequence's watchdog sees no usable frame).
    [[nodiscard]] sequence::ImageFeedback process(const devices::ReadResult& frame,
                                                  std::optional<double> spacingMm, double analysedS,
                                                  const sequence::AnalysisCue& cue);
    /// process(), then the auto gain's request to `source` (when it takes settings and the request changed).
    [[nodiscard]] sequence::ImageFeedback process(const devices::ReadResult& frame,
                                                  devices::UltrasoundSource& source, double analysedS,
                                                  const sequence::AnalysisCue& cue);
    [[nodiscard]] const ultrasound::AutoGain& autoGain() const noexcept { return gain_; }
    [[nodiscard]] const ultrasound::FrameAnalysis* lastAnalysis() const noexcept { return last_; }
    [[nodiscard]] std::uint64_t corruptFrames() const noexcept { return corrupt_; }

private:
    ultrasound::BModeAnalyzer analyzer_;
    ultrasound::PartialCcaTracker tracker_;
    ultrasound::AutoGain gain_;
    ultrasound::TissueMotion motion_;
    std::uint32_t epoch_ = 0;
    const ultrasound::FrameAnalysis* last_ = nullptr;
    std::uint64_t corrupt_ = 0;
    std::optional<double> askedDepthMm_;  // the imaging depth the sequence last asked; none: the preset's
    std::optional<double> depthMm_;       // the one the source took; none: its preset's
    bool frequenciesAsked_ = false;       // the source's frequencies handed to the auto gain
};

}  // namespace sonopilot::runtime
