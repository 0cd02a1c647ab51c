#include "sonopilot/sequence/probe_sequence.hpp"
#include "pose_steps.hpp"

#include <algorithm>
#include <cmath>
#include <cstdarg>
#include <cstdio>

#include "sonopilot/core/errors.hpp"
#include "sonopilot/core/log.hpp"
#include "sonopilot/motion/kinematics.hpp"

namespace sonopilot::sequence {
namespace {

using detail::translated;

constexpr log::Category kLog{"sequence"};
constexpr std::size_t kMaxTransitions = 1024;
constexpr double kArrivedMm = 0.02;     // a move has arrived
constexpr double kMaxReliefMm = 10.0;   // the force guard backs off at most this far
constexpr double kReliefRelease = 0.8;  // and gives it back below this fraction of the press limit
constexpr double kArrivedRad = 0.0005;
constexpr double kFollowGain = 0.3;  // each frame's followed band moves the followed depth by this fraction
// The breath follow: a breath lifts the neck 1-3 mm over 3-6 s (some 3 mm/s at most); faster than that is not
// the breath. It goes no further than a deep breath, and gives itself back at this speed elsewhere.
constexpr double kBreathSpeedMmS = 5.0;
constexpr double kMaxBreathMm = 5.0;
constexpr double kBreathReturnMmS = 2.0;

}  // namespace

const char* stateName(State state) noexcept {
    switch (state) {
        case State::Idle:
            return "idle";
        case State::Contact:
            return "contact";
        case State::SurfacePath:
            return "surface_path";
        case State::CcaSearch:
            return "cca_search";
        case State::IjvTest:
            return "ijv_test";
        case State::IntimaSearch:
            return "intima_search";
        case State::Holding:
            return "holding";
        case State::Paused:
            return "paused";
        case State::Manual:
            return "manual";
        case State::Retracting:
            return "retracting";
        case State::Stopped:
            return "stopped";
        case State::Faulted:
            return "faulted";
    }
    return "?";
}

bool readsIntima(State state) noexcept {
    switch (state) {
        case State::Contact:
        case State::SurfacePath:
        case State::CcaSearch:
        case State::IjvTest:
            return false;
        default:
            return true;
    }
}

bool readsTissueSlide(State state) noexcept {
    return state == State::Holding;
}

ProbeSequence::ProbeSequence(SequenceParams params) : params_(params) {
    transitions_.reserve(kMaxTransitions);
}

const char* ProbeSequence::lastReason() const noexcept {
    return transitions_.empty() ? "" : transitions_.back().reason.data();
}

void ProbeSequence::enter(State next, double tS, const char* format, ...) {
    Transition t{.from = state_, .to = next, .tS = tS};
    va_list args;
    va_start(args, format);
    std::vsnprintf(t.reason.data(), t.reason.size(), format, args);
    va_end(args);
    kLog.log(next == State::Faulted ? log::Level::Error : log::Level::Info, "%s -> %s at %.2f s: %s",
             stateName(state_), stateName(next), tS - startS_, t.reason.data());
    if (transitions_.size() < kMaxTransitions) {
        transitions_.push_back(t);
    }
    state_ = next;
    stateS_ = tS;
    phase_ = Phase::None;
    anchor_ = cmd_;
    travelMm_ = 0.0;
}

void ProbeSequence::retractFor(double tS, const char* format, ...) {
    std::array<char, sizeof(Transition::reason) - 16> why{};
    va_list args;
    va_start(args, format);
    std::vsnprintf(why.data(), why.size(), format, args);
    va_end(args);
    afterRetract_ = State::Faulted;
    enter(State::Retracting, tS, "%s; retracting", why.data());
}

void ProbeSequence::start(double tS) {
    if (state_ != State::Idle && state_ != State::Stopped && state_ != State::Faulted) {
        return;  // already running
    }
    startS_ = tS;
    lastS_ = tS;
    lastUsableS_ = tS;
    skin_.reset();
    path_.clear();
    pathDropMm_ = 0.0;
    tiltRad_ = 0.0;
    reliefMm_ = 0.0;
    ijvRejections_ = 0;
    ijvSinceCca_ = 0;
    exclusionCount_ = 0;
    leastCompressed_.reset();
    fallbackTaken_ = false;
    toLeastCompressed_ = false;
    followDepthMm_.reset();
    avoidDepthMm_.reset();
    bestScore_ = 0;
    firstHoldS_.reset();
    newest_.reset();
    transitions_.clear();
    // The state stays; the next cycle takes the robot's setpoint as the first pose and starts
    // (startPending_).
    pausedFrom_ = State::Idle;
    yawIndex_ = 0;
    yawRad_ = 0.0;
    scanBack_ = false;
    stateS_ = tS;
    startPending_ = true;
}

void ProbeSequence::stop(double tS) {
    if (state_ == State::Idle || state_ == State::Stopped || state_ == State::Faulted ||
        state_ == State::Retracting) {
        return;
    }
    afterRetract_ = State::Stopped;
    enter(State::Retracting, tS, "operator pressed Stop");
}

void ProbeSequence::pause(double tS) {
    if (state_ == State::Idle || state_ == State::Stopped || state_ == State::Faulted ||
        state_ == State::Paused || state_ == State::Retracting || state_ == State::Manual) {
        return;
    }
    pausedFrom_ = state_;
    pausedPhase_ = phase_;
    pausedAtS_ = tS;
    const double entered = stateS_;
    const Eigen::Isometry3d anchor = anchor_;
    const double travel = travelMm_;
    enter(State::Paused, tS, "operator pressed Pause in %s", stateName(pausedFrom_));
    pausedStateS_ = entered;
    pausedAnchor_ = anchor;
    pausedTravel_ = travel;
}

void ProbeSequence::resume(double tS) {
    if (state_ != State::Paused) {
        return;
    }
    const State back = pausedFrom_;
    enter(back, tS, "operator resumed after %.1f s", tS - pausedAtS_);
    // Back where it was: the same phase, the state's clock and the budget shifted by the pause.
    phase_ = pausedPhase_;
    stateS_ = pausedStateS_ + (tS - pausedAtS_);
    startS_ += tS - pausedAtS_;
    anchor_ = pausedAnchor_;
    travelMm_ = pausedTravel_;
    lastUsableS_ = tS;
}

bool ProbeSequence::moveToward(const Eigen::Isometry3d& goal, double mmPerS, double radPerS) {
    motion::Twist step = motion::twistBetween(cmd_, goal);
    const double mm = step.head<3>().norm();
    const double rad = step.tail<3>().norm();
    const double maxMm = mmPerS * dtS_;
    const double maxRad = radPerS * dtS_;
    const double scale = std::min({1.0, mm > maxMm ? maxMm / mm : 1.0, rad > maxRad ? maxRad / rad : 1.0});
    step *= scale;
    cmd_ = motion::applyTwist(cmd_, step);
    return mm * (1.0 - scale) < kArrivedMm && rad * (1.0 - scale) < kArrivedRad;
}

void ProbeSequence::onContactFound(double tS, SequenceOutput& out) {
    // The skin is where the probe was when the frame that showed contact was taken: the command has moved on
    // by the approach speed times the frame's age since.
    const double ageS = image_ ? std::max(0.0, tS - image_->frameS) : 0.0;
    const double backMm = std::min(travelMm_, params_.approachSpeedMmS * ageS);
    cmd_ = translated(cmd_, {0.0, 0.0, -backMm});
    skin_ = motion::SkinContact{.pointMm = cmd_.translation(), .outwardNormal = -cmd_.linear().col(2)};
    out.skinContact = skin_;
}

SequenceOutput ProbeSequence::cycle(const SequenceInput& in) {
    SequenceOutput out;
    dtS_ = std::clamp(in.tS - lastS_, 0.0, 0.02);
    lastS_ = in.tS;
    // Only results younger than the configured age, each once.
    image_.reset();
    if (in.image && in.image->frameIndex != lastFrame_ && in.tS - in.image->frameS <= params_.maxResultAgeS) {
        lastFrame_ = in.image->frameIndex;
        if (in.image->ok) {
            image_ = in.image;
            newest_ = in.image;
            lastUsableS_ = in.tS;
            // The followed vessel moves with the press and the breath: track its depth. Across the artery
            // (the intima search) and in the hold, only from frames that show it: with the artery out of
            // the plane, the band nearest its depth is another (a vessel's edge, a dark layer below), and
            // following that one drifted the depth millimetres off, so that the artery, back in the plane,
            // was no longer the one followed and the hold lost at once.
            const bool across = state_ == State::IntimaSearch || state_ == State::Holding;
            if (followDepthMm_ && image_->followedDiameterMm && (image_->followedIsVessel || !across)) {
                *followDepthMm_ += kFollowGain * (image_->followedDepthMm - *followDepthMm_);
            }
        }
    }
    if (startPending_) {
        startPending_ = false;
        if (!in.robotReady) {
            enter(State::Faulted, in.tS, "Start refused: the robot is not enabled");
            return out;
        }
        cmd_ = in.setpoint;
        breathMm_ = 0.0;
        imagingDepthMm_.reset();
        rejectionsAtStart_ = in.limiterRejections;
        enter(State::Contact, in.tS, "operator pressed Start");
    }
    const bool active = state_ != State::Idle && state_ != State::Stopped && state_ != State::Faulted;
    if (!active) {
        return out;
    }
    // Faults first: the drives stopped themselves, the limiter refused a command, the image stream died.
    if (in.robotFaulted || !in.robotReady) {
        if (state_ != State::Manual) {
            enter(State::Faulted, in.tS, "the robot stopped (%s)",
                  in.robotFaulted ? "drive fault" : "not enabled");
            out.quickStop = true;
            return out;
        }
    }
    if (in.limiterRejections > rejectionsAtStart_ && state_ != State::Retracting && state_ != State::Manual) {
        rejectionsAtStart_ = in.limiterRejections;
        retractFor(in.tS, "the safety limiter rejected a command");
    }
    if (state_ != State::Manual && state_ != State::Paused && in.tS - lastUsableS_ > params_.streamTimeoutS) {
        if (state_ == State::Retracting) {
            lastUsableS_ = in.tS;  // retracting needs no image
        } else {
            retractFor(in.tS, "no usable B-mode frame for %.2f s (stream lost or corrupt)",
                       in.tS - lastUsableS_);
        }
    }
    // The joystick takes over at once; handing back resumes at the step that fits the image.
    if (in.manual && state_ != State::Manual) {
        enter(State::Manual, in.tS, "joystick took over in %s", stateName(state_));
    }
    if (state_ == State::Manual) {
        cmd_ = in.setpoint;
        breathMm_ = 0.0;
        breathForceN_.reset();
        if (!in.manual) {
            resumeFromImage(in.tS);
        }
        return out;  // nothing commanded while the operator drives
    }
    // Timeouts.
    const bool timed = state_ != State::Holding && state_ != State::Paused && state_ != State::Retracting;
    if (timed && in.tS - stateS_ > params_.stateTimeoutS) {
        if (state_ == State::IntimaSearch) {
            // The vessel under the probe shows no intima to stop on (a vein the IJV test let through, an
            // artery too deep or too small to score): the CCA search goes on, within the time budget. (Our
            // choice.)
            beginCcaSearch(in.tS, false, "intima search timed out");
        } else {
            retractFor(in.tS, "%s timed out after %.0f s", stateName(state_), params_.stateTimeoutS);
        }
    } else if (timed && !firstHoldS_ && in.tS - startS_ > params_.timeBudgetS) {
        retractFor(in.tS, "no hold within the %.0f s time budget", params_.timeBudgetS);
    }

    switch (state_) {
        case State::Contact:
            runContact(in, out);
            break;
        case State::SurfacePath:
            runSurfacePath(in, out);
            break;
        case State::CcaSearch:
            runCcaSearch(in);
            break;
        case State::IjvTest:
            runIjvTest(in);
            break;
        case State::IntimaSearch:
            runIntimaSearch(in);
            break;
        case State::Holding:
            runHolding(in);
            break;
        case State::Retracting:
            runRetract(in);
            break;
        default:
            break;
    }
    if (skinOut_) {
        out.skinContact = skinOut_;
        skinOut_.reset();
    }
    if (state_ == State::Faulted || state_ == State::Stopped) {
        return out;
    }
    // Force guard: while the contact force is over the press limit (the patient breathing or moving into the
    // probe), back off along the beam; give the relief back slowly once the force is well under it.
    if (in.forceN) {
        const double step = params_.approachSpeedMmS * dtS_;
        if (*in.forceN > params_.maxPressForceN) {
            if (reliefMm_ == 0.0) {
                kLog.log(log::Level::Warn, "contact force %.1f N over %.1f N: backing off", *in.forceN,
                         params_.maxPressForceN);
            }
            reliefMm_ = std::min(reliefMm_ + step, kMaxReliefMm);
        } else if (*in.forceN < kReliefRelease * params_.maxPressForceN) {
            reliefMm_ = std::max(0.0, reliefMm_ - 0.5 * step);
        }
    }
    out.target = reliefMm_ > 0.0 ? translated(cmd_, {0.0, 0.0, -reliefMm_}) : cmd_;
    followBreath(in);
    if (anterior_ && breathMm_ != 0.0) {
        out.target->pretranslate(breathMm_ * *anterior_);
    }
    return out;
}

void ProbeSequence::setPatientAnterior(const Eigen::Vector3d& zInBase) {
    if (!zInBase.allFinite() || zInBase.norm() < 1e-9) {
        throw UsageError("the patient's anterior must be a finite, non-zero direction");
    }
    anterior_ = zInBase.normalized();
}

// Our addition (the seed paper holds the pose still). A breath lifts the neck along the patient's anterior;
// with the probe tilted on the side of the neck, a quarter to a half of the lift crosses the image plane, and
// a 2 mm breath moves the plane 0.5-1 mm across the artery. Holding the contact force where it was moves the
// probe with the skin; along the anterior, the plane moves with the artery too.
void ProbeSequence::followBreath(const SequenceInput& in) {
    const bool follow = anterior_ && in.forceN && params_.breathFollowGainMmSPerN > 0.0 &&
                        (state_ == State::IntimaSearch || state_ == State::Holding);
    // The IJV test measures and presses where the follow left the probe: no move while it measures.
    const bool keep = state_ == State::IjvTest || state_ == State::Paused;
    if (!follow) {
        breathForceN_.reset();
        if (!keep) {
            const double step = kBreathReturnMmS * dtS_;
            breathMm_ = breathMm_ > 0.0 ? std::max(0.0, breathMm_ - step) : std::min(0.0, breathMm_ + step);
        }
        return;
    }
    if (!breathForceN_) {
        breathForceN_ = *in.forceN;
    }
    const double rate = std::clamp(params_.breathFollowGainMmSPerN * (*in.forceN - *breathForceN_),
                                   -kBreathSpeedMmS, kBreathSpeedMmS);
    breathMm_ = std::clamp(breathMm_ + rate * dtS_, -kMaxBreathMm, kMaxBreathMm);
}

Eigen::Isometry3d ProbeSequence::withoutBreath(const Eigen::Isometry3d& setpoint) const {
    Eigen::Isometry3d p = setpoint;
    if (anterior_) {
        p.pretranslate(-breathMm_ * *anterior_);
    }
    return p;
}

}  // namespace sonopilot::sequence
