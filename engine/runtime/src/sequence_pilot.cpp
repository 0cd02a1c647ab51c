#include "sonopilot/runtime/sequence_pilot.hpp"

#include <algorithm>
#include <cmath>

namespace sonopilot::runtime {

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
    followDepthMm_.store(sequence_.followDepthMm().value_or(-1.0), std::memory_order_relaxed);
    avoidDepthMm_.store(sequence_.avoidDepthMm().value_or(-1.0), std::memory_order_relaxed);
    imagingDepthMm_.store(sequence_.imagingDepthMm().value_or(-1.0), std::memory_order_relaxed);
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

sequence::AnalysisCue SequencePilot::cue() const noexcept {
    sequence::AnalysisCue c{.scanEpoch = epoch_.load(std::memory_order_relaxed)};
    if (const double depth = followDepthMm_.load(std::memory_order_relaxed); depth >= 0.0) {
        c.followDepthMm = depth;
    }
    if (const double depth = avoidDepthMm_.load(std::memory_order_relaxed); depth >= 0.0) {
        c.avoidDepthMm = depth;
    }
    if (const double depth = imagingDepthMm_.load(std::memory_order_relaxed); depth >= 0.0) {
        c.imagingDepthMm = depth;
    }
    const auto state = static_cast<sequence::State>(state_.load(std::memory_order_relaxed));
    c.intimaWanted = sequence::readsIntima(state);
    c.slideWanted = sequence::readsTissueSlide(state);
    return c;
}

}  // namespace sonopilot::runtime
