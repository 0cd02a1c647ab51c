#pragma once
// SDL2 joystick and game-controller access. The manual-override mapping to probe velocity builds on this.

#include <string>
#include <vector>

#include "sonopilot/devices/device_status.hpp"

namespace sonopilot::devices {

/// Holds SDL's joystick and game-controller subsystems for its lifetime (SDL counts nested inits).
class SdlJoystickSystem {
public:
    SdlJoystickSystem();  ///< throws DeviceError with SDL's message when the subsystem cannot start
    ~SdlJoystickSystem();
    SdlJoystickSystem(const SdlJoystickSystem&) = delete;
    SdlJoystickSystem& operator=(const SdlJoystickSystem&) = delete;
    SdlJoystickSystem(SdlJoystickSystem&&) = delete;
    SdlJoystickSystem& operator=(SdlJoystickSystem&&) = delete;

    /// Names of the connected joysticks, in SDL's enumeration order.
    [[nodiscard]] std::vector<std::string> joystickNames() const;
};

/// The status the self-check reports for joystick `index`.
[[nodiscard]] DeviceStatus probeSdlJoystick(int index);

}  // namespace sonopilot::devices
