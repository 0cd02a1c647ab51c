#pragma once
// What every device backend reports about itself, in the spirit of ros2_control's hardware states: the
// console's device panel and `sonopilot selfcheck` show these, and a lab engineer reads them when wiring
// hardware.

#include <string>
#include <string_view>

namespace sonopilot::devices {

enum class DeviceState {
    Ready,          ///< opened and answering
    Absent,         ///< the backend works but no such device is connected (no joystick plugged in)
    Unavailable,    ///< the backend cannot reach its device (missing interface, unsupported protocol family)
    NotConfigured,  ///< configuration does not name the device yet (an empty folder path)
};

struct DeviceStatus {
    std::string role;       ///< "ultrasound", "robot", "joystick"
    std::string backend;    ///< the name used in config: "folder", "socketcan", "sdl"
    bool selected = false;  ///< chosen by the configuration for this role
    DeviceState state = DeviceState::Unavailable;
    std::string detail;  ///< what was found, or why not, naming the device and the OS error
};

[[nodiscard]] std::string_view stateName(DeviceState state) noexcept;

}  // namespace sonopilot::devices
