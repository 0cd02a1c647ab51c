#pragma once
// The whole CANopen path with simulated drives: a CanOpenMaster and a Cia402Simulator joined by an
// in-process link (in_process_can.hpp) that carries real struct can_frame bytes, one frame a message, as a
// SocketCAN socket does. This is `devices.robot.backend = canopen-sim`: the engine drives the master exactly
// as it would drive real drives; only the kernel's socket is left out (SocketCanTransport has its own tests,
// over a socketpair).

#include <memory>

#include "sonopilot/devices/canopen_master.hpp"
#include "sonopilot/devices/cia402_simulator.hpp"
#include "sonopilot/devices/device_status.hpp"
#include "sonopilot/devices/in_process_can.hpp"

namespace sonopilot::devices {

struct SimulatedCanBus {
    std::unique_ptr<Cia402Simulator> drives;
    std::unique_ptr<CanOpenMaster> master;
    std::unique_ptr<InProcessCanEnd>
        drivesEnd;  ///< a second end on the drives' side, for raw bytes at the master

    [[nodiscard]] static SimulatedCanBus make(const CanOpenSettings& settings = {}, DriveModel model = {});

    /// One control cycle at nowS: the master reads, writes `setpoints` (or holds the actual positions while
    /// not enabled), and the drives answer.
    RobotFeedback cycle(double nowS, const JointArray& setpoints);

    /// The self-check's status: enables the six simulated drives on a virtual clock and reports how long it
    /// took.
    [[nodiscard]] static DeviceStatus probe(const CanOpenSettings& settings = {});
};

/// The simulated bus as one robot device: the master's read and write, with the drives answering right after
/// each write. This is what the engine holds for `devices.robot.backend = canopen-sim`.
class SimulatedCanRobot final : public RobotDrives {
public:
    explicit SimulatedCanRobot(const CanOpenSettings& settings = {}, DriveModel model = {})
        : bus_(SimulatedCanBus::make(settings, model)), countsPerUnit_(settings.countsPerUnit) {}

    /// Puts the simulated drives' encoders at these joint values (mm or rad), as if the robot stood there.
    void placeAt(const JointArray& joints) {
        for (std::size_t d = 0; d < joints.size(); ++d) {
            bus_.drives->setPositionCounts(static_cast<int>(d), joints[d] * countsPerUnit_);
        }
    }

    [[nodiscard]] std::string backend() const override { return "canopen-sim"; }
    void enable(double nowS) override {
        bus_.drives->pump(nowS);
        bus_.master->enable(nowS);
    }
    void quickStop(const std::string& reason, double nowS) override {
        bus_.master->quickStop(reason, nowS);
        bus_.drives->pump(nowS);
    }
    [[nodiscard]] RobotFeedback read(double nowS) override { return bus_.master->read(nowS); }
    [[nodiscard]] WriteStatus write(const JointArray& setpoints, double nowS) override {
        const WriteStatus status = bus_.master->write(setpoints, nowS);
        bus_.drives->pump(nowS);
        return status;
    }
    [[nodiscard]] SimulatedCanBus& bus() noexcept { return bus_; }

private:
    SimulatedCanBus bus_;
    double countsPerUnit_;
};

/// The robot the configuration chooses (`devices.robot.backend`): the simulated CANopen path, or CANopen
/// drives on the SocketCAN interface `devices.robot.can_interface`. Throws DeviceError naming the interface
/// and the OS error when that interface cannot be opened.
[[nodiscard]] std::unique_ptr<RobotDrives> makeRobotDrives(const config::Config& config);

}  // namespace sonopilot::devices
