#include "sonopilot/devices/joystick.hpp"

#include <algorithm>
#include <cmath>

#include <SDL.h>

#include "sonopilot/core/config.hpp"
#include "sonopilot/core/errors.hpp"
#include "sonopilot/core/units.hpp"

namespace sonopilot::devices {
namespace {

double normalised(Sint16 raw) {
    return std::clamp(static_cast<double>(raw) / 32767.0, -1.0, 1.0);
}

}  // namespace

JoystickMapping joystickMappingFromConfig(const config::Config& c) {
    JoystickMapping m;
    m.deadband = c.getNumber("devices.joystick.deadband");
    m.maxSpeedMmPerS = c.getNumber("devices.joystick.max_speed_mm_s");
    m.maxAngularRadPerS = units::degToRad(c.getNumber("devices.joystick.max_angular_deg_s"));
    m.deadmanButton = static_cast<int>(c.getInt("devices.joystick.deadman_button"));
    return m;
}

double applyDeadband(double axis, double deadband) noexcept {
    if (!std::isfinite(axis)) {
        return 0.0;
    }
    const double a = std::clamp(axis, -1.0, 1.0);
    const double magnitude = std::abs(a);
    if (magnitude <= deadband) {
        return 0.0;
    }
    return std::copysign((magnitude - deadband) / (1.0 - deadband), a);
}

ProbeVelocity velocityFrom(const JoystickSample& sample, const JoystickMapping& mapping) noexcept {
    ProbeVelocity v{};
    if (!sample.connected || !sample.deadman) {
        return v;
    }
    for (std::size_t i = 0; i < v.size(); ++i) {
        const double scale = i < 3 ? mapping.maxSpeedMmPerS : mapping.maxAngularRadPerS;
        v[i] = scale * applyDeadband(sample.axes[i], mapping.deadband);
    }
    return v;
}

SdlJoystick::SdlJoystick(int index) {
    if (SDL_IsGameController(index) == SDL_TRUE) {
        controller_ = SDL_GameControllerOpen(index);
        joystick_ = controller_ != nullptr ? SDL_GameControllerGetJoystick(controller_) : nullptr;
    } else {
        joystick_ = SDL_JoystickOpen(index);
    }
    if (joystick_ == nullptr) {
        throw DeviceError("joystick " + std::to_string(index) + ": cannot open: " + SDL_GetError());
    }
    const char* name = SDL_JoystickName(joystick_);
    name_ = name != nullptr ? name : "unnamed joystick";
}

SdlJoystick::~SdlJoystick() {
    if (controller_ != nullptr) {
        SDL_GameControllerClose(controller_);
    } else if (joystick_ != nullptr) {
        SDL_JoystickClose(joystick_);
    }
}

JoystickSample SdlJoystick::read(const JoystickMapping& mapping) {
    SDL_JoystickUpdate();
    JoystickSample s;
    s.connected = SDL_JoystickGetAttached(joystick_) == SDL_TRUE;
    if (!s.connected) {
        return s;  // unplugged: no dead-man, no motion
    }
    if (controller_ != nullptr) {
        const auto axis = [&](SDL_GameControllerAxis a) {
            return normalised(SDL_GameControllerGetAxis(controller_, a));
        };
        const auto button = [&](SDL_GameControllerButton b) {
            return SDL_GameControllerGetButton(controller_, b) != 0 ? 1.0 : 0.0;
        };
        s.axes = {axis(SDL_CONTROLLER_AXIS_LEFTX),
                  -axis(SDL_CONTROLLER_AXIS_LEFTY),
                  axis(SDL_CONTROLLER_AXIS_TRIGGERRIGHT) - axis(SDL_CONTROLLER_AXIS_TRIGGERLEFT),
                  -axis(SDL_CONTROLLER_AXIS_RIGHTY),
                  axis(SDL_CONTROLLER_AXIS_RIGHTX),
                  button(SDL_CONTROLLER_BUTTON_RIGHTSHOULDER) - button(SDL_CONTROLLER_BUTTON_LEFTSHOULDER)};
        s.deadman = button(SDL_CONTROLLER_BUTTON_A) > 0.0;
        return s;
    }
    const int axes = SDL_JoystickNumAxes(joystick_);
    for (int i = 0; i < 6 && i < axes; ++i) {
        const double value = normalised(SDL_JoystickGetAxis(joystick_, i));
        s.axes[static_cast<std::size_t>(i)] = (i == 1 || i == 3) ? -value : value;  // stick up is +
    }
    s.deadman = SDL_JoystickGetButton(joystick_, mapping.deadmanButton) != 0;
    return s;
}

}  // namespace sonopilot::devices
