#pragma once

#include <vector>

#include "sonopilot/core/config.hpp"
#include "sonopilot/devices/device_status.hpp"

namespace sonopilot::devices {

/// Asks every device backend for its status, with the settings from `config`, and marks the backends that the
/// configuration selects for each role. Never throws for a missing device: that is a status, not an error.
[[nodiscard]] std::vector<DeviceStatus> selfCheck(const config::Config& config);

}  // namespace sonopilot::devices
