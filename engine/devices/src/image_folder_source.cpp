#include "sonopilot/devices/image_folder_source.hpp"

#include <algorithm>
#include <array>
#include <cctype>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "sonopilot/core/errors.hpp"

namespace sonopilot::devices {
namespace {

bool isImageFile(const std::filesystem::path& path) {
    static constexpr std::array<std::string_view, 7> kExtensions{".png", ".jpg",  ".jpeg", ".bmp",
                                                                 ".tif", ".tiff", ".pgm"};
    std::string ext = path.extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
    return std::find(kExtensions.begin(), kExtensions.end(), ext) != kExtensions.end();
}

std::vector<std::filesystem::path> listImages(const std::filesystem::path& folder) {
    std::error_code ec;
    if (!std::filesystem::is_directory(folder, ec)) {
        throw DeviceError("ultrasound folder " + folder.string() + ": not a readable directory");
    }
    std::vector<std::filesystem::path> files;
    for (const auto& entry : std::filesystem::directory_iterator(folder, ec)) {
        if (entry.is_regular_file() && isImageFile(entry.path())) {
            files.push_back(entry.path());
        }
    }
    if (ec) {
        throw DeviceError("ultrasound folder " + folder.string() + ": " + ec.message());
    }
    if (files.empty()) {
        throw DeviceError("ultrasound folder " + folder.string() +
                          ": no image files (png, jpg, bmp, tif, pgm)");
    }
    std::sort(files.begin(), files.end());
    return files;
}

}  // namespace

cv::Mat toGrey8(const cv::Mat& image) {
    if (image.empty() || image.dims != 2) {
        return {};
    }
    cv::Mat depth8;
    switch (image.depth()) {
        case CV_8U:
            depth8 = image;
            break;
        case CV_16U:
            image.convertTo(depth8, CV_8U, 1.0 / 257.0);
            break;
        default:
            return {};
    }
    cv::Mat grey;
    switch (depth8.channels()) {
        case 1:
            grey = depth8;
            break;
        case 3:
            cv::cvtColor(depth8, grey, cv::COLOR_BGR2GRAY);
            break;
        case 4:
            cv::cvtColor(depth8, grey, cv::COLOR_BGRA2GRAY);
            break;
        default:
            return {};
    }
    return grey;
}

ImageFolderSource::ImageFolderSource(const std::filesystem::path& folder, bool loop, double fps)
    : files_(listImages(folder)), loop_(loop), fps_(fps > 0.0 ? fps : 20.0) {}

ReadResult ImageFolderSource::next() {
    if (cursor_ >= files_.size()) {
        if (!loop_) {
            return {};
        }
        cursor_ = 0;
    }
    const auto& path = files_[cursor_++];
    ReadResult result;
    result.frame.origin = path.string();
    result.frame.index = emitted_++;
    result.frame.tS = static_cast<double>(result.frame.index) / fps_;
    const cv::Mat decoded = cv::imread(path.string(), cv::IMREAD_UNCHANGED);
    if (decoded.empty()) {
        result.status = ReadStatus::Corrupt;
        result.error = path.string() + ": not a decodable image";
        return result;
    }
    result.frame.grey = toGrey8(decoded);
    if (result.frame.grey.empty()) {
        result.status = ReadStatus::Corrupt;
        result.error = path.string() + ": unsupported pixel format (depth " +
                       std::to_string(decoded.depth()) + ", " + std::to_string(decoded.channels()) +
                       " channels)";
        return result;
    }
    result.status = ReadStatus::Ok;
    return result;
}

DeviceStatus ImageFolderSource::probe(const std::string& folder) {
    DeviceStatus status{.role = "ultrasound", .backend = "folder"};
    if (folder.empty()) {
        status.state = DeviceState::NotConfigured;
        status.detail = "devices.ultrasound.folder is empty";
        return status;
    }
    try {
        const ImageFolderSource source(folder, false);
        status.state = DeviceState::Ready;
        status.detail = folder + ": " + std::to_string(source.size()) + " frames";
    } catch (const DeviceError& e) {
        status.state = DeviceState::Unavailable;
        status.detail = e.what();
    }
    return status;
}

}  // namespace sonopilot::devices
