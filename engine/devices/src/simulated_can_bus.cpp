#include "sonopilot/devices/simulated_can_bus.hpp"

#include <cerrno>
#include <cmath>
#include <cstring>

#include <sys/socket.h>
#include <unistd.h>

#include "sonopilot/core/config.hpp"
#include "sonopilot/core/errors.hpp"
#include "sonopilot/devices/simulated_drives.hpp"

namespace sonopilot::devices {

SimulatedCanBus SimulatedCanBus::make(const CanOpenSettings& settings, DriveModel model) {
    int fds[2];
    if (::socketpair(AF_UNIX, SOCK_SEQPACKET | SOCK_CLOEXEC, 0, fds) != 0) {
        throw DeviceError(std::string("canopen-sim: cannot create the socket pair: ") + std::strerror(errno));
    }
    SimulatedCanBus bus;
    bus.drivesEnd = UniqueFd(::dup(fds[1]));
    bus.drives = std::make_unique<Cia402Simulator>(SocketCanTransport(UniqueFd(fds[1]), "sim-drives"),
                                                   settings.firstNode, model);
    Cia402Simulator* drives = bus.drives.get();
    bus.master = std::make_unique<CanOpenMaster>(SocketCanTransport(UniqueFd(fds[0]), "sim-can",
                                                                    [drives] {
                                                                        drives->restoreBus();
                                                                        return true;
                                                                    }),
                                                 settings);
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
        return std::make_unique<CanOpenMaster>(
            SocketCanTransport::open(config.getString("devices.robot.can_interface")), settings);
    }
    if (backend == "sim") {
        return std::make_unique<SimulatedDrives>(settings.countsPerUnit);
    }
    return std::make_unique<SimulatedCanRobot>(settings);
}

}  // namespace sonopilot::devices
