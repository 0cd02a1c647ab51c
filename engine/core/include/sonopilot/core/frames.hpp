#pragma once
// The named coordinate frames. Every pose in the engine says which frame it is in and which it maps to;
// docs/architecture.md gives each frame's origin and axes.

#include <optional>
#include <string_view>

namespace sonopilot {

enum class Frame {
    RobotBase,  ///< fixed to the robot's base plate; commands are probe poses in this frame
    Platform,   ///< the moving platform of the parallel mechanism
    Probe,      ///< the probe tip: x along the array, y elevation, z along the beam into tissue
    Image,      ///< B-mode pixels: x right (lateral), y down (depth), origin at the image area's top left
    Camera,     ///< the RGB-D camera: x right, y down, z forward (optical axis)
    Patient,    ///< the neck: x lateral, y along the neck towards the head, z anterior
};

[[nodiscard]] std::string_view frameName(Frame frame) noexcept;
[[nodiscard]] std::optional<Frame> frameFromName(std::string_view name) noexcept;

}  // namespace sonopilot
