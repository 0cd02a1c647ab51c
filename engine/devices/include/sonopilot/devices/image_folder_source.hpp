#pragma once
// A B-mode source that replays a folder of image files in name order, the way PLUS treats replay devices: a
// first-class source chosen in config, indistinguishable from a live one except by name. Frames come out as
// 8-bit grey whatever the file holds (colour captures, 16-bit exports); a corrupt file is reported and
// skipped, and the stream goes on.

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <opencv2/core/mat.hpp>

#include "sonopilot/devices/device_status.hpp"

namespace sonopilot::devices {

struct UltrasoundFrame {
    cv::Mat grey;             ///< CV_8UC1, the whole capture as the frame grabber delivers it
    std::uint64_t index = 0;  ///< position in the stream, counting from 0 and across loops
    std::string origin;       ///< where it came from (the file path)
};

enum class ReadStatus { Ok, EndOfStream, Corrupt };

struct ReadResult {
    ReadStatus status = ReadStatus::EndOfStream;
    UltrasoundFrame frame;
    std::string error;  ///< for Corrupt: which file and why
};

/// Decodes any image OpenCV reads into 8-bit grey. Returns an empty Mat for an image it cannot convert.
[[nodiscard]] cv::Mat toGrey8(const cv::Mat& image);

class ImageFolderSource {
public:
    /// Throws DeviceError when the folder is missing or holds no image files.
    ImageFolderSource(const std::filesystem::path& folder, bool loop);

    [[nodiscard]] ReadResult next();
    [[nodiscard]] std::size_t size() const noexcept { return files_.size(); }
    [[nodiscard]] const std::vector<std::filesystem::path>& files() const noexcept { return files_; }

    /// The status the self-check reports for a folder path from config.
    [[nodiscard]] static DeviceStatus probe(const std::string& folder);

private:
    std::vector<std::filesystem::path> files_;
    bool loop_;
    std::size_t cursor_ = 0;
    std::uint64_t emitted_ = 0;
};

}  // namespace sonopilot::devices
