#include "sonopilot/devices/simulated_drives.hpp"

#include <algorithm>
#include <cmath>

#include "sonopilot/core/log.hpp"

namespace sonopilot::devices {
namespace {
constexpr log::Category kLog{"robot"};
}

SimulatedDrives::SimulatedDrives(double countsPerUnit, DriveModel model, double enableS)
    : countsPerUnit_(countsPerUnit), model_(model), enableS_(enableS) {}

void SimulatedDrives::placeAt(const JointArray& joints) {
    for (std::size_t i = 0; i < joints.size(); ++i) {
        positionCounts_[i] = joints[i] * countsPerUnit_;
        targetCounts_[i] = std::round(positionCounts_[i]);
    }
}

void SimulatedDrives::advance(double nowS) {
    const double dt = lastS_ >= 0.0 ? std::clamp(nowS - lastS_, 0.0, 0.1) : 0.0;
    lastS_ = std::max(lastS_, nowS);
    if (state_ != RobotState::Enabled) {
        return;  // a stopped drive holds its position; a disabled one is braked
    }
    for (std::size_t i = 0; i < positionCounts_.size(); ++i) {
        positionCounts_[i] = model_.follow(positionCounts_[i], targetCounts_[i], dt);
    }
}

void SimulatedDrives::stop(RobotState state, const std::string& reason) {
    state_ = state;
    fault_ = reason;
    for (std::size_t i = 0; i < positionCounts_.size(); ++i) {
        targetCounts_[i] = std::round(positionCounts_[i]);
    }
}

void SimulatedDrives::enable(double nowS) {
    advance(nowS);
    stop(RobotState::Enabling, "");
    enabledAtS_ = nowS;
}

void SimulatedDrives::quickStop(const std::string& reason, double nowS) {
    advance(nowS);
    if (state_ == RobotState::Fault) {
        return;  // a fault stays the reason
    }
    stop(RobotState::QuickStopped, reason);
    kLog.log(log::Level::Warn, "simulated drives quick-stopped: %s", reason.c_str());
}

void SimulatedDrives::injectFault(int drive, const std::string& reason, double nowS) {
    advance(nowS);
    ++counters_.emcy;
    stop(RobotState::Fault, "drive " + std::to_string(drive + 1) + ": " + reason);
    kLog.log(log::Level::Error, "simulated drive fault: %s", fault_.c_str());
}

RobotFeedback SimulatedDrives::read(double nowS) {
    advance(nowS);
    if (state_ == RobotState::Enabling && nowS - enabledAtS_ >= enableS_) {
        state_ = RobotState::Enabled;
    }
    RobotFeedback fb;
    fb.state = state_;
    fb.fault = fault_;
    fb.counters = counters_;
    fb.jointsValid = true;  // the encoders of a simulated axis always answer
    for (std::size_t i = 0; i < positionCounts_.size(); ++i) {
        fb.joints[i] = std::round(positionCounts_[i]) / countsPerUnit_;
    }
    return fb;
}

WriteStatus SimulatedDrives::write(const JointArray& setpoints, double nowS) {
    advance(nowS);
    if (state_ != RobotState::Enabled && state_ != RobotState::Enabling) {
        return WriteStatus::NotEnabled;
    }
    if (state_ == RobotState::Enabled) {
        for (std::size_t i = 0; i < setpoints.size(); ++i) {
            if (!std::isfinite(setpoints[i])) {
                stop(RobotState::Fault, "non-finite setpoint on axis " + std::to_string(i + 1));
                return WriteStatus::BusError;
            }
            targetCounts_[i] = std::round(setpoints[i] * countsPerUnit_);
        }
    }
    ++counters_.framesOut;
    return WriteStatus::Sent;
}

DeviceStatus SimulatedDrives::probe() {
    return DeviceStatus{.role = "robot",
                        .backend = "sim",
                        .state = DeviceState::Ready,
                        .detail = "6 simulated servo axes, no bus (the virtual patient's fast plant)"};
}

}  // namespace sonopilot::devices
