#include "sonopilot/devices/simulated_can_bus.hpp"

#include <cmath>

#include "sonopilot/core/config.hpp"
#include "sonopilot/core/errors.hpp"
#include "sonopilot/devices/simulated_drives.hpp"
#include "sonopilot/devices/socketcan.hpp"

namespace sonopilot::devices {

SimulatedCanBus SimulatedCanBus::make(const CanOpenSettings& settings, DriveModel model) {
    SimulatedCanBus bus;
    auto [masterEnd, drivesEnd] = InProcessCanEnd::link("sim-can", "sim-drives");
    bus.drivesEnd = drivesEnd->duplicate();
    bus.drives = std::make_unique<Cia402Simulator>(std::move(drivesEnd), settings.firstNode, model);
    Cia402Simulator* drives = bus.drives.get();  // owned by the bus with the master: it outlives the master
    masterEnd->setRestarter([drives] {
        drives->restoreBus();
        return true;
    });
    bus.master = std::make_unique<CanOpenMaster>(std::move(masterEnd), settings);
    return bus;
}

RobotFeedback SimulatedCanBus::cycle(double nowS, const JointArray& setpoints) {
    const RobotFeedback fb = master->read(nowS);
    (void)master->write(fb.state == RobotState::Enabled ? setpoints : fb.joints, nowS);
    drives->pump(nowS);
    return fb;
}

DeviceStatus SimulatedCanBus::probe(const CanOpenSettings& settings) {
    DeviceStatus status{.role = "robot", .backend = "canopen-sim"};
    try {
        SimulatedCanBus bus = make(settings);
        double t = 0.0;
        bus.drives->pump(t);
        bus.master->enable(t);
        RobotFeedback fb;
        while (t < 2.0 && fb.state != RobotState::Enabled && fb.state != RobotState::Fault) {
            t += settings.cycleS;
            fb = bus.cycle(t, fb.joints);
        }
        status.state = fb.state == RobotState::Enabled ? DeviceState::Ready : DeviceState::Unavailable;
        status.detail = fb.state == RobotState::Enabled
                            ? "6 simulated CiA 402 drives in operation enabled after " +
                                  std::to_string(std::lround(t * 1000.0)) + " ms of bus time"
                            : "simulated drives did not enable: " + fb.fault;
    } catch (const DeviceError& e) {
        status.state = DeviceState::Unavailable;
        status.detail = e.what();
    }
    return status;
}

std::unique_ptr<RobotDrives> makeRobotDrives(const config::Config& config) {
    const CanOpenSettings settings = canOpenSettingsFromConfig(config);
    const std::string backend = config.getString("devices.robot.backend");
    if (backend == "socketcan") {
        return std::make_unique<CanOpenMaster>(std::make_unique<SocketCanTransport>(SocketCanTransport::open(
                                                   config.getString("devices.robot.can_interface"))),
                                               settings);
    }
    if (backend == "sim") {
        return std::make_unique<SimulatedDrives>(settings.countsPerUnit);
    }
    return std::make_unique<SimulatedCanRobot>(settings);
}

}  // namespace sonopilot::devices
