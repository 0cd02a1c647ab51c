#pragma once
// What every RGB-D source offers the engine, real or simulated: colour, depth in millimetres, the time stamp
// and the intrinsics. A depth camera's driver, a TUM RGB-D recording and the virtual patient's scene are told
// apart only by their backend name.

#include <cstdint>
#include <string>
#include <string_view>

#include <opencv2/core/mat.hpp>

#include "sonopilot/devices/ultrasound_frame.hpp"

namespace sonopilot::devices {

/// Pinhole intrinsics of the colour image, to which the depth is registered (camera frame: x right, y down,
/// z along the optical axis; pixels).
struct CameraIntrinsics {
    int width = 640;
    int height = 480;
    double fx = 615.0;
    double fy = 615.0;
    double cx = 320.0;
    double cy = 240.0;
};

struct RgbdFrame {
    cv::Mat colour;           ///< CV_8UC3, BGR
    cv::Mat depthMm;          ///< CV_16UC1, millimetres along the optical axis; 0 = no measurement
    std::uint64_t index = 0;  ///< position in the stream
    double tS = 0.0;          ///< the source's time stamp, s
    std::string origin;       ///< where it came from
};

struct RgbdReadResult {
    ReadStatus status = ReadStatus::EndOfStream;
    RgbdFrame frame;
    std::string error;  ///< for Corrupt: which frame and why
};

class RgbdSource {
public:
    RgbdSource() = default;
    RgbdSource(const RgbdSource&) = delete;
    RgbdSource& operator=(const RgbdSource&) = delete;
    RgbdSource(RgbdSource&&) = delete;
    RgbdSource& operator=(RgbdSource&&) = delete;
    virtual ~RgbdSource() = default;

    [[nodiscard]] virtual std::string_view backend() const = 0;
    /// The next frame: Ok, Corrupt with the reason (the stream goes on), or EndOfStream.
    [[nodiscard]] virtual RgbdReadResult next() = 0;
    [[nodiscard]] virtual CameraIntrinsics intrinsics() const = 0;
};

}  // namespace sonopilot::devices
