#pragma once
// One subject's whole closed loop on the virtual patient: B-mode source → analysis → latest result → the
// probe sequence on the control thread → safety limiter → robot drives → plant → back into the image. The
// same stages run two ways with identical logic:
// - headless: on a virtual clock, as fast as the CPU allows, in one thread: each 5 ms cycle the runner takes
// a
//   frame when one is due (every 1/fps), analyses it, and makes its result visible to the control cycle
//   `analysisLatencyS` after the frame's time stamp, as a pipeline would;
// - real time: on the steady clock, the control loop on its own thread at 200 Hz, acquisition and analysis on
//   theirs, joined by a bounded queue and the latest-value slots.
// The runner ends a run once the sequence has held for `holdConfirmS` after the subject's last motion event,
// or stopped, or faulted, or at the time limit.

#include <deque>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "sonopilot/core/clock.hpp"
#include "sonopilot/devices/robot.hpp"
#include "sonopilot/motion/safety_limiter.hpp"
#include "sonopilot/runtime/analysis_stage.hpp"
#include "sonopilot/runtime/control_loop.hpp"
#include "sonopilot/runtime/sequence_pilot.hpp"
#include "sonopilot/sequence/feedback.hpp"
#include "sonopilot/sim/ultrasound_source.hpp"
#include "sonopilot/sim/virtual_patient.hpp"

namespace sonopilot::config {
class Config;
}

namespace sonopilot::runtime {

class ScanRig;

struct ScanOptions {
    bool realtime = false;
    double fps = 20.0;               ///< the B-mode frame rate (the seed paper's scanner: about 20)
    double holdConfirmS = 3.0;       ///< held this long (after the last motion event) ends the run
    double analysisLatencyS = 0.02;  ///< headless: acquisition and analysis time charged to each frame
    double extraTimeS = 30.0;        ///< beyond the budget and the last event, before the run is cut
    std::string recordDir;           ///< where to write <subject>.jsonl (transitions, frames); empty: none
    double stopAfterS = -1.0;  ///< press Stop this long after Start (a demonstration, a test); < 0: never
    /// Headless only: called after every control cycle, for fault injection and operator presses in tests.
    /// (Real time, `recordDir` is not written either: the record reads the control thread's state.)
    std::function<void(ScanRig&, double tS)> onCycle;
};

/// What the judge reads of the held image, frame by frame: the held intima score (the median of the newest
/// frames showing the held vessel) and whether the newest frame showing it showed the CCA. The held vessel
/// is the one the sequence follows, where it follows one (the analysis given its depth), as the hold itself
/// reads the frames: a frame showing another vessel, like one without any, changes neither. The hold rides
/// out a few such frames; the last frames of a run showing the vein above an artery held on its axis
/// (hard0093 on the hard 120's second draw: 0.11 mm off the axis, a distinct double line, the vein on 8 of
/// its last 60 frames, the last 7 among them) say nothing of which vessel was held, nor does the last
/// frame of a run missing the vessel (one frame's walls judged not parallel).
class HeldImage {
public:
    /// `showsCca`: that frame's ground truth, sim::RenderedFrame::showsCcaAt the vessel's depth (read only
    /// where the frame shows the held vessel); `followed`: the frame was analysed with the sequence
    /// following a vessel's depth (sequence::AnalysisCue::followDepthMm), and only a frame whose vessel is
    /// that one (sequence::ImageFeedback::followedIsVessel) counts.
    void score(const sequence::ImageFeedback& f, bool showsCca, bool followed);
    [[nodiscard]] int heldScore() const;
    [[nodiscard]] bool heldCca() const noexcept { return heldCca_; }

private:
    static constexpr std::size_t kFrames = 5;
    std::deque<int> scores_;
    bool heldCca_ = false;
};

struct ScanReport {
    std::string subject;
    bool success = false;
    std::string outcome;                                 ///< the final state: holding, stopped, faulted, ...
    std::string reason;                                  ///< the last transition's reason
    std::vector<std::string> failures;                   ///< which success conditions failed
    std::vector<std::pair<std::string, double>> states;  ///< state and seconds in it, in order
    double simTimeS = 0.0;
    double wallTimeS = 0.0;
    std::optional<double> timeToHoldS;
    double planeOffsetMm = 0.0;
    bool heldCca = false;
    int intimaScore = 0;     ///< median of the last frames held
    int bestAchievable = 0;  ///< the best score on this subject (on axis, ideal presses)
    int ijvRejections = 0;
    double maxForceN = 0.0;
    double maxIndentationMm = 0.0;
    std::uint64_t limiterRejections = 0;
    std::uint64_t corruptFrames = 0;
    double gainDb = 0.0;        ///< the receive gain the auto gain set over the subject's preset
    double tgcDbPerCm = 0.0;    ///< and its TGC slope
    double frequencyMhz = 0.0;  ///< the transmit frequency it ended at
    LatencyStats latency;       ///< frame to setpoint

    [[nodiscard]] nlohmann::json toJson() const;
};

/// One subject's set-up: the plant, the drives the configuration names (`canopen-sim` or `sim`), the limiter,
/// the control loop, the pilot and the analysis. Tests reach into it to inject faults.
class ScanRig {
public:
    /// `realtime`: the control loop will run on its own thread (and may take real-time priority).
    ScanRig(const sim::Subject& subject, const config::Config& config, const ScanOptions& options,
            Clock& clock, bool realtime);
    ~ScanRig();
    ScanRig(const ScanRig&) = delete;
    ScanRig& operator=(const ScanRig&) = delete;
    ScanRig(ScanRig&&) = delete;
    ScanRig& operator=(ScanRig&&) = delete;

    [[nodiscard]] sim::VirtualPatient& patient() noexcept { return *patient_; }
    [[nodiscard]] devices::RobotDrives& drives() noexcept { return robot_->drives(); }
    [[nodiscard]] ControlLoop& loop() noexcept { return *loop_; }
    [[nodiscard]] SequencePilot& pilot() noexcept { return *pilot_; }
    [[nodiscard]] sim::SimUltrasoundSource& source() noexcept { return *source_; }
    [[nodiscard]] AnalysisStage& analysis() noexcept { return *analysis_; }
    [[nodiscard]] const motion::SafetyLimiter& limiter() const noexcept { return *limiter_; }
    [[nodiscard]] const motion::SafetyLimits& limits() const noexcept { return limits_; }

    // Fault injection: the frame stream stalls (no frames), or every frame arrives corrupt.
    bool stallStream = false;
    bool corruptFrames = false;

    /// Takes one frame from the source (honouring the injected faults); nullopt while stalled.
    [[nodiscard]] std::optional<devices::ReadResult> acquire();

private:
    std::shared_ptr<sim::VirtualPatient> patient_;
    std::unique_ptr<sim::CoupledRobot> robot_;
    std::unique_ptr<sim::SimUltrasoundSource> source_;
    motion::SafetyLimits limits_;
    std::unique_ptr<motion::SafetyLimiter> limiter_;
    std::unique_ptr<SequencePilot> pilot_;
    std::unique_ptr<ControlLoop> loop_;
    std::unique_ptr<AnalysisStage> analysis_;
};

/// Runs the sequence on one subject. Throws ConfigError for a configuration the virtual patient cannot use
/// (a robot backend that is not simulated).
[[nodiscard]] ScanReport runScan(const sim::Subject& subject, const config::Config& config,
                                 const ScanOptions& options = {});

/// Runs many subjects on `jobs` threads (headless), in subject order in the result.
[[nodiscard]] std::vector<ScanReport> runScans(const std::vector<sim::Subject>& subjects,
                                               const config::Config& config, const ScanOptions& options,
                                               int jobs);

/// The summary line: subjects, successes, rate, median simulated time to hold, failure reasons.
[[nodiscard]] nlohmann::json summarise(const std::vector<nlohmann::json>& reports);

/// The best intima score the analysis gives on this subject: on the artery's axis, aligned with it, at a few
/// presses, at the receive gain and frequency the run settled on. The reference for "at least half the best
/// achievable".
[[nodiscard]] int bestAchievableIntima(const sim::Subject& subject,
                                       const devices::ImagingSettings& imaging = {});

}  // namespace sonopilot::runtime
