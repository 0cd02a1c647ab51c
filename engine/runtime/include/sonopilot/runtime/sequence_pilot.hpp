#pragma once
// The probe sequence inside the control loop. The analysis stage publishes each frame's ImageFeedback into a
// latest-value slot; the operator's Start, Stop, Pause and Resume arrive through another; once per control
// cycle the pilot takes the newest of both, runs the sequence, and hands the target to the limiter. It
// measures the frame-to-setpoint latency: from a frame's time stamp to the cycle whose setpoint it shaped.

#include <array>
#include <atomic>
#include <cstdint>

#include "sonopilot/core/latest.hpp"
#include "sonopilot/runtime/control_loop.hpp"
#include "sonopilot/runtime/duration_histogram.hpp"
#include "sonopilot/sequence/probe_sequence.hpp"

namespace sonopilot::runtime {

enum class OperatorCommand : std::uint8_t { Start, Stop, Pause, Resume };

class SequencePilot final : public Pilot {
public:
    explicit SequencePilot(sequence::SequenceParams params);

    /// Any one thread (the GUI's, or the headless runner's).
    void command(OperatorCommand c) { commands_.publish({c, ++commandSerial_}); }
    /// The analysis thread publishes here.
    [[nodiscard]] LatestValue<sequence::ImageFeedback>& results() noexcept { return results_; }
    /// The sequence's cue for the analysis stage (any thread).
    [[nodiscard]] sequence::AnalysisCue cue() const noexcept;
    /// The sequence's state, for other threads; they may wait on it changing (std::atomic::wait).
    [[nodiscard]] const std::atomic<int>& publishedState() const noexcept { return state_; }

    [[nodiscard]] PilotCommand cycle(const CycleView& view) override;

    /// The patient frame's z in robot_base (see ProbeSequence::setPatientAnterior). Before the control loop
    /// runs: the sequence is the control thread's.
    void setPatientAnterior(const Eigen::Vector3d& zInBase) { sequence_.setPatientAnterior(zInBase); }

    /// How long a Start waits for the drives to be enabled and followed before the sequence is started anyway
    /// (and refuses, as it does on a robot that is not ready).
    static constexpr double kStartWaitS = 2.0;

    // The control thread's own view: read on it, or after the loop stopped.
    [[nodiscard]] const sequence::ProbeSequence& sequence() const noexcept { return sequence_; }
    [[nodiscard]] const LatencyStats& latency() const noexcept { return latency_; }
    [[nodiscard]] const std::optional<sequence::ImageFeedback>& newestImage() const noexcept {
        return newest_;
    }

private:
    struct Request {
        OperatorCommand command = OperatorCommand::Stop;
        std::uint64_t serial = 0;
    };
    sequence::ProbeSequence sequence_;
    LatestValue<sequence::ImageFeedback> results_;
    LatestValue<Request> commands_;
    std::uint64_t commandSerial_ = 0;  // the commanding thread's
    std::atomic<std::uint32_t> epoch_{0};
    std::atomic<double> followDepthMm_{-1.0};   ///< negative: no vessel followed
    std::atomic<double> avoidDepthMm_{-1.0};    ///< negative: none
    std::atomic<double> imagingDepthMm_{-1.0};  ///< negative: the preset's
    std::atomic<int> state_{0};
    std::optional<sequence::ImageFeedback> newest_;
    std::optional<double> startRequestedS_;  ///< a Start waiting for the robot
    LatencyStats latency_;
};

}  // namespace sonopilot::runtime
