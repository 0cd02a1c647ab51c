#pragma once
// The robot's drives as the control loop sees them, whatever carries them: CANopen over SocketCAN, the same
// over a descriptor to the drive simulator, or the virtual patient's plant. Joint values are in the
// mechanism's unit (mm for 6-UPS legs, rad for 6-RUS cranks). Lifecycle in the spirit of ros2_control:
// disabled, enabling, enabled, stopped, fault; read and write return status values and never throw.

#include <array>
#include <cstdint>
#include <optional>
#include <string>

namespace sonopilot::devices {

using JointArray = std::array<double, 6>;

enum class RobotState {
    Disabled,      ///< powered down or never enabled; enable() starts the drives
    Enabling,      ///< configuring and walking the drives to operation enabled
    Enabled,       ///< setpoints are followed
    QuickStopped,  ///< stopped by quickStop(); enable() again to resume
    Fault,         ///< a drive, heartbeat or bus fault; see RobotFeedback::fault
    BusOff,        ///< the CAN controller is bus-off; nothing is sent until it is restarted
};
[[nodiscard]] const char* robotStateName(RobotState state) noexcept;

struct RobotCounters {
    std::uint64_t framesIn = 0;
    std::uint64_t framesOut = 0;
    std::uint64_t malformed = 0;  ///< wrong length for its COB-ID, or not a CAN frame at all
    std::uint64_t unknownId = 0;  ///< a COB-ID no configured node uses
    std::uint64_t errorFrames = 0;
    std::uint64_t rxOverflows = 0;  ///< receive queue overflows reported by the controller or the kernel
    std::uint64_t emcy = 0;
};

struct RobotFeedback {
    RobotState state = RobotState::Disabled;
    JointArray joints{};       ///< actual positions
    bool jointsValid = false;  ///< every axis has reported since enabling
    std::string fault;         ///< what stopped it, for Fault, BusOff and QuickStopped
    /// The probe's contact force (N) from a load cell in the probe holder, where the robot has one; the
    /// safety limiter's force limit acts on it.
    std::optional<double> contactForceN;
    RobotCounters counters;
};

enum class WriteStatus { Sent, NotEnabled, BusError };

class RobotDrives {
public:
    virtual ~RobotDrives() = default;
    RobotDrives() = default;
    RobotDrives(const RobotDrives&) = delete;
    RobotDrives& operator=(const RobotDrives&) = delete;
    RobotDrives(RobotDrives&&) = delete;
    RobotDrives& operator=(RobotDrives&&) = delete;

    [[nodiscard]] virtual std::string backend() const = 0;
    /// Starts (or, after a stop or fault, restarts) the drives: the operator's enable.
    virtual void enable(double nowS) = 0;
    /// Stops every axis at once through the drives' quick stop; nothing cyclic is sent afterwards.
    virtual void quickStop(const std::string& reason, double nowS) = 0;
    /// Services the bus at nowS (receive, heartbeats, watchdogs, start-up) and returns the state.
    [[nodiscard]] virtual RobotFeedback read(double nowS) = 0;
    /// Sends this cycle's setpoints (and the SYNC that applies them). Only while enabled or enabling.
    [[nodiscard]] virtual WriteStatus write(const JointArray& setpoints, double nowS) = 0;
};

}  // namespace sonopilot::devices
