#include "sonopilot/sequence/feedback.hpp"

namespace sonopilot::sequence {

ImageFeedback feedbackFrom(const ultrasound::FrameAnalysis& a, const ultrasound::PartialCcaResult& partial,
                           std::uint64_t frameIndex, double frameS, double analysedS,
                           std::uint32_t scanEpoch) {
    ImageFeedback f;
    f.frameIndex = frameIndex;
    f.frameS = frameS;
    f.analysedS = analysedS;
    f.scanEpoch = scanEpoch;
    f.ok = a.ok;
    if (!a.ok) {
        return f;
    }
    f.contactEvent = a.contact.contactEvent;
    f.tissueVisible = a.contact.tissueVisible;
    f.gapSide = a.partialContact.partial ? a.partialContact.side : ultrasound::Side::None;
    f.vessel = a.cca.cca;
    f.clear = a.cca.clear;
    f.partialCca = partial.partialCca;
    if (a.cca.cca) {
        const double mm = a.spacingMm;
        f.diameterMm = a.cca.diameterMm.value_or(a.cca.diameterPx * mm);
        const cv::Rect& r = a.area.rect;
        if (!a.cca.candidates.empty()) {  // the chosen band comes first
            const cv::Point2f c = a.cca.candidates.front().centre;
            f.centreOffsetMm = (static_cast<double>(c.x) - (r.x + 0.5 * r.width)) * mm;
            f.depthMm = (static_cast<double>(c.y) - r.y) * mm;
        }
        f.intimaScore = a.farWall.intimaScore;
    }
    return f;
}

}  // namespace sonopilot::sequence
