#pragma once
// The per-frame B-mode analysis: image area, CCA longitudinal section, LI/MA of both walls with the intima
// score, skin contact and partial contact. One analyzer per stream: it keeps the previous frame for eq. 4 and
// owns every buffer, so after the first frames of a size it allocates nothing.

#include <algorithm>
#include <memory>
#include <optional>

#include <opencv2/core/mat.hpp>

#include "sonopilot/ultrasound/params.hpp"
#include "sonopilot/ultrasound/receiver_noise.hpp"
#include "sonopilot/ultrasound/results.hpp"

namespace sonopilot::ultrasound {

namespace detail {
struct Workspace;
}

/// Which walls' LI/MA layers (and so the intima score) a frame's analysis finds: a caller that reads only the
/// far wall's score, or none in some states, leaves the rest out (both walls' layers are some two fifths of
/// the analysis' time).
enum class WallLayersWanted { None, Far, FarAndNear };

class BModeAnalyzer {
public:
    explicit BModeAnalyzer(AnalysisParams params = {});
    ~BModeAnalyzer();
    BModeAnalyzer(const BModeAnalyzer&) = delete;
    BModeAnalyzer& operator=(const BModeAnalyzer&) = delete;
    BModeAnalyzer(BModeAnalyzer&&) noexcept;
    BModeAnalyzer& operator=(BModeAnalyzer&&) noexcept;

    /// Analyse within a fixed area instead of detecting it (config `ultrasound.roi`); nullopt for auto.
    void setFixedArea(std::optional<cv::Rect> area);
    /// Follow an identified vessel: prefer the valid lumen whose centre lies nearest `depthMm` below the
    /// image area's top (within `follow_tolerance_mm`, or a fraction of its diameter); nullopt: the usual
    /// choice. Only with a known spacing.
    void setFollowDepth(std::optional<double> depthMm) noexcept { followDepthMm_ = depthMm; }
    /// Pass over a valid lumen at this depth (same tolerance) while another is valid: a vessel the caller has
    /// rejected (the IJV above the CCA). nullopt: none.
    void setAvoidDepth(std::optional<double> depthMm) noexcept { avoidDepthMm_ = depthMm; }
    /// The grey level the receiver's noise reaches at the scanner's present gain (AutoGain::noiseGrey):
    /// tissue is visible only above it, so that a lifted probe's amplified noise is not taken for skin
    /// contact.
    void setNoiseGrey(int grey) noexcept { noiseGrey_ = grey; }
    /// The receiver's noise at that gain, by depth (AutoGain::noise): what a lumen shows where the gain
    /// lifted the noise into the image, taken out of the wall-to-lumen ratio. The default: the noise is
    /// black.
    void setReceiverNoise(const ReceiverNoise& noise) noexcept { noise_ = noise; }
    /// Default: both walls. The layers left out are reported empty, with an intima score of 0.
    void setWallLayersWanted(WallLayersWanted wanted) noexcept { layersWanted_ = wanted; }
    /// Forget the previous frame (a new stream), so the next contact difference is not against a stale frame.
    void resetStream();

    /// Analyses one frame. `grey` must be CV_8UC1; anything else gives ok = false with the reason, never a
    /// throw. `spacingMm`: pixel spacing (mm per pixel, square pixels); without it the mm results are empty.
    /// The reference stays valid until the next call.
    const FrameAnalysis& analyze(const cv::Mat& grey, std::optional<double> spacingMm);

    [[nodiscard]] const AnalysisParams& params() const noexcept { return params_; }

private:
    AnalysisParams params_;
    std::optional<cv::Rect> fixedArea_;
    std::optional<double> followDepthMm_;
    std::optional<double> avoidDepthMm_;
    int noiseGrey_ = 0;
    WallLayersWanted layersWanted_ = WallLayersWanted::FarAndNear;
    ReceiverNoise noise_;
    FrameAnalysis result_;
    std::unique_ptr<detail::Workspace> ws_;
};

/// Relative diameter change from `before` to `after` (positive when the vessel got narrower), the cue that
/// tells the compressible IJV from the CCA. Nullopt unless both found a vessel.
[[nodiscard]] std::optional<double> compressibility(const CcaResult& before, const CcaResult& after);

}  // namespace sonopilot::ultrasound
