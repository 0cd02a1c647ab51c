#pragma once
// A small CANopen master for the robot's six CiA 402 drives, cycle-driven and non-blocking: the control loop
// calls read() and write() once per cycle, and nothing in here waits.
//
// enable() configures each drive by SDO (RPDO/TPDO mapping, synchronous transmission, cyclic synchronous
// position mode, cycle period, heartbeat producer, and the drive's consumer of the master's heartbeat),
// starts them with NMT, and walks the CiA 402 state machine to operation enabled through the RPDO's
// controlword. Then each write() sends six RPDOs (controlword, target position) and one SYNC; each drive
// answers the SYNC with its TPDO (statusword, actual position).
//
// Watchdogs: the heartbeat consumer of every drive is armed when enable() is called, not at a drive's first
// heartbeat, so a drive that never speaks blocks enabling within the consumer time. A lost heartbeat, an
// EMCY, a drive leaving operation enabled or rebooting makes a quick stop of all six axes at once: the
// quick-stop controlword goes to each drive by SDO, and no SYNC or RPDO is sent after it. Bus-off stops all
// sending; the controller is restarted after devices.robot.bus_off_restart_ms (0: only by restartBus()), and
// the robot then stays disabled until enable().

#include <array>
#include <deque>
#include <functional>
#include <memory>
#include <optional>
#include <span>

#include "sonopilot/devices/can_transport.hpp"
#include "sonopilot/devices/canopen.hpp"
#include "sonopilot/devices/robot.hpp"

namespace sonopilot::config {
class Config;
}

namespace sonopilot::devices {

struct CanOpenSettings {
    std::uint8_t firstNode = 1;  ///< drives are firstNode .. firstNode + 5
    std::uint8_t masterNode = 0x7F;
    double cycleS = 0.005;
    double countsPerUnit = 10000.0;       ///< encoder counts per mm (UPS) or rad (RUS)
    std::uint16_t driveHeartbeatMs = 20;  ///< the drives' heartbeat period
    double heartbeatTimeoutS = 0.1;       ///< the master's consumer time for each drive
    std::uint16_t masterHeartbeatMs = 20;
    std::uint16_t driveConsumerMs = 100;  ///< each drive's consumer time for the master
    double sdoTimeoutS = 0.05;
    double enableTimeoutS = 1.0;
    double busOffRestartS = 0.0;  ///< 0: restart only through restartBus()
};

[[nodiscard]] CanOpenSettings canOpenSettingsFromConfig(const config::Config& config);

class CanOpenMaster final : public RobotDrives {
public:
    static constexpr int kDrives = 6;

    explicit CanOpenMaster(std::unique_ptr<CanTransport> bus, CanOpenSettings settings = {});

    [[nodiscard]] std::string backend() const override { return "canopen:" + bus_->name(); }
    void enable(double nowS) override;
    void quickStop(const std::string& reason, double nowS) override;
    [[nodiscard]] RobotFeedback read(double nowS) override;
    [[nodiscard]] WriteStatus write(const JointArray& setpoints, double nowS) override;

    /// The operator's restart of a bus-off controller. The robot stays disabled until enable().
    bool restartBus(double nowS);

    // Expedited SDO for any object, outside the configuration.
    struct SdoResult {
        enum class Status { Pending, Done, Aborted, TimedOut } status = Status::Pending;
        std::uint32_t value = 0;
        std::uint32_t abortCode = 0;
    };
    using SdoTicket = std::uint64_t;
    [[nodiscard]] SdoTicket submitSdo(int drive, const canopen::SdoRequest& request, double nowS);
    [[nodiscard]] SdoResult sdoResult(SdoTicket ticket) const;

    [[nodiscard]] RobotState state() const noexcept { return state_; }
    [[nodiscard]] const std::string& fault() const noexcept { return fault_; }
    /// When the last quick stop or fault stop was sent (s, the caller's clock); negative: never.
    [[nodiscard]] double stoppedAtS() const noexcept { return stoppedAtS_; }
    [[nodiscard]] double lastHeartbeatS(int drive) const {
        return axes_.at(static_cast<std::size_t>(drive)).heartbeatS;
    }
    [[nodiscard]] const RobotCounters& counters() const noexcept { return counters_; }

private:
    struct PendingSdo {
        SdoTicket ticket = 0;
        canopen::SdoRequest request;
        bool sent = false;
        double deadlineS = 0.0;
        bool configuration = false;
    };
    struct Axis {
        std::uint8_t node = 0;
        std::deque<PendingSdo> sdo;
        double heartbeatS = -1.0;  ///< last heartbeat; the arming time until the first
        bool heartbeatSeen = false;
        canopen::NmtState nmt = canopen::NmtState::BootUp;
        std::optional<std::uint16_t> statusword;
        std::int32_t positionCounts = 0;
        bool positionSeen = false;
        bool resetEdge = false;  ///< toggles the fault-reset bit while enabling a faulted drive
    };

    void handle(const can_frame& f, double nowS);
    void serviceSdo(double nowS);
    void superviseHeartbeats(double nowS);
    void advanceStartUp(double nowS);
    void stopAll(RobotState state, const std::string& reason, double nowS);
    void queueConfiguration(Axis& axis);
    bool send(const can_frame& f);
    bool send(std::span<const can_frame> frames);  ///< in one batch; false unless all left
    [[nodiscard]] bool running() const noexcept {
        return state_ == RobotState::Enabling || state_ == RobotState::Enabled;
    }

    std::unique_ptr<CanTransport> bus_;  ///< never null
    CanOpenSettings settings_;
    std::array<Axis, kDrives> axes_{};
    RobotState state_ = RobotState::Disabled;
    enum class Phase { Configuring, Starting, Walking } phase_ = Phase::Configuring;
    std::string fault_;
    double enabledAtS_ = 0.0;
    double stoppedAtS_ = -1.0;
    double busOffAtS_ = 0.0;
    double lastMasterHeartbeatS_ = -1e9;
    SdoTicket nextTicket_ = 1;
    std::deque<std::pair<SdoTicket, SdoResult>> results_;  ///< finished user SDOs, the newest 64
    RobotCounters counters_;
};

}  // namespace sonopilot::devices
