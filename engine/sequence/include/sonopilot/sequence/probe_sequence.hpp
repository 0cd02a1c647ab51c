#pragma once
// The autonomous probe sequence of the seed paper (section IV, Fig. 4-6), driven only by image feedback: an
// explicit state machine with guarded transitions. It runs on the control thread: once per control cycle it
// takes the newest analysis result (if a fresh one arrived) and the robot's state, and returns the probe pose
// to command (T_base_probe), which then goes through the safety limiter like every other command. It never
// blocks and allocates nothing after construction (transition reasons are fixed-size text).
//
// Probe frame: x along the array (image x), y elevation (across the neck when the array lies along it), z the
// beam, into tissue. "Forward" along the surface is probe y times `forwardSign`.

#include <array>
#include <cstdint>
#include <optional>
#include <utility>
#include <vector>

#include <Eigen/Geometry>

#include "sonopilot/motion/safety_limiter.hpp"
#include "sonopilot/sequence/depth_per_force.hpp"
#include "sonopilot/sequence/feedback.hpp"
#include "sonopilot/sequence/lumen_profile.hpp"
#include "sonopilot/sequence/params.hpp"
#include "sonopilot/sequence/surface_path.hpp"

namespace sonopilot::sequence {

enum class State {
    Idle,          ///< waiting for Start
    Contact,       ///< moving down until the image says contact
    SurfacePath,   ///< up b, forward c, down to contact, rotate e = k(b - d); four surface points
    CcaSearch,     ///< scanning along the path for a clear longitudinal CCA section
    IjvTest,       ///< pressing to tell the compressible IJV from the CCA
    IntimaSearch,  ///< scan and return across the CCA in y, then about z
    Holding,       ///< holding while the intima score stays up
    Paused,        ///< holding the pose on the operator's request
    Manual,        ///< the joystick has the robot
    Retracting,    ///< lifting off to the safe height (Stop, or a fault that allows it)
    Stopped,       ///< retracted after Stop; Start again to rerun
    Faulted,       ///< stopped by a fault; see the last transition
};
[[nodiscard]] const char* stateName(State state) noexcept;
/// Whether the sequence reads the intima score in this state (AnalysisCue::intimaWanted): in every state but
/// the searches before the intima search (contact, the surface path, the CCA search, the IJV test), which
/// judge vessels, not their intima.
[[nodiscard]] bool readsIntima(State state) noexcept;
/// Whether the sequence reads the tissue's slide along the array in this state (AnalysisCue::slideWanted):
/// only while holding, where the probe stands still and the image's slide is the patient's.
[[nodiscard]] bool readsTissueSlide(State state) noexcept;

/// What the control thread hands the sequence each cycle.
struct SequenceInput {
    double tS = 0.0;
    Eigen::Isometry3d setpoint = Eigen::Isometry3d::Identity();  ///< the limiter's, T_base_probe
    bool robotReady = false;                                     ///< drives enabled and the limiter following
    bool robotFaulted = false;  ///< the drives stopped themselves (fault, bus-off, quick stop)
    bool manual = false;        ///< the joystick has the robot
    std::uint64_t limiterRejections = 0;
    std::optional<double> forceN;        ///< the probe's contact force, where the robot measures one
    std::optional<ImageFeedback> image;  ///< the newest analysis result, when one arrived since last cycle
};

struct SequenceOutput {
    std::optional<Eigen::Isometry3d> target;         ///< T_base_probe to command; none: command nothing
    std::optional<motion::SkinContact> skinContact;  ///< a new skin contact plane for the limiter
    bool quickStop = false;                          ///< stop the drives now (a fault that allows no retract)
};

struct Transition {
    State from = State::Idle;
    State to = State::Idle;
    double tS = 0.0;
    std::array<char, 112> reason{};
};

class ProbeSequence {
public:
    explicit ProbeSequence(SequenceParams params = {});

    // The operator's commands, taken on the control thread (the runtime forwards them from the GUI).
    void start(double tS);
    void stop(double tS);
    void pause(double tS);
    void resume(double tS);

    SequenceOutput cycle(const SequenceInput& in);

    /// The patient's anterior (the patient frame's z) in robot_base, along which breathing lifts the neck:
    /// with a contact force, the intima search and the hold follow it there (see followBreath).
    void setPatientAnterior(const Eigen::Vector3d& zInBase);

    [[nodiscard]] State state() const noexcept { return state_; }
    [[nodiscard]] const std::vector<Transition>& transitions() const noexcept { return transitions_; }
    [[nodiscard]] int ijvRejections() const noexcept { return ijvRejections_; }
    [[nodiscard]] int bestIntimaScore() const noexcept { return bestScore_; }
    [[nodiscard]] std::optional<double> firstHoldS() const noexcept { return firstHoldS_; }
    [[nodiscard]] const SequenceParams& params() const noexcept { return params_; }
    /// The surface path recorded (T_base_probe at the skin; empty before the surface path state).
    [[nodiscard]] const SurfacePath& surfacePath() const noexcept { return path_; }
    /// The scan the partial-CCA locus should belong to: the analysis restarts its tracking when it changes.
    [[nodiscard]] std::uint32_t scanEpoch() const noexcept { return scanEpoch_; }
    /// The depth (mm below the face) of the vessel the analysis should follow: the one the IJV test is
    /// judging, then the identified CCA; none while searching.
    [[nodiscard]] std::optional<double> followDepthMm() const noexcept { return followDepthMm_; }
    /// The depth of the last rejected vein, which the analysis passes over while searching.
    [[nodiscard]] std::optional<double> avoidDepthMm() const noexcept { return avoidDepthMm_; }
    /// The imaging depth the sequence asks of the scanner; none: the preset's.
    [[nodiscard]] std::optional<double> imagingDepthMm() const noexcept { return imagingDepthMm_; }
    /// Why the sequence left its last state (the newest transition's reason).
    [[nodiscard]] const char* lastReason() const noexcept;

private:
    enum class Phase {
        None,
        Down,
        Press,
        Up,
        Forward,
        Rotate,
        Lift,
        Measure,
        Settle,
        Release,
        ToStart,
        Sweep,
        Return,
        Final,
        Across

    };
    enum class Axis { Y, Z };

    void enter(State next, double tS, const char* format, ...) __attribute__((format(printf, 4, 5)));
    /// A fault the robot can still act on: a controlled retract, then faulted. The reason is
    /// printf-formatted.
    void retractFor(double tS, const char* format, ...) __attribute__((format(printf, 3, 4)));
    void onContactFound(double tS, SequenceOutput& out);
    bool moveToward(const Eigen::Isometry3d& goal, double mmPerS, double radPerS);
    /// `why`, where given, begins the transition's reason (it ends with the scan's angle).
    void beginCcaSearch(double tS, bool nextAngle, const char* why = nullptr);
    /// The artery lost (from the hold, or out of the intima search's image): the search at the same angle,
    /// both ways along the path, reaching round where the artery was (lostAtS_).
    void searchForLostArtery(double tS, const char* why);
    /// From the IJV test, a hand-back, or the hold; `why` names the hold's cause where it was not the intima
    /// score falling (the lumen narrowed, the artery moved in the image).
    void beginIntimaSearch(double tS, const char* why = nullptr);
    void resumeFromImage(double tS);

    /// Skin contact: the image's, or the force's where the robot measures one.
    [[nodiscard]] bool touchedSkin(const SequenceInput& in) const;
    void runContact(const SequenceInput& in, SequenceOutput& out);
    void runSurfacePath(const SequenceInput& in, SequenceOutput& out);
    void runCcaSearch(const SequenceInput& in);
    void runIjvTest(const SequenceInput& in);
    /// Whether the frame shows the followed vessel (or any vessel, with none followed).
    [[nodiscard]] bool isFollowed(const ImageFeedback& f) const;
    void runIntimaSearch(const SequenceInput& in);
    void runHolding(const SequenceInput& in);
    void runRetract(const SequenceInput& in);
    /// Moves the breath offset along the anterior so that the contact force stays where it was when the
    /// intima search began; elsewhere lets the offset go back to none.
    void followBreath(const SequenceInput& in);
    /// A setpoint with the breath offset taken out: where the state's own poses put it.
    [[nodiscard]] Eigen::Isometry3d withoutBreath(const Eigen::Isometry3d& setpoint) const;
    /// Turns the command towards a dark edge band; returns the rotation applied about probe y (rad).
    double applyPartialContact();
    void setPhase(Phase phase);
    /// Keeps the vessel just pressed as the least compressed, if it changed (either way) by less than
    /// ijv_fallback_max_change and less than the one kept; `exclusion` is its exclusion (-1: none).
    void rememberIfLeastCompressed(int exclusion);
    /// Back to the least compressed of the vessels not taken for the CCA, as the CCA; `why` begins the
    /// reason.
    void returnToLeastCompressed(double tS, const char* why);
    /// A new surface path from `first`, not lowered.
    void restartPath(const Eigen::Isometry3d& first);
    [[nodiscard]] Eigen::Isometry3d pathPose(double s) const;
    [[nodiscard]] bool excluded(double s, double depthMm) const;

    SequenceParams params_;
    State state_ = State::Idle;
    Phase phase_ = Phase::None;
    State pausedFrom_ = State::Idle;
    double stateS_ = 0.0;  ///< when the state was entered (shifted by pauses)
    double startS_ = 0.0;
    double lastS_ = 0.0;
    double dtS_ = 0.0;
    double lastUsableS_ = 0.0;
    double pausedAtS_ = 0.0;
    std::uint64_t lastFrame_ = ~0ULL;
    std::uint64_t rejectionsAtStart_ = 0;
    std::optional<ImageFeedback> image_;                        ///< the fresh result of this cycle, if any
    std::optional<ImageFeedback> newest_;                       ///< the newest usable result
    Eigen::Isometry3d cmd_ = Eigen::Isometry3d::Identity();     ///< the commanded pose
    Eigen::Isometry3d anchor_ = Eigen::Isometry3d::Identity();  ///< start of the current move
    std::optional<motion::SkinContact> skin_;
    std::optional<motion::SkinContact> skinOut_;  ///< a new contact plane for this cycle's output
    double travelMm_ = 0.0;
    double tiltRad_ = 0.0;   ///< partial-contact correction about probe y, on top of path poses
    double reliefMm_ = 0.0;  ///< the force guard's back-off along the beam
    std::optional<Eigen::Vector3d> anterior_;  ///< the patient's anterior in robot_base
    double breathMm_ = 0.0;                    ///< the breath offset along it
    std::optional<double> breathForceN_;       ///< the force the breath offset keeps
    std::optional<double> imagingDepthMm_;
    bool startPending_ = false;
    Phase pausedPhase_ = Phase::None;
    double pausedStateS_ = 0.0;
    Eigen::Isometry3d pausedAnchor_ = Eigen::Isometry3d::Identity();
    double pausedTravel_ = 0.0;
    double phaseS_ = 0.0;  ///< when the phase began
    double contactTravelMm_ = 0.0;
    double surfaceTurnRad_ = 0.0;
    Eigen::Isometry3d surfaceGoal_ = Eigen::Isometry3d::Identity();  ///< the rotation's or the retract's goal
    Eigen::Isometry3d pressTop_ = Eigen::Isometry3d::Identity();
    double ijvChange_ = 0.0;
    double ijvAfterMm_ = 0.0;
    State afterRetract_ = State::Stopped;
    // Surface path
    SurfacePath path_;
    // CCA search
    double pathS_ = 0.0;
    double scanDirection_ = -1.0;  ///< along the path parameter
    int yawIndex_ = 0;
    int anglesTried_ = 0;
    bool scanBack_ = false;  ///< after a lost hold: the path is scanned both ways before the next angle
    std::optional<double>
        lostAtS_;  ///< where along the path the artery was lost (the search reaches round it)
    double yawRad_ = 0.0;
    std::uint32_t scanEpoch_ = 0;
    /// Rejected IJVs: the path parameter span over which each was seen crossing it, and its depth. A vessel
    /// there at that depth is not tested again (a deeper one below it may be).
    struct Exclusion {
        double from = 0.0;
        double to = 0.0;
        double depthMm = 0.0;
    };
    std::array<Exclusion, 8> exclusions_{};
    int exclusionCount_ = 0;
    /// The vessel not taken for the CCA (rejected as the IJV, or measured on its band) that changed least
    /// under the press, below ijv_fallback_max_change: where it was pressed, at which search angle, its
    /// depth, the change's size, and its exclusion (-1: none recorded).
    struct LeastCompressed {
        double s = 0.0;
        double yawRad = 0.0;
        double depthMm = 0.0;
        double change = 1.0;
        int exclusion = -1;
    };
    std::optional<LeastCompressed> leastCompressed_;
    bool fallbackTaken_ = false;      ///< gone back to it (once per Start)
    bool toLeastCompressed_ = false;  ///< on the way back to it
    int ijvRejections_ = 0;
    int ijvSinceCca_ = 0;  // rejections since the last CCA was confirmed: what max_ijv_attempts caps
    /// How far the path is lowered along the beam below where it was recorded: the neck moved away from it.
    double pathDropMm_ = 0.0;
    double crossFromS_ = 0.0;  ///< where the vessel was first seen clear
    double crossLoS_ = 0.0;    ///< and the span of path over which it was seen
    double crossHiS_ = 0.0;
    double crossDiameterMm_ = 0.0;
    double crossDepthMm_ = 0.0;  ///< its lumen's depth at the widest: where the IJV test starts following it
    std::optional<double> followDepthMm_;
    std::optional<double> avoidDepthMm_;
    // IJV test
    std::array<double, 24> diameters_{};
    int diameterCount_ = 0;
    /// The followed band's diameters, valid vessel or not: under the press where no vessel showed, and
    /// before it for a test measured on the band (byBand_).
    std::array<double, 24> unconfirmed_{};
    int unconfirmedCount_ = 0;
    bool byBand_ = false;  ///< this test compares the followed band's diameters, before and under the press
    int framesSeen_ = 0;
    double diameterBeforeMm_ = 0.0;
    // Intima search and hold
    Axis axis_ = Axis::Y;
    Eigen::Isometry3d centre_ = Eigen::Isometry3d::Identity();
    double sweepPos_ = 0.0;  ///< mm (Y) or rad (Z) from the centre
    int sweepMax_ = 0;
    int intimaAttempts_ = 0;
    int followedSeen_ = 0;                       ///< frames of this scan that show the followed artery
    double followedAtSum_ = 0.0;                 ///< the sum of their positions along the scan
    const char* stopOn_ = "the lumen's widest";  ///< what placed the last pass's stop (for the log)
    int intimaPass_ = 0;
    LumenProfile profile_;
    double peakAt_ = 0.0;  ///< where the lumen was widest in the last sweep
    // Where the limiter's setpoint stood along the scan (mm or rad from centre_), each cycle: a frame is
    // placed where the probe was when it was taken, not where the command had got to when its result came.
    std::array<std::pair<double, double>, 32> placed_{};  ///< (tS, position), a ring
    std::size_t placedWrites_ = 0;
    [[nodiscard]] double placedAt(double tS) const;  ///< interpolated; clamped to the ring's span
    /// Where the last y pass's double line peaks distinctly over the artery, within `range` of the scan's
    /// centre; empty where it does not stand out.
    [[nodiscard]] std::optional<double> distinctLine(double range) const;
    int framesAtPeak_ = 0;                  ///< final approach: frames taken at the peak
    int missedAtPeak_ = 0;                  ///< final approach: frames there without the vessel
    std::optional<double> commandAtPeakS_;  ///< final approach: when the command reached the peak
    bool heldShort_ = false;  ///< final approach: the limiter holds the setpoint short of the peak
    int recentred_ = 0;
    int realigned_ = 0;  ///< z passes run again in this intima search, where the last pass saw no intima
    bool partialSeen_ = false;
    std::array<int, 3> recent_{};       ///< the intima search's last metric values, for their median
    std::array<int, 3> recentLine_{};   ///< and their double-line scores
    std::array<double, 3> recentAt_{};  ///< and where along the scan their frames were taken
    std::size_t recentCount_ = 0;
    int bestScore_ = 0;
    double scoreFloor_ = 0.0;                 ///< the intima score off the axis (the last pass's median)
    std::array<double, 15> heldCurvature_{};  ///< the chord curvature of the frames held (a ring)
    std::size_t heldCurvatureWrites_ = 0;
    std::size_t heldFrames_ = 0;  ///< frames of the followed lumen in this hold: both rings' writes
    std::array<double, 16> heldDiameter_{};  ///< the lumen's diameter of the frames held (a ring)
    std::optional<double> holdDiameterMm_;   ///< its median over the hold's first frames
    std::array<double, 16> heldLine_{};      ///< the double line's score of the frames held (a ring)
    std::optional<double> holdLineScore_;    ///< its median over the hold's first frames
    bool stoppedOnLine_ = false;             ///< the last pass stopped on a distinct double line
    std::array<double, 26> heldDepth_{};     ///< the lumen's depth in the frames held (a ring)
    std::array<double, 26>
        heldForceN_{};             ///< and the contact force when each came (0 where none is measured)
    DepthPerForce depthPerForce_;  ///< learnt from all the hold's frames, where the robot measures a force
    /// How far the lumen's depth moved over the rings (a full ring: the median of the newest frames less that
    /// of the oldest), less what the contact force's change over them explains, mm.
    [[nodiscard]] double heldDepthShiftMm() const;
    std::array<double, 64> heldSlideMm_{};  ///< the tissue's slide along the array, frame to frame (a ring)
    std::array<double, 64> heldSlideS_{};   ///< and when each of those frames was taken
    std::size_t heldSlides_ = 0;            ///< the ring's writes in this hold
    /// The tissue's slide along the array over the hold's frames of the last second, mm.
    [[nodiscard]] double heldSlideMm(double nowS) const;
    int lowFrames_ = 0;
    int lostFrames_ = 0;
    std::optional<double> firstHoldS_;
    std::vector<Transition> transitions_;
};

}  // namespace sonopilot::sequence
