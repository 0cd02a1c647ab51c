#include "sonopilot/devices/tum_rgbd_source.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

#include <opencv2/imgcodecs.hpp>

#include "sonopilot/core/errors.hpp"

namespace sonopilot::devices {

TumRgbdSource::TumRgbdSource(const std::filesystem::path& folder, CameraIntrinsics intrinsics,
                             double depthUnitsPerMm, double maxPairGapS)
    : folder_(folder),
      intrinsics_(intrinsics),
      depthUnitsPerMm_(depthUnitsPerMm),
      maxPairGapS_(maxPairGapS),
      colour_(readList(folder / "rgb.txt")),
      depth_(readList(folder / "depth.txt")) {
    if (colour_.empty() || depth_.empty()) {
        throw DeviceError("TUM RGB-D recording " + folder.string() + " lists no " +
                          (colour_.empty() ? "colour" : "depth") + " images");
    }
    if (depthUnitsPerMm_ <= 0.0) {
        throw UsageError("TUM RGB-D depth scale must be positive");
    }
    std::sort(depth_.begin(), depth_.end(), [](const Entry& a, const Entry& b) { return a.tS < b.tS; });
}

std::vector<TumRgbdSource::Entry> TumRgbdSource::readList(const std::filesystem::path& list) {
    std::ifstream in(list);
    if (!in) {
        throw DeviceError("cannot open " + list.string());
    }
    std::vector<Entry> entries;
    std::string line;
    int number = 0;
    while (std::getline(in, line)) {
        ++number;
        if (line.empty() || line[0] == '#') {
            continue;
        }
        std::istringstream fields(line);
        Entry e;
        std::string file;
        if (!(fields >> e.tS >> file) || !std::isfinite(e.tS)) {
            throw DeviceError(list.string() + ":" + std::to_string(number) +
                              ": expected 'timestamp filename', got '" + line + "'");
        }
        e.file = list.parent_path() / file;
        entries.push_back(std::move(e));
    }
    return entries;
}

RgbdReadResult TumRgbdSource::next() {
    RgbdReadResult r;
    if (cursor_ >= colour_.size()) {
        return r;
    }
    const Entry& c = colour_[cursor_];
    r.frame.index = cursor_++;
    r.frame.tS = c.tS;
    r.frame.origin = c.file.string();
    // The depth image nearest in time.
    const auto after = std::lower_bound(depth_.begin(), depth_.end(), c.tS,
                                        [](const Entry& e, double t) { return e.tS < t; });
    const Entry* nearest = nullptr;
    if (after != depth_.end()) {
        nearest = &*after;
    }
    if (after != depth_.begin() && (nearest == nullptr || c.tS - (after - 1)->tS < nearest->tS - c.tS)) {
        nearest = &*(after - 1);
    }
    if (nearest == nullptr || std::abs(nearest->tS - c.tS) > maxPairGapS_) {
        r.status = ReadStatus::Corrupt;
        r.error = r.frame.origin + ": no depth image within " +
                  std::to_string(std::lround(maxPairGapS_ * 1000.0)) + " ms";
        return r;
    }
    const cv::Mat colour = cv::imread(c.file.string(), cv::IMREAD_COLOR);
    const cv::Mat depth = cv::imread(nearest->file.string(), cv::IMREAD_ANYDEPTH);
    if (colour.empty() || depth.empty()) {
        r.status = ReadStatus::Corrupt;
        r.error = (colour.empty() ? c.file : nearest->file).string() + ": missing or not an image";
        return r;
    }
    if (depth.type() != CV_16UC1 || depth.size() != colour.size()) {
        r.status = ReadStatus::Corrupt;
        r.error =
            nearest->file.string() + ": depth must be a 16-bit single-channel image the size of the colour";
        return r;
    }
    r.frame.colour = colour;
    depth.convertTo(r.frame.depthMm, CV_16UC1, 1.0 / depthUnitsPerMm_);
    r.status = ReadStatus::Ok;
    return r;
}

}  // namespace sonopilot::devices
