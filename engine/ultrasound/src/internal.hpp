#pragma once
// Buffers and helpers shared by the analysis stages. Every buffer is sized on the first frame of a size and
// reused.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <optional>
#include <vector>

#include <opencv2/core/mat.hpp>

#include "sonopilot/ultrasound/params.hpp"
#include "sonopilot/ultrasound/receiver_noise.hpp"
#include "sonopilot/ultrasound/results.hpp"

namespace sonopilot::ultrasound::detail {

/// Working geometry of one frame: the area view and the spacing used to turn mm parameters into pixels.
struct Geometry {
    cv::Mat roi;       ///< view into the frame (no copy)
    cv::Point offset;  ///< area's top-left in the frame
    double spacingMm = 0.1;
    bool spacingKnown = false;  ///< given by the caller; otherwise assumed, and no mm result is reported
    [[nodiscard]] int px(double mm) const {
        return std::max(1, static_cast<int>(std::lround(mm / spacingMm)));
    }
};

struct AreaWorkspace {
    std::vector<int> columnCounts;
    std::vector<std::uint16_t> columnCounts16;
    std::vector<int> rowCounts;
    std::array<int, 256> histogram{};
    int noiseFloor = 0;  ///< grey level separating background from image content, found by the area detector
};

/// A dark vertical run on a sampled column: rows [y0, y1).
struct Run {
    int y0 = 0;
    int y1 = 0;
    int label = -1;
};

inline constexpr int kMaxRunsPerColumn = 12;

struct CcaWorkspace {
    std::vector<int> columnX;       ///< x of each sampled column, in area pixels
    std::vector<float> profiles;    ///< smoothed intensity, column-major: profiles[i * height + y]
    std::vector<float> columnMean;  ///< T_f(x) of eq. 1
    std::vector<int> rowSum;        ///< scratch for the smoothing
    std::vector<int> boxStart;      ///< first pixel of each column's smoothing box
    std::vector<int> boxTaps;       ///< pixels summed per row in the box
    int boxStride = 1;              ///< distance between summed pixels
    std::vector<int> prefix;        ///< vertical prefix sums of one column
    std::vector<float> reciprocal;  ///< 1 / (window rows x taps), by window rows
    double tissueLevel = 0.0;       ///< median of the column means: the frame's typical brightness
    /// The tissue down the image: a line through the rows' medians across the columns, less the dark rows
    /// (lumens, gaps), tissueLine + tissueSlope * (y - tissueRow0). Log-compressed echoes fall linearly
    /// with depth where the TGC leaves some attenuation uncompensated.
    double tissueLine = 0.0;
    double tissueSlope = 0.0;
    double tissueRow0 = 0.0;
    [[nodiscard]] double tissueLineAt(double y) const noexcept {
        return tissueLine + tissueSlope * (y - tissueRow0);
    }
    /// The typical tissue at row y, for the walls' contrast: the line there, at most the frame's
    /// (tissueLevel), so that only where the image darkens with depth is the bar lower than the frame's.
    [[nodiscard]] double tissueAt(double y) const noexcept { return std::min(tissueLevel, tissueLineAt(y)); }
    /// The receiver's noise's mean grey on each row of the area (BModeAnalyzer::setReceiverNoise), for the
    /// noise, spacing and rows it was made for.
    std::vector<float> noiseByRow;
    ReceiverNoise noiseOfRows;
    double noiseRowsSpacingMm = 0.0;
    std::vector<Run> runs;  ///< kMaxRunsPerColumn per column
    std::vector<int> runCount;
    std::vector<int> parent;  ///< union-find over runs
    // One band (a candidate, or the growth of the chosen one): per column, the run or -1 where absent.
    struct Band {
        std::vector<int> y0;
        std::vector<int> y1;
    };
    std::vector<Band> bands;
    std::vector<int> bandOfRoot;     ///< band index of each union-find root, -1 for none yet
    std::vector<int> candidateBand;  ///< band index of each candidate
    Band grown;
    Band best;
    std::vector<float> scratch;
    std::vector<float> scratch2;
    std::vector<float> scratch3;  ///< the tissue line's sampled rows, row-major
    int height = 0;
    [[nodiscard]] const float* profile(int i) const {
        return profiles.data() + static_cast<std::size_t>(i) * height;
    }
};

struct WallWorkspace {
    std::vector<float> base;      ///< contour y per pixel column
    cv::Mat transposed;           ///< the wall band transposed (a row per pixel column); grows, never shrinks
    std::vector<int> gradient;    ///< outward gradient down one column of the band
    std::vector<int> columnSums;  ///< box sums down one column of the band
    std::array<std::vector<float>, 2>
        candidateY;  ///< per pixel column: up to two interface candidates, NaN if none
    std::array<std::vector<int>, 2> chain;
    std::vector<int> chainLength;
    std::vector<float> liY;
    std::vector<float> maY;
    std::vector<float> window;
};

struct ContactWorkspace {
    long long previousSum = 0;  ///< sum of the previous frame's area, for eq. 4
    cv::Rect previousArea;
    bool havePrevious = false;
    std::vector<float> columnMeans;
    std::vector<float> sorted;
};

/// Sum of a row of pixels, and how many of them are above `floor`. Kept apart from the callers' loops so the
/// compiler vectorises it.
inline int sumAndCountAbove(const unsigned char* __restrict row, int n, unsigned char floor, int& above) {
    unsigned sum = 0;
    unsigned count = 0;
    for (int x = 0; x < n; ++x) {
        sum += row[x];
        count += static_cast<unsigned>(row[x] > floor);
    }
    above = static_cast<int>(count);
    return static_cast<int>(sum);
}

/// Adds a row of pixels into per-column float accumulators.
inline void accumulate(const unsigned char* __restrict row, int n, float* __restrict acc) {
    for (int x = 0; x < n; ++x) {
        acc[x] += row[x];
    }
}

/// Mean of a float range.
[[nodiscard]] inline double mean(const float* begin, const float* end) {
    if (begin == end) {
        return 0.0;
    }
    double s = 0.0;
    for (const float* p = begin; p != end; ++p) {
        s += *p;
    }
    return s / static_cast<double>(end - begin);
}

/// The grey level below which a fraction q of a 256-bin histogram's `total` counts lie.
[[nodiscard]] inline int histogramPercentile(const std::array<int, 256>& histogram, int total, double q) {
    const auto target = static_cast<int>(q * total);
    int acc = 0;
    for (int v = 0; v < 256; ++v) {
        acc += histogram[static_cast<std::size_t>(v)];
        if (acc > target) {
            return v;
        }
    }
    return 255;
}

/// Median of up to scratch.size() values, reordering the scratch copy only.
[[nodiscard]] inline float median(std::vector<float>& scratch, std::size_t n) {
    if (n == 0) {
        return std::nanf("");
    }
    const auto mid = scratch.begin() + static_cast<std::ptrdiff_t>(n / 2);
    std::nth_element(scratch.begin(), mid, scratch.begin() + static_cast<std::ptrdiff_t>(n));
    return *mid;
}

// Stage entry points (one file each).
ImageArea detectImageArea(const cv::Mat& grey, const AnalysisParams& params, AreaWorkspace& ws);
/// `followDepthMm`: prefer the valid lumen centred nearest this depth below the area's top (a vessel the
/// caller has identified), where one lies close enough to it.
/// `avoidDepthMm`: pass over a valid lumen there while another one is valid (a vein already rejected).
void detectCca(const Geometry& g, const AnalysisParams& params, std::optional<double> followDepthMm,
               std::optional<double> avoidDepthMm, CcaWorkspace& ws, CcaResult& out);
/// No layers: empty lines, score 0, no IMT (keeping the lines' buffers).
void clearLayers(WallLayers& out);
void detectWall(const Geometry& g, const AnalysisParams& params, const CcaWorkspace& cca,
                const CcaResult& result, bool farWall, WallWorkspace& ws, WallLayers& out);
void detectContact(const Geometry& g, const AnalysisParams& params, int noiseFloor, ContactWorkspace& ws,
                   ContactResult& contact, PartialContact& partial);

}  // namespace sonopilot::ultrasound::detail
