#pragma once

#include <opencv2/core/mat.hpp>

#include "sonopilot/ultrasound/results.hpp"

namespace sonopilot::ultrasound {

/// A colour picture of one analysis for people to look at: the image area (yellow), the lumen contours
/// (green), far-wall LI (red) and MA (blue), near-wall LI (magenta) and MA (cyan), and the figures as text.
[[nodiscard]] cv::Mat renderOverlay(const cv::Mat& grey, const FrameAnalysis& analysis);

}  // namespace sonopilot::ultrasound
