#include "sonopilot/ultrasound/tissue_motion.hpp"

#include <algorithm>
#include <cmath>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

namespace sonopilot::ultrasound {
namespace {
// Half resolution: the speckle (some 0.4 mm across at a 13 MHz preset, 5 frame pixels at 40 mm deep) still
// resolved, a quarter of the transform's cost. At a quarter a synthetic field's shift was placed 0.8 pixels
// off, and two unrelated fields could pass for a match.
constexpr double kScale = 0.5;
// The rows under the face are left out: the probe's own reverberation there stays with the probe and would
// pull the match to no shift.
constexpr double kSkipTopFraction = 0.05;
constexpr int kMinSidePx = 16;  // of the working image: smaller is no texture to match

// The largest even n' <= n the DFT takes fast (a product of 2, 3 and 5); even, as an odd size puts the
// correlation's centre half a pixel off.
int fastDftSize(int n) {
    n -= n % 2;
    while (n > 2 && cv::getOptimalDFTSize(n) != n) {
        n -= 2;
    }
    return n;
}
}  // namespace

TissueMotion::TissueMotion(double minResponse) : minResponse_(minResponse) {}

void TissueMotion::reset() noexcept {
    previous_.release();
}

std::optional<TissueShift> TissueMotion::update(const cv::Mat& grey, const cv::Rect& area,
                                                std::optional<double> spacingMm) {
    if (grey.type() != CV_8UC1) {
        reset();
        return std::nullopt;
    }
    const cv::Rect inside = area & cv::Rect(0, 0, grey.cols, grey.rows);
    const int skip = static_cast<int>(std::lround(kSkipTopFraction * inside.height));
    const cv::Rect roi(inside.x, inside.y + skip, inside.width, std::max(0, inside.height - skip));
    // The image area's detected bottom moves from frame to frame (where the deep tissue fades into the
    // noise): the frames are matched over the part both show.
    const cv::Rect common = roi & previousRoi_;
    std::optional<TissueShift> out;
    if (!previous_.empty() && previous_.size() == grey.size() && common.width * kScale >= kMinSidePx &&
        common.height * kScale >= kMinSidePx) {
        cv::resize(previous_(common), smallBefore_, cv::Size(), kScale, kScale, cv::INTER_AREA);
        cv::resize(grey(common), smallAfter_, cv::Size(), kScale, kScale, cv::INTER_AREA);
        // A size the DFT takes fast within the working image: one with a large prime factor cost twice as
        // much.
        const cv::Rect fast(0, 0, fastDftSize(smallBefore_.cols), fastDftSize(smallBefore_.rows));
        smallBefore_(fast).convertTo(before_, CV_32F);
        smallAfter_(fast).convertTo(after_, CV_32F);
        if (window_.size() != before_.size()) {
            cv::createHanningWindow(window_, before_.size(), CV_32F);
        }
        double response = 0.0;
        const cv::Point2d shift = cv::phaseCorrelate(before_, after_, window_, &response);
        if (std::isfinite(shift.x) && std::isfinite(shift.y) && response >= minResponse_) {
            TissueShift t{.alongPx = shift.x / kScale, .depthPx = shift.y / kScale, .response = response};
            if (spacingMm && *spacingMm > 0.0) {
                t.alongMm = t.alongPx * *spacingMm;
                t.depthMm = t.depthPx * *spacingMm;
            }
            out = t;
        }
    }
    grey.copyTo(previous_);
    previousRoi_ = roi;
    return out;
}

}  // namespace sonopilot::ultrasound
