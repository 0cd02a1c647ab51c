#include "sonopilot/devices/self_check.hpp"

#include "sonopilot/devices/image_folder_source.hpp"
#include "sonopilot/devices/sdl_joystick.hpp"
#include "sonopilot/devices/simulated_can_bus.hpp"
#include "sonopilot/devices/simulated_drives.hpp"
#include "sonopilot/devices/socketcan.hpp"

namespace sonopilot::devices {

std::vector<DeviceStatus> selfCheck(const config::Config& config) {
    std::vector<DeviceStatus> statuses;
    const auto mark = [&](DeviceStatus status, const char* backendKey) {
        status.selected = config.getString(backendKey) == status.backend;
        statuses.push_back(std::move(status));
    };
    mark(ImageFolderSource::probe(config.getString("devices.ultrasound.folder")),
         "devices.ultrasound.source");
    mark(SimulatedCanBus::probe(canOpenSettingsFromConfig(config)), "devices.robot.backend");
    mark(SocketCanTransport::probe(config.getString("devices.robot.can_interface")), "devices.robot.backend");
    mark(SimulatedDrives::probe(), "devices.robot.backend");
    mark(probeSdlJoystick(static_cast<int>(config.getInt("devices.joystick.index"))),
         "devices.joystick.backend");
    return statuses;
}

}  // namespace sonopilot::devices
