#include "sonopilot/runtime/scan.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <deque>
#include <filesystem>
#include <fstream>
#include <map>
#include <thread>

#include "sonopilot/core/config.hpp"
#include "sonopilot/core/errors.hpp"
#include "sonopilot/core/log.hpp"
#include "sonopilot/devices/canopen_master.hpp"
#include "sonopilot/devices/simulated_can_bus.hpp"
#include "sonopilot/devices/simulated_drives.hpp"
#include "sonopilot/motion/geometry.hpp"
#include "sonopilot/motion/limits.hpp"
#include "sonopilot/sim/anatomy.hpp"
#include "sonopilot/sim/bmode.hpp"

namespace sonopilot::runtime {
namespace {

constexpr log::Category kLog{"scan"};

constexpr double kEnableWithinS = 2.0;  // the drives must be following by then

std::unique_ptr<devices::RobotDrives> simulatedDrives(const config::Config& config,
                                                      const devices::JointArray& at) {
    const std::string backend = config.getString("devices.robot.backend");
    const devices::CanOpenSettings settings = devices::canOpenSettingsFromConfig(config);
    if (backend == "sim") {
        auto drives = std::make_unique<devices::SimulatedDrives>(settings.countsPerUnit);
        drives->placeAt(at);
        return drives;
    }
    if (backend == "canopen-sim") {
        auto drives = std::make_unique<devices::SimulatedCanRobot>(settings);
        drives->placeAt(at);
        return drives;
    }
    throw ConfigError("devices.robot.backend", backend,
                      "canopen-sim or sim: the virtual patient needs simulated drives",
                      "effective configuration");
}

class Recorder {
public:
    Recorder(const std::string& dir, const std::string& subject) {
        if (dir.empty()) {
            return;
        }
        std::error_code ec;
        std::filesystem::create_directories(dir, ec);
        out_.open(std::filesystem::path(dir) / (subject + ".jsonl"));
        if (!out_) {
            throw DeviceError("cannot write the scan record into " + dir);
        }
    }
    // A frame's analysis, with the virtual patient's ground truth when the frame was taken.
    void frame(const sequence::ImageFeedback& f, double axisAcrossMm, double planeAngleRad,
               double indentationMm) {
        if (out_.is_open()) {
            out_ << nlohmann::json{{"frame", f.frameIndex},
                                   {"t", f.frameS},
                                   {"ok", f.ok},
                                   {"vessel", f.vessel},
                                   {"clear", f.clear},
                                   {"diameter_mm", f.diameterMm},
                                   {"intima", f.intimaScore},
                                   {"double_line", f.doubleLineScore},
                                   {"chord_curvature", f.chordCurvature.value_or(0.0)},
                                   {"depth_mm", f.depthMm},
                                   {"tissue_along_mm", f.tissueAlongMm ? nlohmann::json(*f.tissueAlongMm)
                                                                       : nlohmann::json(nullptr)},
                                   {"followed_depth_mm", f.followedDiameterMm ? f.followedDepthMm : -1.0},
                                   {"followed_is_vessel", f.followedIsVessel},
                                   {"contact", f.tissueVisible},
                                   {"true_plane_offset_mm", std::abs(axisAcrossMm)},
                                   {"true_axis_y_mm", axisAcrossMm},
                                   {"true_plane_angle_deg", planeAngleRad * 180.0 / 3.14159265358979323846},
                                   {"no_vessel", f.noVesselReason != nullptr ? f.noVesselReason : ""},
                                   {"true_indentation_mm", indentationMm}}
                        .dump()
                 << "\n";
        }
    }
    void transitions(const std::vector<sequence::Transition>& all) {
        for (; out_.is_open() && written_ < all.size(); ++written_) {
            const auto& t = all[written_];
            out_ << nlohmann::json{{"transition", sequence::stateName(t.to)},
                                   {"from", sequence::stateName(t.from)},
                                   {"t", t.tS},
                                   {"reason", t.reason.data()}}
                        .dump()
                 << "\n";
        }
    }

private:
    std::ofstream out_;
    std::size_t written_ = 0;
};

double lastEventS(const sim::Subject& s) {
    double last = 0.0;
    for (const auto& e : s.motion.events) {
        last = std::max(last, e.tS);
    }
    return last;
}

// Where the operator sets the probe for Start: the default placement (15 mm lateral, 12 mm above the skin),
// or, where that pose lies outside the robot's limits (a small or turned neck tilts the skin's normal there
// beyond the tilt cone), the nearest one within the seed paper's ranges (10-20 mm lateral, 5-20 mm above)
// that the limiter accepts, as an operator would move it until the console accepts it. The lateral distance
// is tried across the neck first, then along the skin, as a sonographer measures it on the neck: round the
// side of a small neck every pose 10-20 mm across lies beyond the tilt cone about home, or past the neck's
// side (hard0054 and hard0077 of the seed-1 hard cohort were refused Start on every draw).
sim::Placement startPlacement(const sim::Subject& subject, const motion::Geometry& geometry,
                              const motion::SafetyLimits& limits) {
    const sim::Placement preferred;
    motion::SafetyLimiter check(motion::Kinematics(geometry), limits);
    constexpr std::array<double, 5> kLateralsMm{15.0, 12.0, 18.0, 10.0, 20.0};
    constexpr std::array<double, 5> kHeightsMm{12.0, 8.0, 16.0, 5.0, 20.0};
    for (const bool alongSkin : {false, true}) {
        for (const double lateral : kLateralsMm) {
            for (const double height : kHeightsMm) {
                sim::Placement p = preferred;
                p.startLateralMm = alongSkin ? sim::lateralOffsetAlongSkinMm(subject, lateral) : lateral;
                p.startHeightMm = height;
                const sim::VirtualPatient patient(subject, geometry, p);
                if (!check.reset(patient.inBase(sim::probeOverCca(subject, p.startLateralMm, height)), 0.0)) {
                    continue;
                }
                if (alongSkin || lateral != preferred.startLateralMm || height != preferred.startHeightMm) {
                    kLog.log(
                        log::Level::Info,
                        "%s: the Start pose %.0f mm lateral, %.0f mm above is outside the robot's limits; "
                        "starting %.0f mm lateral %s (%.1f mm across), %.0f mm above",
                        subject.id.c_str(), preferred.startLateralMm, preferred.startHeightMm, lateral,
                        alongSkin ? "along the skin" : "across", p.startLateralMm, height);
                }
                return p;
            }
        }
    }
    return preferred;  // none: the sequence refuses Start, and the run says so
}

bool finished(sequence::State state) {
    return state == sequence::State::Stopped || state == sequence::State::Faulted;
}

void judge(ScanReport& r, ScanRig& rig, const sim::Subject& subject, const HeldImage& held, double startS,
           double endS, double budgetS) {
    const auto& seq = rig.pilot().sequence();
    r.outcome = sequence::stateName(seq.state());
    r.reason = seq.lastReason();
    const auto& all = seq.transitions();
    for (std::size_t i = 0; i < all.size(); ++i) {
        const double until = i + 1 < all.size() ? all[i + 1].tS : endS;
        r.states.emplace_back(sequence::stateName(all[i].to), until - all[i].tS);
    }
    r.simTimeS = endS - startS;
    if (seq.firstHoldS()) {
        r.timeToHoldS = *seq.firstHoldS() - startS;
    }
    r.ijvRejections = seq.ijvRejections();
    r.maxForceN = rig.patient().maxForceN();
    r.maxIndentationMm = rig.patient().maxIndentationMm();
    r.limiterRejections = rig.loop().stats().limiterRejections;
    r.corruptFrames = rig.analysis().corruptFrames();
    r.latency = rig.pilot().latency();
    r.planeOffsetMm = rig.source().lastFrame().planeOffsetMm;
    r.intimaScore = held.heldScore();
    r.gainDb = rig.source().imaging().gainDb;
    r.tgcDbPerCm = rig.source().imaging().tgcDbPerCm;
    r.frequencyMhz = rig.source().imaging().frequencyMhz.value_or(sim::ProbeSpec{}.frequencyMhz);
    r.bestAchievable = bestAchievableIntima(subject, rig.source().imaging());
    // The held vessel is the CCA when the image plane passes through the artery's axis and the vessel the
    // analysis holds lies at the artery's depth in the image (the renderer's, with the tissue above it
    // squashed by the press: the undeformed depth below the pressed face put a held artery several mm off).
    // It is judged on the newest frame that shows a vessel, as the score is: the hold itself rides out a few
    // frames without one, and the very last frame missing it (s0021 of the seed-7 default cohort: walls not
    // parallel on one frame, the plane 0.08 mm from the axis) said nothing about which vessel was held.
    r.heldCca = held.heldCca();

    if (seq.state() != sequence::State::Holding) {
        r.failures.push_back("not holding: " + r.outcome + " (" + r.reason + ")");
    }
    if (r.planeOffsetMm > 0.5) {
        r.failures.push_back("plane " + std::to_string(r.planeOffsetMm).substr(0, 4) +
                             " mm off the CCA axis");
    }
    if (!r.heldCca) {
        r.failures.push_back("the held vessel is not the CCA");
    }
    if (r.intimaScore * 2 < r.bestAchievable) {
        r.failures.push_back("intima score " + std::to_string(r.intimaScore) + " below half the best " +
                             std::to_string(r.bestAchievable));
    }
    if (r.limiterRejections > 0 || r.maxForceN > rig.limits().maxForceN ||
        r.maxIndentationMm > rig.limits().maxIndentationMm) {
        r.failures.push_back("a limit was reached");
    }
    if (!r.timeToHoldS || *r.timeToHoldS > budgetS) {
        r.failures.push_back("no hold within the time budget");
    }
    r.success = r.failures.empty();
}

ScanReport runHeadless(const sim::Subject& subject, const config::Config& config,
                       const ScanOptions& options) {
    const auto wallStart = std::chrono::steady_clock::now();
    VirtualClock clock;
    ScanRig rig(subject, config, options, clock, false);
    Recorder record(options.recordDir, subject.id);
    const double periodS = controlSettingsFromConfig(config).periodS;
    const double budgetS = rig.pilot().sequence().params().timeBudgetS;
    ScanReport report;
    report.subject = subject.id;
    HeldImage held;

    double deadline = periodS;
    const auto step = [&] {
        clock.t = deadline;
        deadline = rig.loop().runCycle(deadline, clock.t);
    };
    rig.drives().enable(clock.t);
    while (clock.t < kEnableWithinS &&
           !(rig.loop().stats().robot == devices::RobotState::Enabled && rig.limiter().initialised())) {
        step();
    }
    const double startS = clock.t;
    rig.pilot().command(OperatorCommand::Start);

    struct Pending {
        double atS;
        sequence::ImageFeedback feedback;
        double axisAcrossMm;
        double planeAngleRad;
        double indentationMm;
        bool showsCca;
        bool followed;  // analysed with the sequence following a vessel's depth
    };
    std::deque<Pending> pending;
    const double frameS = 1.0 / options.fps;
    double nextFrameS = startS;
    const double limitS = startS + std::max(budgetS, lastEventS(subject) + 30.0) + options.extraTimeS;
    const double settledAfterS = startS + lastEventS(subject);
    double holdingSinceS = -1.0;
    bool stopPressed = false;
    while (clock.t < limitS) {
        const double t = deadline;
        if (t + 1e-9 >= nextFrameS) {
            nextFrameS += frameS;
            clock.t = t;
            if (auto frame = rig.acquire()) {
                const auto cue = rig.pilot().cue();
                const auto feedback =
                    rig.analysis().process(*frame, rig.source(), t + options.analysisLatencyS, cue);
                const sim::RenderedFrame& truth = rig.source().lastFrame();
                pending.push_back({t + options.analysisLatencyS, feedback, truth.axisAcrossMm,
                                   truth.planeAngleRad, truth.indentationMm,
                                   truth.showsCcaAt(feedback.depthMm), cue.followDepthMm.has_value()});
            }
        }
        while (!pending.empty() && pending.front().atS <= t + 1e-9) {
            rig.pilot().results().publish(pending.front().feedback);
            held.score(pending.front().feedback, pending.front().showsCca, pending.front().followed);
            record.frame(pending.front().feedback, pending.front().axisAcrossMm,
                         pending.front().planeAngleRad, pending.front().indentationMm);
            pending.pop_front();
        }
        step();
        if (options.onCycle) {
            options.onCycle(rig, clock.t);
        }
        if (options.stopAfterS >= 0.0 && !stopPressed && clock.t - startS >= options.stopAfterS) {
            stopPressed = true;
            rig.pilot().command(OperatorCommand::Stop);
        }
        record.transitions(rig.pilot().sequence().transitions());
        const sequence::State state = rig.pilot().sequence().state();
        if (finished(state)) {
            break;
        }
        if (state == sequence::State::Holding) {
            holdingSinceS = holdingSinceS < 0.0 ? clock.t : holdingSinceS;
            if (clock.t - holdingSinceS >= options.holdConfirmS &&
                clock.t >= settledAfterS + options.holdConfirmS) {
                break;
            }
        } else {
            holdingSinceS = -1.0;
        }
    }
    judge(report, rig, subject, held, startS, clock.t, budgetS);
    report.wallTimeS = std::chrono::duration<double>(std::chrono::steady_clock::now() - wallStart).count();
    return report;
}

// The same stages on the steady clock: the control loop on its own thread at the configured rate, acquisition
// and analysis on a worker paced by the frame rate (as a frame grabber paces it), the operator's thread (this
// one) waiting on the sequence's published state.
ScanReport runRealtime(const sim::Subject& subject, const config::Config& config,
                       const ScanOptions& options) {
    const auto wallStart = std::chrono::steady_clock::now();
    SteadyClock clock;
    ScanRig rig(subject, config, options, clock, true);
    ScanReport report;
    report.subject = subject.id;
    HeldImage held;
    const double budgetS = rig.pilot().sequence().params().timeBudgetS;
    const double startS = clock.nowS();
    rig.drives().enable(startS);                  // before the control thread owns the drives
    rig.pilot().command(OperatorCommand::Start);  // taken once the drives follow
    rig.loop().start();
    std::jthread acquisition([&](const std::stop_token& stop) {
        const double frameS = 1.0 / options.fps;
        bool stopPressed = false;
        for (double next = clock.nowS(); !stop.stop_requested(); next += frameS) {
            clock.sleepUntil(next);
            if (auto frame = rig.acquire()) {
                const auto cue = rig.pilot().cue();
                const auto feedback = rig.analysis().process(*frame, rig.source(), clock.nowS(), cue);
                // Thread-bridging: the analysis worker publishes, the control thread takes the newest.
                rig.pilot().results().publish(feedback);
                held.score(feedback, rig.source().lastFrame().showsCcaAt(feedback.depthMm),
                           cue.followDepthMm.has_value());
            }
            if (options.stopAfterS >= 0.0 && !stopPressed && clock.nowS() - startS >= options.stopAfterS) {
                stopPressed = true;  // this thread is now the only one commanding
                rig.pilot().command(OperatorCommand::Stop);
            }
        }
    });
    // Wait on the sequence's state (std::atomic::wait, woken by the control thread at each transition); once
    // holding, confirm the hold for holdConfirmS after the subject's last motion event.
    const std::atomic<int>& state = rig.pilot().publishedState();
    const double settledS = startS + lastEventS(subject) + options.holdConfirmS;
    for (int seen = state.load(std::memory_order_acquire);; seen = state.load(std::memory_order_acquire)) {
        const auto s = static_cast<sequence::State>(seen);
        if (finished(s)) {
            break;
        }
        if (s == sequence::State::Holding) {
            std::this_thread::sleep_for(std::chrono::duration<double>(options.holdConfirmS));
            if (state.load(std::memory_order_acquire) == seen && clock.nowS() >= settledS) {
                break;
            }
            continue;
        }
        state.wait(seen, std::memory_order_acquire);
    }
    acquisition.request_stop();
    acquisition.join();
    rig.loop().stop();
    judge(report, rig, subject, held, startS, clock.nowS(), budgetS);
    report.wallTimeS = std::chrono::duration<double>(std::chrono::steady_clock::now() - wallStart).count();
    return report;
}

}  // namespace

void HeldImage::score(const sequence::ImageFeedback& f, bool showsCca, bool followed) {
    if (f.ok && sequence::showsFollowedVessel(f, followed)) {
        heldCca_ = showsCca;
        scores_.push_back(f.intimaScore);
        if (scores_.size() > kFrames) {
            scores_.pop_front();
        }
    }
}

int HeldImage::heldScore() const {
    if (scores_.empty()) {
        return 0;
    }
    std::vector<int> v(scores_.begin(), scores_.end());
    std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
    return v[v.size() / 2];
}

ScanRig::ScanRig(const sim::Subject& subject, const config::Config& config, const ScanOptions& options,
                 Clock& clock, bool realtime) {
    const motion::Geometry geometry = motion::geometryFromConfig(config);
    limits_ = motion::limitsFromConfig(config, geometry.mechanism);
    patient_ =
        std::make_shared<sim::VirtualPatient>(subject, geometry, startPlacement(subject, geometry, limits_));
    robot_ = std::make_unique<sim::CoupledRobot>(simulatedDrives(config, patient_->startJoints()), patient_);
    source_ = std::make_unique<sim::SimUltrasoundSource>(subject, options.fps, sim::ProbeSpec{}, &clock);
    source_->followRobot(patient_);
    limiter_ = std::make_unique<motion::SafetyLimiter>(motion::Kinematics(geometry), limits_);
    pilot_ = std::make_unique<SequencePilot>(sequence::sequenceParamsFromConfig(config));
    pilot_->setPatientAnterior(patient_->baseFromPatient().linear().col(2));
    ControlSettings control = controlSettingsFromConfig(config);
    control.realtimePriority = control.realtimePriority && realtime;  // headless, the runner steps the loop
    loop_ = std::make_unique<ControlLoop>(*robot_, *limiter_, clock, control);
    loop_->setPilot(pilot_.get());
    analysis_ = std::make_unique<AnalysisStage>(ultrasound::AnalysisParams{},
                                                ultrasound::autoGainParamsFromConfig(config));
}

ScanRig::~ScanRig() = default;

std::optional<devices::ReadResult> ScanRig::acquire() {
    if (stallStream) {
        return std::nullopt;
    }
    devices::ReadResult r = source_->next();
    if (corruptFrames) {
        r.status = devices::ReadStatus::Corrupt;
        r.error = "frame " + std::to_string(r.frame.index) + " arrived truncated (injected)";
        r.frame.grey = r.frame.grey.rowRange(0, r.frame.grey.rows / 3).clone();
    }
    return r;
}

ScanReport runScan(const sim::Subject& subject, const config::Config& config, const ScanOptions& options) {
    return options.realtime ? runRealtime(subject, config, options) : runHeadless(subject, config, options);
}

std::vector<ScanReport> runScans(const std::vector<sim::Subject>& subjects, const config::Config& config,
                                 const ScanOptions& options, int jobs) {
    std::vector<ScanReport> reports(subjects.size());
    std::atomic<std::size_t> next{0};
    const auto work = [&] {
        for (std::size_t i = next++; i < subjects.size(); i = next++) {
            reports[i] = runScan(subjects[i], config, options);
        }
    };
    {
        std::vector<std::jthread> workers;
        for (int k = 1; k < std::max(1, jobs); ++k) {
            workers.emplace_back(work);
        }
        work();
    }
    return reports;
}

nlohmann::json ScanReport::toJson() const {
    nlohmann::json visited = nlohmann::json::array();
    for (const auto& [name, s] : states) {
        visited.push_back({name, std::round(s * 100.0) / 100.0});
    }
    const auto r2 = [](double v) { return std::round(v * 100.0) / 100.0; };
    return {{"subject", subject},
            {"success", success},
            {"outcome", outcome},
            {"reason", reason},
            {"failures", failures},
            {"states", visited},
            {"sim_time_s", r2(simTimeS)},
            {"wall_time_s", r2(wallTimeS)},
            {"time_to_hold_s", timeToHoldS ? nlohmann::json(r2(*timeToHoldS)) : nlohmann::json(nullptr)},
            {"plane_offset_mm", r2(planeOffsetMm)},
            {"held_cca", heldCca},
            {"intima_score", intimaScore},
            {"best_intima_score", bestAchievable},
            {"ijv_rejections", ijvRejections},
            {"max_force_n", r2(maxForceN)},
            {"max_indentation_mm", r2(maxIndentationMm)},
            {"limiter_rejections", limiterRejections},
            {"corrupt_frames", corruptFrames},
            {"gain_db", std::round(gainDb * 10.0) / 10.0},
            {"tgc_db_per_cm", std::round(tgcDbPerCm * 100.0) / 100.0},
            {"frequency_mhz", r2(frequencyMhz)},
            {"latency_p50_ms", r2(latency.quantile(0.5))},
            {"latency_p99_ms", r2(latency.quantile(0.99))}};
}

nlohmann::json summarise(const std::vector<nlohmann::json>& reports) {
    int success = 0;
    std::vector<double> holds;
    std::map<std::string, int> failures;
    for (const auto& r : reports) {
        success += r.value("success", false) ? 1 : 0;
        if (r.contains("time_to_hold_s") && r["time_to_hold_s"].is_number() && r.value("success", false)) {
            holds.push_back(r["time_to_hold_s"].get<double>());
        }
        for (const auto& f : r.value("failures", nlohmann::json::array())) {
            const std::string text = f.get<std::string>();
            failures[text.substr(0, text.find(" ("))] += 1;
        }
    }
    std::sort(holds.begin(), holds.end());
    const double median =
        holds.empty()
            ? 0.0
            : (holds.size() % 2 == 1 ? holds[holds.size() / 2]
                                     : 0.5 * (holds[holds.size() / 2 - 1] + holds[holds.size() / 2]));
    const auto n = static_cast<int>(reports.size());
    return {{"summary",
             {{"subjects", n},
              {"success", success},
              {"rate", n > 0 ? std::round(1000.0 * success / n) / 1000.0 : 0.0},
              {"median_sim_time_s", std::round(median * 100.0) / 100.0},
              {"failures", failures}}}};
}

int bestAchievableIntima(const sim::Subject& subject, const devices::ImagingSettings& imaging) {
    sim::BModeRenderer renderer;
    renderer.setReceiveGain(imaging.gainDb, imaging.tgcDbPerCm);
    if (imaging.frequencyMhz) {
        renderer.setFrequency(*imaging.frequencyMhz);
    }
    ultrasound::BModeAnalyzer analyzer;
    int best = 0;
    for (const double press : {1.0, 2.0, 3.0, 5.0}) {
        for (const double yawSign : {1.0, -1.0}) {
            sim::ProbePose pose = sim::probeOverCca(subject, 0.0, -press);
            pose.patientFromProbe.linear() =
                pose.patientFromProbe.linear() *
                Eigen::AngleAxisd(yawSign * subject.ccaYawDeg * 3.14159265358979323846 / 180.0,
                                  Eigen::Vector3d::UnitZ())
                    .toRotationMatrix();
            const auto& frame = renderer.render(subject, pose, 0.0);
            const auto& a = analyzer.analyze(frame.grey, renderer.spec().pixelMm());
            if (a.ok && a.cca.cca) {
                best = std::max(best, a.farWall.intimaScore);
            }
            if (subject.ccaYawDeg == 0.0) {
                break;
            }
        }
    }
    return best;
}

}  // namespace sonopilot::runtime
