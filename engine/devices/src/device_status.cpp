#include "sonopilot/devices/device_status.hpp"

namespace sonopilot::devices {

std::string_view stateName(DeviceState state) noexcept {
    switch (state) {
        case DeviceState::Ready:
            return "ready";
        case DeviceState::Absent:
            return "absent";
        case DeviceState::Unavailable:
            return "unavailable";
        case DeviceState::NotConfigured:
            return "not-configured";
    }
    return "unknown";
}

}  // namespace sonopilot::devices
