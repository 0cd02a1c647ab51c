#include "sonopilot/runtime/sequence_pilot.hpp"

#include <algorithm>
#include <cmath>

namespace sonopilot::runtime {

void LatencyStats::add(double seconds) noexcept {
    const double bin = std::clamp(seconds * 1000.0 / kBinMs, 0.0, static_cast<double>(kBins));
    ++bins_[static_cast<std::size_t>(bin)];
    ++count_;
}

double LatencyStats::quantileMs(double q) const noexcept {
    if (count_ == 0) {
        return 0.0;
    }
    const auto rank = static_cast<std::uint64_t>(std::ceil(q * static_cast<double>(count_)));
    std::uint64_t seen = 0;
    for (std::size_t i = 0; i < bins_.size(); ++i) {
        seen += bins_[i];
        if (seen >= std::max<std::uint64_t>(1, rank)) {
            return (static_cast<double>(i) + 0.5) * kBinMs;
        }
    }
    return kBins * kBinMs;
}

void LatencyStats::merge(const LatencyStats& other) noexcept {
    for (std::size_t i = 0; i < bins_.size(); ++i) {
        bins_[i] += other.bins_[i];
    }
    count_ += other.count_;
}

SequencePilot::SequencePilot(sequence::SequenceParams params) : sequence_(params) {}

PilotCommand SequencePilot::cycle(const CycleView& view) {
    const bool ready = view.robot.state == devices::RobotState::Enabled && view.limiter.initialised();
    if (auto request = commands_.take()) {
        switch (request->command) {
            case OperatorCommand::Start:
                startRequestedS_ = view.tS;  // taken once the drives follow (they may still be enabling)
                break;
            case OperatorCommand::Stop:
                sequence_.stop(view.tS);
                break;
            case OperatorCommand::Pause:
                sequence_.pause(view.tS);
                break;
            case OperatorCommand::Resume:
                sequence_.resume(view.tS);
                break;
        }
    }
    if (startRequestedS_ && (ready || view.tS - *startRequestedS_ > kStartWaitS)) {
        startRequestedS_.reset();
        sequence_.start(view.tS);
    }
    sequence::SequenceInput in;
    in.tS = view.tS;
    in.setpoint = view.limiter.setpoint();
    in.robotReady = ready;
    in.robotFaulted = view.robot.state == devices::RobotState::Fault ||
                      view.robot.state == devices::RobotState::BusOff ||
                      view.robot.state == devices::RobotState::QuickStopped;
    in.manual = view.manual;
    in.limiterRejections = view.limiterRejections;
    in.forceN = view.robot.contactForceN;
    in.image = results_.take();
    if (in.image) {
        newest_ = in.image;
    }
    const sequence::SequenceOutput out = sequence_.cycle(in);
    if (in.image && out.target) {
        latency_.add(view.tS - in.image->frameS);
    }
    epoch_.store(sequence_.scanEpoch(), std::memory_order_relaxed);
    const int state = static_cast<int>(sequence_.state());
    if (state_.load(std::memory_order_relaxed) != state) {
        state_.store(state, std::memory_order_release);
        state_.notify_all();
    }
    return {.target = out.target,
            .skinContact = out.skinContact,
            .quickStop = out.quickStop,
            .quickStopReason = sequence_.lastReason()};
}

}  // namespace sonopilot::runtime
