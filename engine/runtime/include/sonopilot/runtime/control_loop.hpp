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
#include "sonopilot/devices/robot.hpp"
#include "sonopilot/motion/safety_limiter.hpp"

namespace sonopilot::config {
class Config;
}

namespace sonopilot::runtime {

struct ControlSettings {
    double periodS = 0.005;
    int maxConsecutiveMisses = 4;
    bool realtimePriority = true;  ///< try SCHED_FIFO and mlockall
};
[[nodiscard]] ControlSettings controlSettingsFromConfig(const config::Config& config);

struct MotionTarget {
    Eigen::Isometry3d probe = Eigen::Isometry3d::Identity();  ///< T_base_probe
    double stampS = 0.0;
};

/// Wake-up lateness, in a fixed histogram (10 us bins up to 20 ms), so that recording allocates nothing.
class JitterStats {
public:
    void add(double latenessS) noexcept;
    [[nodiscard]] double quantileUs(double q) const noexcept;
    [[nodiscard]] double maxUs() const noexcept { return maxUs_; }
    [[nodiscard]] std::uint64_t count() const noexcept { return count_; }

private:
    static constexpr int kBins = 2000;
    static constexpr double kBinUs = 10.0;
    std::array<std::uint32_t, kBins + 1> bins_{};
    std::uint64_t count_ = 0;
    double maxUs_ = 0.0;
};

struct ControlStats {
    std::uint64_t cycles = 0;
    std::uint64_t missed = 0;  ///< deadlines passed without a cycle
    int consecutiveMissed = 0;
    std::uint64_t limiterRejections = 0;
    std::uint32_t lastRejection = 0;  ///< motion::Reason bits of the newest rejection
    devices::RobotState robot = devices::RobotState::Disabled;
    bool stoppedByOverrun = false;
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

    devices::RobotDrives& robot_;
    motion::SafetyLimiter& limiter_;
    Clock& clock_;
    ControlSettings settings_;
    LatestValue<MotionTarget> targets_;
    std::optional<MotionTarget> target_;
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
