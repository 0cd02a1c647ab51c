#pragma once
// Six simulated servo axes with no bus: `devices.robot.backend = sim`. The same drive model as the CiA 402
// simulator (a first-order position loop with the drive's own speed limit, actual positions in whole encoder
// counts), behind the same RobotDrives lifecycle, without the CANopen frames and their system calls: the
// virtual patient's robot plant for headless cohort runs, where hundreds of simulated minutes run in seconds.

#include <string>

#include "sonopilot/devices/cia402_simulator.hpp"
#include "sonopilot/devices/device_status.hpp"
#include "sonopilot/devices/robot.hpp"

namespace sonopilot::devices {

class SimulatedDrives final : public RobotDrives {
public:
    /// enableS: how long the drives take from enable() to following setpoints (the state machine's walk).
    explicit SimulatedDrives(double countsPerUnit = 10000.0, DriveModel model = {}, double enableS = 0.015);

    /// Puts the encoders at these joint values (mm or rad), as if the robot stood there.
    void placeAt(const JointArray& joints);
    /// A drive fault (what an EMCY would report): every axis stops where it is until enable() again.
    void injectFault(int drive, const std::string& reason, double nowS);

    [[nodiscard]] std::string backend() const override { return "sim"; }
    void enable(double nowS) override;
    void quickStop(const std::string& reason, double nowS) override;
    [[nodiscard]] RobotFeedback read(double nowS) override;
    [[nodiscard]] WriteStatus write(const JointArray& setpoints, double nowS) override;

    [[nodiscard]] static DeviceStatus probe();

private:
    void advance(double nowS);
    void stop(RobotState state, const std::string& reason);

    double countsPerUnit_;
    DriveModel model_;
    double enableS_;
    JointArray positionCounts_{};
    JointArray targetCounts_{};
    RobotState state_ = RobotState::Disabled;
    std::string fault_;
    double enabledAtS_ = 0.0;
    double lastS_ = -1.0;
    RobotCounters counters_;
};

}  // namespace sonopilot::devices
