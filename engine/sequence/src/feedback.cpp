#include "sonopilot/sequence/feedback.hpp"

#include <algorithm>
#include <array>
#include <cmath>

#include <Eigen/Dense>

namespace sonopilot::sequence {
namespace {

constexpr std::size_t kMinColumns = 8;
constexpr double kOutlier = 0.2;  // columns whose diameter is this far from the median are left out
constexpr std::size_t kMaxColumns = 256;

// Least squares d^2 = a + b x + c x^2 over the contour's columns (x about the image centre, in mm); c. A
// column where the contour leaked (into a gap at the image's edge, through a faint wall) is left out by its
// diameter.
std::optional<double> curvatureOf(const ultrasound::Polyline& nearWall, const ultrasound::Polyline& farWall,
                                  double centreX, double mm) {
    const std::size_t n = std::min({nearWall.size(), farWall.size(), kMaxColumns});
    if (n < kMinColumns) {
        return std::nullopt;
    }
    std::array<double, kMaxColumns> d{};
    for (std::size_t i = 0; i < n; ++i) {
        d[i] = static_cast<double>(farWall[i].y - nearWall[i].y) * mm;
    }
    std::array<double, kMaxColumns> sorted = d;
    std::nth_element(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(n / 2),
                     sorted.begin() + static_cast<std::ptrdiff_t>(n));
    const double median = sorted[n / 2];
    Eigen::Matrix3d ata = Eigen::Matrix3d::Zero();
    Eigen::Vector3d atb = Eigen::Vector3d::Zero();
    std::size_t used = 0;
    for (std::size_t i = 0; i < n; ++i) {
        if (std::abs(d[i] - median) > kOutlier * median) {
            continue;
        }
        const double x = (static_cast<double>(farWall[i].x) - centreX) * mm;
        const Eigen::Vector3d row(1.0, x, x * x);
        ata += row * row.transpose();
        atb += row * (d[i] * d[i]);
        ++used;
    }
    if (used < kMinColumns) {
        return std::nullopt;
    }
    const Eigen::Vector3d coef = ata.ldlt().solve(atb);
    return coef.allFinite() ? std::optional<double>(coef[2]) : std::nullopt;
}

}  // namespace

ImageFeedback feedbackFrom(const ultrasound::FrameAnalysis& a, const ultrasound::PartialCcaResult& partial,
                           std::uint64_t frameIndex, double frameS, double analysedS,
                           const AnalysisCue& cue) {
    ImageFeedback f;
    f.frameIndex = frameIndex;
    f.frameS = frameS;
    f.analysedS = analysedS;
    f.scanEpoch = cue.scanEpoch;
    f.ok = a.ok;
    if (!a.ok) {
        return f;
    }
    f.contactEvent = a.contact.contactEvent;
    f.tissueVisible = a.contact.tissueVisible;
    f.gapSide = a.partialContact.partial ? a.partialContact.side : ultrasound::Side::None;
    f.vessel = a.cca.cca;
    f.clear = a.cca.clear;
    f.noVesselReason = a.cca.cca ? nullptr : a.cca.reason;
    f.partialCca = partial.partialCca;
    if (a.cca.followed) {  // the analysis was given the cue's followed depth
        const auto& c = a.cca.candidates[*a.cca.followed];
        f.followedDiameterMm = c.diameterPx * a.spacingMm;
        f.followedDepthMm = (static_cast<double>(c.centre.y) - a.area.rect.y) * a.spacingMm;
        f.followedIsVessel = a.cca.cca && *a.cca.followed == 0;  // the chosen band comes first
    }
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
        f.doubleLineScore = a.farWall.doubleLineScore;
        f.chordCurvature = curvatureOf(a.cca.nearWall, a.cca.farWall, r.x + 0.5 * r.width, mm);
    }
    return f;
}

}  // namespace sonopilot::sequence
