#pragma once
// The 200 Hz control loop: per cycle it reads the drives, takes the newest target (from the sequence or the
// joystick, through latest-value slots), passes it through the safety limiter, and writes the setpoints.
//
// It runs on its own std::jthread, sleeping on absolute deadlines (Clock::sleepUntil; clock_nanosleep on the
// steady clock), with SCHED_FIFO and locked memory where the process may have them (logged once where not).
// It never waits on a mutex the GUI or the analysis holds. It measures the lateness of every wake-up; more
// than `maxConsecutiveMisses` missed deadlines in a row make a quick stop. runCycle() is one cycle, so a test
// or the headless runtime can drive the loop on a virtual clock with identical logic.

#include <array>
#include <atomic>
#include <cstdint>
#include <stop_token>
#include <thread>

#include <Eigen/Geometry>

#include "sonopilot/core/clock.hpp"
#include "sonopilot/core/latest.hpp"
#include "sonopilot/devices/joystick.hpp"
#include "sonopilot/devices/robot.hpp"
#include "sonopilot/motion/safety_limiter.hpp"
#include "sonopilot/runtime/duration_histogram.hpp"

namespace sonopilot::config {
class Config;
}

namespace sonopilot::runtime {

struct ControlSettings {
    double periodS = 0.005;
    int maxConsecutiveMisses = 4;
    bool realtimePriority = true;  ///< try SCHED_FIFO and mlockall
    double jogTimeoutS = 0.1;      ///< a joystick command older than this counts as the dead-man released
};
[[nodiscard]] ControlSettings controlSettingsFromConfig(const config::Config& config);

struct MotionTarget {
    Eigen::Isometry3d probe = Eigen::Isometry3d::Identity();  ///< T_base_probe
    double stampS = 0.0;
};

/// The operator's joystick: a probe-frame velocity while the dead-man button is held.
struct JogCommand {
    devices::ProbeVelocity velocity{};
    bool deadman = false;
    double stampS = 0.0;
};

/// What a pilot sees each cycle, on the control thread.
struct CycleView {
    double tS = 0.0;
    const devices::RobotFeedback& robot;
    const motion::SafetyLimiter& limiter;  ///< its setpoint is where the robot is being held
    bool manual = false;                   ///< the joystick had the robot last cycle
    std::uint64_t limiterRejections = 0;
};

struct PilotCommand {
    std::optional<Eigen::Isometry3d> target;  ///< T_base_probe for this cycle
    std::optional<motion::SkinContact>
        skinContact;  ///< a new contact plane for the limiter's indentation limit
    bool quickStop = false;
    const char* quickStopReason = "";
};

/// The autonomous part that runs inside the control cycle (the probe sequence): asked once per cycle, after
/// the drives were read and before the limiter. It must not block or allocate.
class Pilot {
public:
    Pilot() = default;
    Pilot(const Pilot&) = delete;
    Pilot& operator=(const Pilot&) = delete;
    Pilot(Pilot&&) = delete;
    Pilot& operator=(Pilot&&) = delete;
    virtual ~Pilot() = default;
    [[nodiscard]] virtual PilotCommand cycle(const CycleView& view) = 0;
};

struct ControlStats {
    std::uint64_t cycles = 0;
    std::uint64_t missed = 0;  ///< deadlines passed without a cycle
    int consecutiveMissed = 0;
    std::uint64_t limiterRejections = 0;
    std::uint32_t lastRejection = 0;  ///< motion::Reason bits of the newest rejection
    devices::RobotState robot = devices::RobotState::Disabled;
    bool stoppedByOverrun = false;
    bool manual = false;  ///< the joystick has the robot
};

class ControlLoop {
public:
    ControlLoop(devices::RobotDrives& robot, motion::SafetyLimiter& limiter, Clock& clock,
                ControlSettings settings);
    ~ControlLoop();
    ControlLoop(const ControlLoop&) = delete;
    ControlLoop& operator=(const ControlLoop&) = delete;
    ControlLoop(ControlLoop&&) = delete;
    ControlLoop& operator=(ControlLoop&&) = delete;

    /// Any thread: the newest target. Applied from the next cycle on.
    void setTarget(const MotionTarget& target) { targets_.publish(target); }
    /// The joystick's thread: the newest jog. While its dead-man is held and it is fresh, the joystick takes
    /// over at once; when released (or stale) the setpoint stops in that cycle and the sequence's target is
    /// dropped.
    void setJog(const JogCommand& jog) { jogs_.publish(jog); }
    /// Before start(): the pilot asked every cycle (it outlives the loop). Its target wins over setTarget's.
    void setPilot(Pilot* pilot) noexcept { pilot_ = pilot; }

    /// One cycle, woken at clock time `wokeS` for the deadline `deadlineS`. Returns the next deadline.
    double runCycle(double deadlineS, double wokeS);
    /// Starts the thread; cycles until stop() or destruction.
    void start();
    void stop();

    [[nodiscard]] ControlStats stats() const;
    [[nodiscard]] const JitterStats& jitter() const noexcept {
        return jitter_;
    }  ///< after stop(), or same thread
    [[nodiscard]] const motion::LimiterOutput& lastOutput() const noexcept { return last_; }

private:
    void run(const std::stop_token& stop);
    void moveEnabled(const devices::RobotFeedback& fb, double nowS);
    [[nodiscard]] Eigen::Isometry3d jogTarget(const JogCommand& jog);

    devices::RobotDrives& robot_;
    motion::SafetyLimiter& limiter_;
    Clock& clock_;
    ControlSettings settings_;
    LatestValue<MotionTarget> targets_;
    std::optional<MotionTarget> target_;
    LatestValue<JogCommand> jogs_;
    std::optional<JogCommand> jog_;
    std::optional<Eigen::Isometry3d> jogPose_;  ///< the integrated jog target, while manual
    Pilot* pilot_ = nullptr;                    // not owned
    motion::LimiterOutput last_;
    JitterStats jitter_;
    ControlStats stats_;
    std::atomic<std::uint64_t> publishedCycles_{0};
    std::atomic<std::uint64_t> publishedMissed_{0};
    std::atomic<std::uint64_t> publishedRejections_{0};
    std::atomic<int> publishedRobot_{0};
    std::jthread thread_;
};

}  // namespace sonopilot::runtime
