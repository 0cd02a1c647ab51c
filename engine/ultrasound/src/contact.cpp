// Skin contact (eq. 4) and partial contact (a dark band at the left or right edge, Fig. 5a).
//
// Eq. 4 sums the inter-frame difference over the image; its threshold would grow with the pixel count, so it
// is divided by the pixel count: the mean grey-level increase per pixel. It is signed, as printed: touching
// the skin turns the air-black image into tissue, a large increase, whereas speckle moving during a scan
// averages out. Because a probe held still in contact shows no difference, the result also says whether
// tissue is visible (a fraction of the area above the noise floor found by the area detector).

#include "internal.hpp"

namespace sonopilot::ultrasound::detail {

void detectContact(const Geometry& g, const AnalysisParams& params, int noiseFloor, ContactWorkspace& ws,
                   ContactResult& contact, PartialContact& partial) {
    const cv::Mat& roi = g.roi;
    const int w = roi.cols;
    const int h = roi.rows;
    // Eq. 4's signed sum of I(t) - I(t-1) over the area is the difference of the two frames' sums, so only
    // the previous sum (and area) is kept, not the previous frame.
    const bool comparable = ws.havePrevious && ws.previousArea == cv::Rect(g.offset, roi.size());
    ws.columnMeans.assign(static_cast<std::size_t>(w), 0.0F);
    long long sum = 0;
    long long bright = 0;
    const auto floor = static_cast<unsigned char>(std::clamp(noiseFloor, 0, 254));
    for (int y = 0; y < h; ++y) {
        const unsigned char* cur = roi.ptr<unsigned char>(y);
        int rowBright = 0;
        sum += sumAndCountAbove(cur, w, floor, rowBright);
        bright += rowBright;
        if ((y & 3) == 0) {  // column means from every 4th row are enough for an edge band
            accumulate(cur, w, ws.columnMeans.data());
        }
    }
    const double pixels = static_cast<double>(w) * h;
    contact.meanDiff = comparable ? static_cast<double>(sum - ws.previousSum) / pixels : 0.0;
    contact.tissueFraction = static_cast<double>(bright) / pixels;
    contact.contactEvent = comparable && contact.meanDiff > params.contactMeanDiff;
    contact.tissueVisible = contact.tissueFraction >= params.tissueFraction;
    ws.havePrevious = true;
    ws.previousSum = sum;
    ws.previousArea = cv::Rect(g.offset, roi.size());

    partial = PartialContact{};
    if (!contact.tissueVisible || w < 8) {
        return;  // no contact at all is not a partial contact
    }
    ws.sorted.assign(ws.columnMeans.begin(), ws.columnMeans.end());
    const float med = median(ws.sorted, ws.sorted.size());
    const auto dark = static_cast<float>(params.edgeDarkFraction) * med;
    int left = 0;
    while (left < w && ws.columnMeans[static_cast<std::size_t>(left)] < dark) {
        ++left;
    }
    int right = 0;
    while (right < w && ws.columnMeans[static_cast<std::size_t>(w - 1 - right)] < dark) {
        ++right;
    }
    const int band = std::max(left, right);
    partial.bandFraction = static_cast<double>(band) / w;
    if (partial.bandFraction >= params.minEdgeBandFraction && band < w) {
        partial.partial = true;
        partial.side = left >= right ? Side::Left : Side::Right;
    }
}

}  // namespace sonopilot::ultrasound::detail
