#pragma once
// Replays a recording in the TUM RGB-D layout (rgb.txt and depth.txt listing time-stamped PNGs; depth as
// 16-bit PNG with `depthUnitsPerMm` units per millimetre, 5 in TUM's own recordings): the RGB-D counterpart
// of the image-folder replay. Each colour image is paired with the depth image nearest in time, within
// `maxPairGapS`. A missing or undecodable image, or a colour image with no depth near it, is reported as a
// corrupt frame and the stream goes on.

#include <filesystem>
#include <string>
#include <vector>

#include "sonopilot/devices/device_status.hpp"
#include "sonopilot/devices/rgbd_source.hpp"

namespace sonopilot::devices {

class TumRgbdSource final : public RgbdSource {
public:
    /// Throws DeviceError when the folder or its lists are missing, malformed (naming file and line) or
    /// empty.
    explicit TumRgbdSource(const std::filesystem::path& folder, CameraIntrinsics intrinsics = {},
                           double depthUnitsPerMm = 5.0, double maxPairGapS = 0.02);

    [[nodiscard]] std::string_view backend() const override { return "tum"; }
    [[nodiscard]] RgbdReadResult next() override;
    [[nodiscard]] CameraIntrinsics intrinsics() const override { return intrinsics_; }
    [[nodiscard]] std::size_t size() const noexcept { return colour_.size(); }

private:
    struct Entry {
        double tS = 0.0;
        std::filesystem::path file;
    };
    [[nodiscard]] static std::vector<Entry> readList(const std::filesystem::path& list);

    std::filesystem::path folder_;
    CameraIntrinsics intrinsics_;
    double depthUnitsPerMm_;
    double maxPairGapS_;
    std::vector<Entry> colour_;
    std::vector<Entry> depth_;
    std::size_t cursor_ = 0;
};

}  // namespace sonopilot::devices
