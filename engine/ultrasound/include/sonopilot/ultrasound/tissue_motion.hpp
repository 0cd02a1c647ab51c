#pragma once
// The tissue's motion in the image plane from one frame to the next, by phase correlation of the two frames'
// speckle and structure (ours; the seed paper has none). With the probe still along the array, a shift along
// it is the patient's: a swallow slides the neck along itself, which over an artery at an angle to the neck
// also carries its axis across the image plane, where the chord and the score hardly change.

#include <optional>

#include <opencv2/core/mat.hpp>

namespace sonopilot::ultrasound {

struct TissueShift {
    double alongPx = 0.0;   ///< of the newest frame's content against the previous one, along image x
    double depthPx = 0.0;   ///< and down (image y), in frame pixels
    double response = 0.0;  ///< the correlation peak's share of the energy (0-1): how alike the frames are
    std::optional<double> alongMm;  ///< with a known spacing
    std::optional<double> depthMm;
};

class TissueMotion {
public:
    /// `minResponse`: a peak below this share is no match (noise, or the content replaced), and no shift.
    explicit TissueMotion(double minResponse = 0.05);
    /// Forgets the previous frame: the next update measures nothing (a corrupt frame, a new stream).
    void reset() noexcept;
    /// The shift of `grey`'s content within `area` (CV_8UC1, frame pixels) against the previous frame's.
    /// Matched over the part of the area both frames show. None for the first frame, after a reset, or where
    /// the frames do not match.
    [[nodiscard]] std::optional<TissueShift> update(const cv::Mat& grey, const cv::Rect& area,
                                                    std::optional<double> spacingMm);

private:
    double minResponse_;
    cv::Mat previous_;      // the previous frame, CV_8UC1
    cv::Rect previousRoi_;  // and the rows and columns of it matched
    cv::Mat smallBefore_;   // both frames' matched part at the working scale, CV_8UC1
    cv::Mat smallAfter_;
    cv::Mat before_;  // and as the transform takes them, CV_32F (each buffer keeps its type and size)
    cv::Mat after_;
    cv::Mat window_;  // Hanning window of the working images' size
};

}  // namespace sonopilot::ultrasound
