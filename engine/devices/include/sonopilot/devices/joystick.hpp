#pragma once
// The operator's joystick for manual override: an SDL2 game controller (or a plain joystick), read into a
// sample, and mapped to a probe velocity in six degrees of freedom.
//
// Mapping (probe frame: x along the array, y elevation, z along the beam into the tissue):
//   game controller          plain joystick   probe velocity
//   left stick x             axis 0           +x translation
//   left stick y (up = +)    axis 1 (up = +)  +y translation
//   right minus left trigger axis 2           +z translation (into the skin)
//   right stick y (up = +)   axis 3 (up = +)  rotation about x
//   right stick x            axis 4           rotation about y
//   right minus left bumper  axis 5           rotation about z
// Each axis has a deadband: inside it the axis is zero, beyond it the rest of the travel is rescaled to 0..1,
// so motion starts smoothly at the deadband's edge. Full travel is devices.joystick.max_speed_mm_s
// (translation) and max_angular_deg_s (rotation). Nothing moves unless the dead-man button (A on a game
// controller, button devices.joystick.deadman_button on a plain joystick) is held.

#include <array>
#include <string>

#include "sonopilot/core/units.hpp"

namespace sonopilot::config {
class Config;
}

// SDL's handle types (SDL_GameController, SDL_Joystick), so that this header needs no SDL.
struct _SDL_GameController;  // NOLINT(bugprone-reserved-identifier): SDL's own name
struct _SDL_Joystick;        // NOLINT(bugprone-reserved-identifier)

namespace sonopilot::devices {

struct JoystickMapping {
    double deadband = 0.1;  ///< fraction of full travel
    double maxSpeedMmPerS = 10.0;
    double maxAngularRadPerS = units::degToRad(10.0);
    int deadmanButton = 0;  ///< on a plain joystick; a game controller uses A
};
[[nodiscard]] JoystickMapping joystickMappingFromConfig(const config::Config& config);

struct JoystickSample {
    bool connected = false;
    bool deadman = false;
    std::array<double, 6> axes{};  ///< in the mapping's order, each -1..1
};

/// [vx, vy, vz] mm/s then [wx, wy, wz] rad/s, in the probe frame. Zero without the dead-man button.
using ProbeVelocity = std::array<double, 6>;

[[nodiscard]] double applyDeadband(double axis, double deadband) noexcept;
[[nodiscard]] ProbeVelocity velocityFrom(const JoystickSample& sample,
                                         const JoystickMapping& mapping) noexcept;

/// One opened SDL joystick. Needs an SdlJoystickSystem alive; read it from the thread that owns SDL.
class SdlJoystick {
public:
    /// Throws DeviceError naming the index and SDL's message when it cannot be opened.
    explicit SdlJoystick(int index);
    ~SdlJoystick();
    SdlJoystick(const SdlJoystick&) = delete;
    SdlJoystick& operator=(const SdlJoystick&) = delete;
    SdlJoystick(SdlJoystick&&) = delete;
    SdlJoystick& operator=(SdlJoystick&&) = delete;

    [[nodiscard]] JoystickSample read(const JoystickMapping& mapping);
    [[nodiscard]] const std::string& name() const noexcept { return name_; }
    [[nodiscard]] bool isGameController() const noexcept { return controller_ != nullptr; }

private:
    _SDL_GameController* controller_ = nullptr;  // closed in the destructor
    _SDL_Joystick* joystick_ = nullptr;          // owned by controller_ when there is one
    std::string name_;
};

}  // namespace sonopilot::devices
