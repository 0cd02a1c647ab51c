#pragma once
// The B-mode renderer's point-spread function (sonopilot/sim/bmode.hpp): a separable Gaussian blur of the
// complex scatterer field, along each beam line (the axial pulse) and across them (the lateral beam), with
// the borders reflected (OpenCV's BORDER_REFLECT_101).
//
// The beam lines may lie several image pixels apart, as a scanner's do (it forms fewer lines than the display
// has columns, and interpolates between them). Line m then lies at pixel column m * pixelsPerLine, and the
// lateral pass evaluates the beam at every pixel between them: the field on the lines spread over the pixel
// grid with zeros between, times pixelsPerLine, then blurred with the lateral kernel, which the pass computes
// as one shorter kernel per pixel phase (the zeros' taps left out).
//
// The renderer writes the field a beam line at a time and reads the blurred image a row at a time. The axial
// pass runs on each beam while it is in the cache and lays it into the image's rows, which have room for
// their reflected borders; the lateral pass runs on each row in place as it is read, into a buffer that stays
// in the cache. So the field crosses memory twice, once
// each way: through OpenCV (filter, then transpose) it crossed five times, and that was over a third of the
// renderer's time.

#include <cstddef>
#include <vector>

namespace sonopilot::sim::detail {

class PointSpread {
public:
    /// Sets the two kernels (odd lengths, centred, in pixels) and the image's size: `pixels` columns of
    /// `samples` complex values, with a beam line every `pixelsPerLine` columns from the first (lines()).
    /// UsageError where a kernel is even, or its half reaches past the image's side (the lateral one's, in
    /// lines), or pixelsPerLine is below 1.
    void configure(std::vector<float> axial, std::vector<float> lateral, int pixels, int samples,
                   int pixelsPerLine = 1);
    /// The beam lines: one at each pixel column m * pixelsPerLine.
    [[nodiscard]] int lines() const { return lines_; }

    /// Where the renderer writes a beam's field: `samples` complex values, interleaved.
    [[nodiscard]] float* beamField() { return padded_.data() + 2 * axialHalf(); }
    /// Runs the axial pass on what beamField() holds, as beam line `beam` (UsageError outside lines()).
    void takeBeam(int beam);
    /// Beam line `beam` has no echo at all (air under the element): zeros, without a pass.
    void clearBeam(int beam);

    /// Image row `row` (a sample index along the beams) blurred, from the beams taken: `pixels` complex
    /// values, interleaved (valid until the next call; UsageError outside the field).
    [[nodiscard]] const float* row(int row);

private:
    /// One pixel phase's share of the lateral kernel: pixel m * pixelsPerLine + phase is the sum of
    /// taps[i] times line m + first + i.
    struct Phase {
        int first = 0;
        std::vector<float> taps;
    };

    [[nodiscard]] int axialHalf() const { return static_cast<int>(axial_.size() / 2); }
    /// Floats from one image row to the next: its lines and the lateral pass's reflected borders.
    [[nodiscard]] std::size_t rowStride() const {
        return 2 * static_cast<std::size_t>(lines_ + 2 * lateralBorder_);
    }
    void checkBeam(int beam) const;
    void layIntoRows(int beam);  // line_ as beam line `beam` of image_

    std::vector<float> axial_;
    std::vector<Phase> phases_;  // pixelsPerLine of them
    int lateralBorder_ = 0;      // lines reflected on either side of a row: the phases' widest reach
    int pixels_ = 0;
    int lines_ = 0;
    int samples_ = 0;
    std::vector<float> padded_;  // one beam's field with its reflected borders
    std::vector<float> line_;    // that beam after the axial pass
    std::vector<float> image_;  // every beam after the axial pass, row by row, each with room for its borders
    std::vector<float> phaseOut_;  // one pixel phase of that row after the lateral pass (pixelsPerLine > 1)
    std::vector<float> out_;       // that row after the lateral pass, every pixel
};

}  // namespace sonopilot::sim::detail
