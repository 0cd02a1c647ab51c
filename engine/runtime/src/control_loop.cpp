#include "sonopilot/runtime/control_loop.hpp"

#include <algorithm>
#include <cmath>

#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>

#include "sonopilot/core/config.hpp"
#include "sonopilot/core/log.hpp"
#include "sonopilot/runtime/joints.hpp"

namespace sonopilot::runtime {
namespace {

constexpr log::Category kLog{"control"};

// SCHED_FIFO and locked memory where permitted; otherwise one line in the log, and the loop carries on.
void raisePriority() {
    sched_param param{};
    param.sched_priority = 80;
    const int fifo = ::pthread_setschedparam(::pthread_self(), SCHED_FIFO, &param);
#if defined(__SANITIZE_ADDRESS__)
    // AddressSanitizer maps terabytes of shadow memory: locking future mappings would try to pin it all.
    const int locked = -1;
#else
    const int locked = ::mlockall(MCL_CURRENT | MCL_FUTURE);
#endif
    if (fifo != 0 || locked != 0) {
        kLog.log(
            log::Level::Info,
            "real-time priority not permitted here (SCHED_FIFO %s, mlockall %s); running at normal priority",
            fifo == 0 ? "ok" : "refused", locked == 0 ? "ok" : "refused");
    } else {
        kLog.log(log::Level::Info, "control thread at SCHED_FIFO priority %d with locked memory",
                 param.sched_priority);
    }
}

}  // namespace

ControlSettings controlSettingsFromConfig(const config::Config& c) {
    ControlSettings s;
    s.periodS = 1.0 / c.getNumber("control.rate_hz");
    s.maxConsecutiveMisses = static_cast<int>(c.getInt("control.max_missed_cycles"));
    s.realtimePriority = c.getBool("control.realtime_priority");
    return s;
}

ControlLoop::ControlLoop(devices::RobotDrives& robot, motion::SafetyLimiter& limiter, Clock& clock,
                         ControlSettings settings)
    : robot_(robot), limiter_(limiter), clock_(clock), settings_(settings) {}

ControlLoop::~ControlLoop() {
    stop();
}

double ControlLoop::runCycle(double deadlineS, double wokeS) {
    const double lateness = wokeS - deadlineS;
    jitter_.add(lateness);
    ++stats_.cycles;
    // A wake-up a whole period late means the deadline passed without a cycle.
    if (lateness >= settings_.periodS) {
        const auto passed = static_cast<int>(std::floor(lateness / settings_.periodS));
        stats_.missed += static_cast<std::uint64_t>(passed);
        stats_.consecutiveMissed += passed;
    } else {
        stats_.consecutiveMissed = 0;
    }
    const devices::RobotFeedback fb = robot_.read(wokeS);
    stats_.robot = fb.state;
    if (pilot_ != nullptr) {
        const PilotCommand command = pilot_->cycle({.tS = wokeS,
                                                    .robot = fb,
                                                    .limiter = limiter_,
                                                    .manual = stats_.manual,
                                                    .limiterRejections = stats_.limiterRejections});
        if (command.skinContact) {
            limiter_.setSkinContact(command.skinContact);
        }
        if (command.target) {
            target_ = MotionTarget{.probe = *command.target, .stampS = wokeS};
        }
        if (command.quickStop && fb.state == devices::RobotState::Enabled) {
            robot_.quickStop(command.quickStopReason, wokeS);
            stats_.robot = devices::RobotState::QuickStopped;
        }
    }
    if (stats_.consecutiveMissed > settings_.maxConsecutiveMisses &&
        fb.state == devices::RobotState::Enabled) {
        stats_.stoppedByOverrun = true;
        robot_.quickStop("control loop missed " + std::to_string(stats_.consecutiveMissed) +
                             " deadlines in a row (limit " + std::to_string(settings_.maxConsecutiveMisses) +
                             ")",
                         wokeS);
        stats_.robot = devices::RobotState::QuickStopped;
    } else if (stats_.robot == devices::RobotState::Enabled) {  // the pilot may have stopped it
        moveEnabled(fb, wokeS);
    } else {
        // Not enabled (or enabling): no limited motion; the drives hold where they are.
        jogPose_.reset();
        stats_.manual = false;
        limiter_.setSkinContact(std::nullopt);
        limiter_.release();
        (void)robot_.write(fb.joints, wokeS);
    }
    publishedCycles_.store(stats_.cycles, std::memory_order_relaxed);
    publishedMissed_.store(stats_.missed, std::memory_order_relaxed);
    publishedRejections_.store(stats_.limiterRejections, std::memory_order_relaxed);
    publishedRobot_.store(static_cast<int>(stats_.robot), std::memory_order_relaxed);
    // The next deadline on the fixed grid, skipping those already passed.
    double next = deadlineS + settings_.periodS;
    if (next <= wokeS) {
        next += std::ceil((wokeS - next) / settings_.periodS + 1e-9) * settings_.periodS;
    }
    return next;
}

Eigen::Isometry3d ControlLoop::jogTarget(const JogCommand& jog) {
    // The jog target moves at the commanded velocity in the probe frame; the limiter follows it. It is kept
    // inside the limits and within a short lead of the setpoint, so that pushing against a limit does not
    // wind it up: reversing responds at once.
    constexpr double kLeadMm = 2.0;
    constexpr double kLeadRad = 0.05;
    const Eigen::Isometry3d& setpoint = limiter_.setpoint();
    Eigen::Isometry3d pose = jogPose_.value_or(setpoint);
    const double dt = settings_.periodS;
    motion::Twist twist;
    for (int i = 0; i < 3; ++i) {
        twist[i] = jog.velocity[static_cast<std::size_t>(i)] * dt;
        twist[i + 3] = jog.velocity[static_cast<std::size_t>(i + 3)] * dt;
    }
    twist.head<3>() = pose.linear() * twist.head<3>();  // probe frame to base frame
    twist.tail<3>() = pose.linear() * twist.tail<3>();
    pose = limiter_.clampedTarget(motion::applyTwist(pose, twist));
    motion::Twist lead = motion::twistBetween(setpoint, pose);
    const double mm = lead.head<3>().norm();
    const double rad = lead.tail<3>().norm();
    if (mm > kLeadMm) {
        lead.head<3>() *= kLeadMm / mm;
    }
    if (rad > kLeadRad) {
        lead.tail<3>() *= kLeadRad / rad;
    }
    jogPose_ = motion::applyTwist(setpoint, lead);
    return *jogPose_;
}

void ControlLoop::moveEnabled(const devices::RobotFeedback& fb, double nowS) {
    if (auto newest = targets_.take()) {
        target_ = newest;
    }
    if (auto newest = jogs_.take()) {
        jog_ = newest;
    }
    if (!limiter_.initialised()) {
        // Start from where the drives are, at rest, holding this cycle; the target is what is asked from now
        // on.
        const auto fk = limiter_.kinematics().forward(toJoints(fb.joints), limiter_.kinematics().home());
        if (fk.status != motion::FkStatus::Ok || !limiter_.reset(fk.probe, nowS)) {
            robot_.quickStop("the drives' pose is outside the limits or cannot be solved", nowS);
        } else {
            (void)robot_.write(fb.joints, nowS);
        }
        target_.reset();
        return;
    }
    const bool manual = jog_ && jog_->deadman && nowS - jog_->stampS <= settings_.jogTimeoutS;
    if (manual) {
        stats_.manual = true;
        const Eigen::Isometry3d target = jogTarget(*jog_);
        last_ = limiter_.limit(
            {.tS = nowS, .target = target, .measured = toJoints(fb.joints), .forceN = fb.contactForceN});
    } else if (stats_.manual) {
        // Dead-man released, or the joystick went silent: stop in this cycle, and forget the sequence's old
        // target (the sequence must ask again).
        stats_.manual = false;
        jogPose_.reset();
        target_.reset();
        last_ = limiter_.hold(nowS);
    } else {
        motion::LimiterInput in{.tS = nowS, .target = target_ ? target_->probe : limiter_.setpoint()};
        in.measured = toJoints(fb.joints);
        in.forceN = fb.contactForceN;
        last_ = limiter_.limit(in);
    }
    if (last_.verdict == motion::Verdict::Rejected) {
        ++stats_.limiterRejections;
        stats_.lastRejection = last_.rejectedFor;
    }
    (void)robot_.write(toArray(last_.joints), nowS);
}

void ControlLoop::run(const std::stop_token& stop) {
    if (settings_.realtimePriority) {
        raisePriority();
    }
    double deadline = clock_.nowS() + settings_.periodS;
    while (!stop.stop_requested()) {
        clock_.sleepUntil(deadline);
        deadline = runCycle(deadline, clock_.nowS());
    }
}

void ControlLoop::start() {
    thread_ = std::jthread([this](const std::stop_token& stop) { run(stop); });
}

void ControlLoop::stop() {
    if (thread_.joinable()) {
        thread_.request_stop();
        thread_.join();
    }
}

ControlStats ControlLoop::stats() const {
    if (!thread_.joinable()) {
        return stats_;
    }
    ControlStats s;
    s.cycles = publishedCycles_.load(std::memory_order_relaxed);
    s.missed = publishedMissed_.load(std::memory_order_relaxed);
    s.limiterRejections = publishedRejections_.load(std::memory_order_relaxed);
    s.robot = static_cast<devices::RobotState>(publishedRobot_.load(std::memory_order_relaxed));
    return s;
}

}  // namespace sonopilot::runtime
