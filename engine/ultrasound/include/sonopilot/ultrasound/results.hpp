#pragma once
// Plain result structs of the B-mode analysis. Coordinates are full-frame pixels (image frame: x right, y
// down). The analyzer owns one of each and refills it every frame, so vectors keep their capacity: after the
// first frames of a size, analysis allocates nothing.

#include <optional>
#include <vector>

#include <opencv2/core/types.hpp>

namespace sonopilot::ultrasound {

using Polyline = std::vector<cv::Point2f>;

enum class AreaSource { Auto, Fixed, WholeFrame };

struct ImageArea {
    cv::Rect rect;  ///< in frame pixels
    AreaSource source = AreaSource::WholeFrame;
    bool found = false;  ///< auto detection found a plausible area (else the whole frame)
};

/// One dark band that could be a vessel lumen.
struct LumenCandidate {
    int columns = 0;                 ///< sampled columns where the band was found
    int penalty = 0;                 ///< eq. 2 over the whole width
    double diameterPx = 0.0;         ///< mean near-to-far distance
    double diameterVariation = 0.0;  ///< interquartile spread of the diameter along the band, over its median
    cv::Point2f centre;              ///< mean of the band's centre line, in frame pixels
    double lumenMean = 0.0;          ///< grey level inside
    /// min(beyond far wall, beyond near wall) / lumen, means over 1 mm bands (to another lumen's edge)
    double wallRatio = 0.0;
    /// The same walls' levels, each over the typical tissue at its depth
    double wallContrast = 0.0;
    bool longitudinal = false;       ///< passes the coverage, diameter and parallelism checks
    const char* rejected = nullptr;  ///< why it is not a CCA section, or nullptr
};

struct CcaResult {
    bool cca = false;    ///< a longitudinal CCA section was found
    bool clear = false;  ///< and it is clear: penalty below 20% of the width
    int penalty = 0;
    int columns = 0;       ///< sampled columns across the chosen band
    int totalColumns = 0;  ///< sampled columns across the image area
    double diameterPx = 0.0;
    std::optional<double> diameterMm;
    int growthStep = 0;                      ///< the chosen step of the threshold growth (0..steps-1)
    Polyline nearWall;                       ///< lumen's upper contour, one point per sampled column
    Polyline farWall;                        ///< lumen's lower contour
    std::vector<LumenCandidate> candidates;  ///< every band considered, the chosen one first
    /// With a followed depth (BModeAnalyzer::setFollowDepth): the candidate nearest it within the follow
    /// tolerance, valid or not (a followed artery can fail the wall check, a collapsed vein leaves none).
    std::optional<std::size_t> followed;
    const char* reason = nullptr;  ///< why cca is false
};

struct WallLayers {
    Polyline li;          ///< lumen-intima interface, one point per sampled column where found
    Polyline ma;          ///< media-adventitia interface
    int intimaScore = 0;  ///< continuous candidate pixels (paper's score)
    /// Those of the pixel columns where both candidates count: the double line alone. The paper's score also
    /// counts the adventitia's single line, which an off-axis plane still shows.
    int doubleLineScore = 0;
    std::optional<double> imtPx;
    std::optional<double> imtMm;
};

struct ContactResult {
    double meanDiff = 0.0;  ///< eq. 4 divided by the pixel count: mean grey-level increase since last frame
    double tissueFraction = 0.0;  ///< of the area above the noise floor
    bool contactEvent = false;    ///< meanDiff passed the threshold in this frame
    bool tissueVisible = false;   ///< the probe sees tissue (in contact, whether or not it just touched)
};

enum class Side { None, Left, Right };

struct PartialContact {
    bool partial = false;
    Side side = Side::None;
    double bandFraction = 0.0;  ///< width of the dark edge band over the area's width
};

struct FrameAnalysis {
    bool ok = false;
    const char* error = nullptr;  ///< for !ok: why the frame could not be analysed
    ImageArea area;
    CcaResult cca;
    WallLayers farWall;
    WallLayers nearWall;
    ContactResult contact;
    PartialContact partialContact;
    double spacingMm = 0.0;  ///< the working spacing (given, or assumed from the depth)
    bool spacingKnown = false;
};

}  // namespace sonopilot::ultrasound
