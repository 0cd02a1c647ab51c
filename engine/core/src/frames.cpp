#include "sonopilot/core/frames.hpp"

#include <array>
#include <utility>

namespace sonopilot {
namespace {
constexpr std::array<std::pair<Frame, std::string_view>, 6> kFrameNames{{
    {Frame::RobotBase, "robot_base"},
    {Frame::Platform, "platform"},
    {Frame::Probe, "probe"},
    {Frame::Image, "image"},
    {Frame::Camera, "camera"},
    {Frame::Patient, "patient"},
}};
}  // namespace

std::string_view frameName(Frame frame) noexcept {
    for (const auto& [f, name] : kFrameNames) {
        if (f == frame) {
            return name;
        }
    }
    return "unknown";
}

std::optional<Frame> frameFromName(std::string_view name) noexcept {
    for (const auto& [f, n] : kFrameNames) {
        if (n == name) {
            return f;
        }
    }
    return std::nullopt;
}

}  // namespace sonopilot
