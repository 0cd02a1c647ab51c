#pragma once
// The whole CANopen path with simulated drives: a CanOpenMaster and a Cia402Simulator joined by a
// socketpair(AF_UNIX, SOCK_SEQPACKET) that carries real struct can_frame bytes, as a SocketCAN socket does.
// This is `devices.robot.backend = canopen-sim`: the engine drives the master exactly as it would drive real
// drives.

#include <memory>

#include "sonopilot/devices/canopen_master.hpp"
#include "sonopilot/devices/cia402_simulator.hpp"
#include "sonopilot/devices/device_status.hpp"

namespace sonopilot::devices {

struct SimulatedCanBus {
    std::unique_ptr<Cia402Simulator> drives;
    std::unique_ptr<CanOpenMaster> master;
    UniqueFd drivesEnd;  ///< a second descriptor on the drives' end, for writing raw bytes at the master

    /// Throws DeviceError when the socket pair cannot be made.
    [[nodiscard]] static SimulatedCanBus make(const CanOpenSettings& settings = {}, DriveModel model = {});

    /// One control cycle at nowS: the master reads, writes `setpoints` (or holds the actual positions while
    /// not enabled), and the drives answer.
    RobotFeedback cycle(double nowS, const JointArray& setpoints);

    /// The self-check's status: enables the six simulated drives on a virtual clock and reports how long it
    /// took.
    [[nodiscard]] static DeviceStatus probe();
};

}  // namespace sonopilot::devices
