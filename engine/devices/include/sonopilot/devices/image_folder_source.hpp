#pragma once
// A B-mode source that replays a folder of image files in name order, the way PLUS treats replay devices: a
// first-class source chosen in config, indistinguishable from a live one except by name. Frames come out as
// 8-bit grey whatever the file holds (colour captures, 16-bit exports); a corrupt file is reported and
// skipped, and the stream goes on.

#include <filesystem>
#include <string>
#include <vector>

#include "sonopilot/devices/device_status.hpp"
#include "sonopilot/devices/ultrasound_source.hpp"

namespace sonopilot::devices {

/// Decodes any image OpenCV reads into 8-bit grey. Returns an empty Mat for an image it cannot convert.
[[nodiscard]] cv::Mat toGrey8(const cv::Mat& image);

class ImageFolderSource final : public UltrasoundSource {
public:
    /// Throws DeviceError when the folder is missing or holds no image files. `fps` stamps the frames' times.
    ImageFolderSource(const std::filesystem::path& folder, bool loop, double fps = 20.0);

    [[nodiscard]] std::string_view backend() const override { return "folder"; }
    [[nodiscard]] ReadResult next() override;
    [[nodiscard]] std::optional<double> spacingMm() const override { return std::nullopt; }
    [[nodiscard]] std::size_t size() const noexcept { return files_.size(); }
    [[nodiscard]] const std::vector<std::filesystem::path>& files() const noexcept { return files_; }

    /// The status the self-check reports for a folder path from config.
    [[nodiscard]] static DeviceStatus probe(const std::string& folder);

private:
    std::vector<std::filesystem::path> files_;
    bool loop_;
    double fps_;
    std::size_t cursor_ = 0;
    std::uint64_t emitted_ = 0;
};

}  // namespace sonopilot::devices
