#pragma once
// The B-mode renderer's point-spread function (sonopilot/sim/bmode.hpp): a separable Gaussian blur of the
// complex scatterer field, along each beam line (the axial pulse) and across them (the lateral beam), with
// the borders reflected (OpenCV's BORDER_REFLECT_101).
//
// The renderer writes the field a beam line at a time and reads the blurred image a row at a time. The axial
// pass runs on each beam while it is in the cache and lays it into the image's rows, which have room for
// their reflected borders; the lateral pass runs on each row in place as it is read, into a buffer that stays
// in the cache. So the field crosses memory twice, once
// each way: through OpenCV (filter, then transpose) it crossed five times, and that was over a third of the
// renderer's time.

#include <vector>

namespace sonopilot::sim::detail {

class PointSpread {
public:
    /// Sets the two kernels (odd lengths, centred; their halves shorter than the image's sides) and the
    /// field's size: `beams` lines of `samples` complex values. UsageError otherwise.
    void configure(std::vector<float> axial, std::vector<float> lateral, int beams, int samples);

    /// Where the renderer writes a beam's field: `samples` complex values, interleaved.
    [[nodiscard]] float* beamField() { return padded_.data() + 2 * axialHalf(); }
    /// Runs the axial pass on what beamField() holds, as beam line `beam` (UsageError outside the field).
    void takeBeam(int beam);
    /// Beam line `beam` has no echo at all (air under the element): zeros, without a pass.
    void clearBeam(int beam);

    /// Image row `row` (a sample index along the beams) blurred, from the beams taken: `beams` complex
    /// values, interleaved (valid until the next call; UsageError outside the field).
    [[nodiscard]] const float* row(int row);

private:
    [[nodiscard]] int axialHalf() const { return static_cast<int>(axial_.size() / 2); }
    [[nodiscard]] int lateralHalf() const { return static_cast<int>(lateral_.size() / 2); }
    /// Floats from one image row to the next: its beams and the lateral pass's reflected borders.
    [[nodiscard]] std::size_t rowStride() const {
        return 2 * static_cast<std::size_t>(beams_ + 2 * lateralHalf());
    }
    void checkBeam(int beam) const;
    void layIntoRows(int beam);  // line_ as beam line `beam` of image_

    std::vector<float> axial_;
    std::vector<float> lateral_;
    int beams_ = 0;
    int samples_ = 0;
    std::vector<float> padded_;  // one beam's field with its reflected borders
    std::vector<float> line_;    // that beam after the axial pass
    std::vector<float> image_;  // every beam after the axial pass, row by row, each with room for its borders
    std::vector<float> out_;    // that row after the lateral pass
};

}  // namespace sonopilot::sim::detail
