#include "sonopilot/devices/sdl_joystick.hpp"

#include <SDL.h>

#include "sonopilot/core/errors.hpp"

namespace sonopilot::devices {

namespace {
constexpr Uint32 kSubsystems = SDL_INIT_JOYSTICK | SDL_INIT_GAMECONTROLLER;
}

SdlJoystickSystem::SdlJoystickSystem() {
    // Joystick input must keep flowing while the console window is not focused or does not exist.
    SDL_SetHint(SDL_HINT_JOYSTICK_ALLOW_BACKGROUND_EVENTS, "1");
    if (SDL_InitSubSystem(kSubsystems) != 0) {
        throw DeviceError(std::string("SDL joystick subsystem: ") + SDL_GetError());
    }
}

SdlJoystickSystem::~SdlJoystickSystem() {
    SDL_QuitSubSystem(kSubsystems);
}

std::vector<std::string> SdlJoystickSystem::joystickNames() const {
    std::vector<std::string> names;
    const int count = SDL_NumJoysticks();
    for (int i = 0; i < count; ++i) {
        const char* name = SDL_JoystickNameForIndex(i);
        names.emplace_back(name != nullptr ? name : "unnamed joystick");
    }
    return names;
}

DeviceStatus probeSdlJoystick(int index) {
    DeviceStatus status{.role = "joystick", .backend = "sdl"};
    try {
        const SdlJoystickSystem sdl;
        const auto names = sdl.joystickNames();
        if (index < static_cast<int>(names.size())) {
            status.state = DeviceState::Ready;
            status.detail =
                "joystick " + std::to_string(index) + ": " + names[static_cast<std::size_t>(index)];
        } else {
            status.state = DeviceState::Absent;
            status.detail = "joystick " + std::to_string(index) + " not connected (" +
                            std::to_string(names.size()) + " found)";
        }
    } catch (const DeviceError& e) {
        status.state = DeviceState::Unavailable;
        status.detail = e.what();
    }
    return status;
}

}  // namespace sonopilot::devices
