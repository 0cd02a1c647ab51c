// The states of the probe sequence, one function each; the state machine's frame (transitions, faults,
// operator commands, timeouts) is in probe_sequence.cpp.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>

#include "pose_steps.hpp"
#include "sonopilot/core/log.hpp"
#include "sonopilot/sequence/probe_sequence.hpp"

namespace sonopilot::sequence {
namespace {

using detail::rotated;
using detail::translated;

constexpr log::Category kLog{"sequence"};

constexpr double kDeg = 3.14159265358979323846 / 180.0;
// The IJV test compares median diameters over about a heartbeat each (at 20 frames/s), before and under the
// press: the artery's pulse (5-10% of its diameter) would otherwise weigh like its compression.
constexpr int kDiameterFrames = 16;        // frames whose median diameter the IJV test compares
constexpr double kBandOfCrossedMin = 0.6;  // IJV test on the band: its width against the vessel crossed
constexpr double kBandOfCrossedMax = 1.2;
constexpr int kPressedFrames = 18;         // frames looked at under the press
constexpr double kSettleS = 0.3;           // after the press, before measuring
constexpr double kMaxLiftMm = 5.0;         // IJV test: the lift to a light touch goes no further
constexpr double kTurnRadS = 10.0 * kDeg;  // rotation speed of moves that are not scans
constexpr int kIntimaPasses = 3;           // y (onto the axis), z (alignment), y again (the intima)
constexpr double kOnAxisMm = 0.3;          // y: the window about the lumen's widest where the score decides
constexpr double kAlignBeyond = 2.0;       // z: the alignment is looked for this many ranges either side
constexpr double kScoreWindowRad = 0.75 * kDeg;  // z: the score is averaged this far either side
constexpr double kClearScoreRatio = 1.2;  // z: a score peak this far above the turn's median is the intima
constexpr double kScoreNearMm = 0.75;     // y: the best score is taken this close to the peak
// y, last pass: a clear score peak this close to the lumen's widest says the intima shows there (the widest
// is blunt: at 1.25 mm off the axis of a 7 mm lumen the chord is still 93% of it); where none does, the z
// pass runs again. The stop went to that peak when this window was chosen (hard 60: 28 -> 31 held with 1.25
// mm against 0.75, 30 with 1 and 2 mm); it now stays on the widest, short of a distinct double line.
constexpr double kLastPassScoreNearMm = 1.25;
constexpr double kScoreWindowMm = 0.15;  // y, last pass: the score is averaged this far either side
// y, last pass: a double-line peak this far above its median over the artery, and at least this share of
// the intima score's peak, is the specular intima-media pair, which shows only on the axis. Over the last
// passes before the first holds of the hard 120 (the test's draw), 56 were this distinct, 53 of them within
// 0.5 mm of the axis; at twice the median, 65 and 57; at a tenth of the score, 77 and 61.
constexpr double kDistinctLineRatio = 3.0;
constexpr double kDistinctLineShare = 0.25;
constexpr double kArrivedAlongMm = 0.05;         // y: the setpoint is at the peak this close to it
constexpr double kArrivedAboutRad = 0.1 * kDeg;  // z: likewise
constexpr double kNearSkinMm = 4.0;  // surface path: the last part of each step down is at approach speed
constexpr int kPeakFrames = 20;      // y, last pass: frames at the peak (a heartbeat) that may show the 80%
constexpr int kMissedAtPeakFrames = 2 * kPeakFrames;  // y, last pass: or frames there without the vessel
// y, z: the setpoint held this long short of the commanded peak (by the limiter) stops where it is
constexpr double kSettleAtPeakS = 1.0;
constexpr int kCrossLostFrames = 3;   // CCA search: the found vessel is crossed when gone this many frames
constexpr double kMaxCrossMm = 15.0;  // or after this far across it
constexpr int kMaxRecentres = 2;
constexpr int kMinFollowedFrames = 5;  // intima search: a scan that shows the artery on fewer has lost it
// y, last pass: where it shows no clear intima, the z pass and this one run once more (our addition: the
// paper has one of each). On the hard cohort the z pass often ended 2-3 degrees off under breathing, and the
// last pass then stopped on the lumen's widest alone, a millimetre and more off the axis (hard 60: 31 -> 34
// held, hard 61-120: 9 -> 17, default 100: 93 -> 94).
constexpr int kMaxRealigns = 1;
constexpr std::size_t kMinHeldCurvatures = 5;  // hold: frames of chord curvature that judge the alignment
// hold: aligned while the curvature's median stays above -4 k sin^2(3 deg) (k, see LumenProfile)
constexpr double kAlignedCurvature = 4.0 * 0.75 * 0.0523 * 0.0523;
// intima search: misaligned where it is below -4 k sin^2(6 deg); the aligned chord's own curvature is mostly
// within 0.005 of zero on the hard cohort (a 2-degree turn's worth)
constexpr double kMisalignedCurvature = 4.0 * 0.75 * 0.1045 * 0.1045;
constexpr double kMinScoreRise = 0.1;  // hold: the peak must stand this far above the floor to use it
// hold: the lumen's median diameter over a heartbeat below this fraction of the hold's first: the plane has
// left the axis (to 85% about 0.53 radii off it: 2.4 mm for a 9 mm lumen, 1.9 mm for a 7 mm one)
constexpr double kNarrowedFraction = 0.85;
// hold on a distinct double line: its median score over a heartbeat below this fraction of the hold's first
// says the plane has left the axis, where score and chord need not show it (hard0030 of the hard 120's test
// draw: a swallow moved the plane 0.8 mm off, the chord widened, the score kept 90%, the line fell to a
// fifth)
constexpr double kLineFadedFraction = 1.0 / 3.0;
constexpr double kFallbackTimeS = 40.0;   // the budget left for going back to the least compressed vessel
constexpr double kSameVeinDepthMm = 2.5;  // a vessel this close in depth to a rejected vein, there, is it

LumenProfile::Sample sampleAt(double pos, const ImageFeedback& f, int score, int lineScore = 0,
                              std::optional<double> scorePos = std::nullopt) {
    return f.vessel ? LumenProfile::Sample{.pos = pos,
                                           .diameterMm = f.diameterMm,
                                           .depthMm = f.depthMm,
                                           .score = score,
                                           .lineScore = lineScore,
                                           .chordCurvature = f.chordCurvature,
                                           .scorePos = scorePos}
                    : LumenProfile::Sample{.pos = pos};
}

// The median of the first n values (n >= 1). A small insertion sort: std::sort on these few values trips
// GCC 12's -Warray-bounds (a false positive) under the sanitizer build's optimisation.
template <typename T, std::size_t N>
T median(std::array<T, N> v, std::size_t n) {
    n = std::min(n, N);
    for (std::size_t i = 1; i < n; ++i) {
        for (std::size_t j = i; j > 0 && v[j] < v[j - 1]; --j) {
            std::swap(v[j], v[j - 1]);
        }
    }
    return n % 2 == 1 ? v[n / 2] : (v[n / 2 - 1] + v[n / 2]) / 2;
}

// A hold's check: the median of a full ring of the frames held below `fraction` of the first full ring's
// (`first`, taken now where it is unset).
template <std::size_t N>
bool fellBelowFirst(const std::array<double, N>& ring, std::optional<double>& first, double fraction) {
    const double now = median(ring, N);
    if (!first) {
        first = now;
    }
    return now < fraction * *first;
}

// A full ring written `writes` times: the median of its newest frames less that of its oldest.
template <std::size_t N>
double ringEndsShift(const std::array<double, N>& ring, std::size_t writes) {
    constexpr std::size_t kEnd = 6;  // frames at each end of the ring
    static_assert(N >= 2 * kEnd);
    std::array<double, kEnd> oldest{};
    std::array<double, kEnd> newest{};
    for (std::size_t i = 0; i < kEnd; ++i) {
        oldest[i] = ring[(writes + i) % N];
        newest[i] = ring[(writes + N - kEnd + i) % N];
    }
    return median(newest, kEnd) - median(oldest, kEnd);
}

// Search angles about the beam: 0, +step, -step, +2 step, -2 step, ...
double yawFor(int index, double stepDeg) {
    const int k = (index + 1) / 2;
    return (index % 2 == 1 ? 1.0 : -1.0) * k * stepDeg * kDeg;
}

}  // namespace

void ProbeSequence::setPhase(Phase phase) {
    phase_ = phase;
    recentCount_ = 0;
    framesAtPeak_ = -1;
    missedAtPeak_ = 0;
    commandAtPeakS_.reset();
    heldShort_ = false;
    phaseS_ = lastS_;
    anchor_ = cmd_;
    travelMm_ = 0.0;
}

double ProbeSequence::applyPartialContact() {
    // A dark vertical band at one end of the image: that end of the array is off the skin. Turn about the
    // elevation axis (probe y) to press it down (Fig. 5a): a gap on the left (probe -x) turns positively.
    if (!newest_ || lastS_ - newest_->frameS > params_.maxResultAgeS ||
        newest_->gapSide == ultrasound::Side::None) {
        return 0.0;
    }
    const double sign = newest_->gapSide == ultrasound::Side::Left ? 1.0 : -1.0;
    const double step = sign * params_.partialContactRateDegS * kDeg * dtS_;
    tiltRad_ += step;
    cmd_ = rotated(cmd_, Eigen::Vector3d::UnitY(), step);
    return step;
}

bool ProbeSequence::excluded(double s, double depthMm) const {
    for (int i = 0; i < exclusionCount_; ++i) {
        const Exclusion& e = exclusions_[static_cast<std::size_t>(i)];
        const double marginS = params_.ijvExclusionMm / path_.mmPerUnit(s);
        if (s >= e.from - marginS && s <= e.to + marginS &&
            std::abs(depthMm - e.depthMm) < kSameVeinDepthMm) {
            return true;
        }
    }
    return false;
}

void ProbeSequence::restartPath(const Eigen::Isometry3d& first) {
    path_.clear();
    path_.add(first);
    pathDropMm_ = 0.0;
    lostAtS_.reset();
}

Eigen::Isometry3d ProbeSequence::pathPose(double s) const {
    const Eigen::Isometry3d pressed =
        translated(path_.continued(s), {0.0, 0.0, params_.scanIndentationMm + pathDropMm_});
    return rotated(rotated(pressed, Eigen::Vector3d::UnitZ(), yawRad_), Eigen::Vector3d::UnitY(), tiltRad_);
}

bool ProbeSequence::touchedSkin(const SequenceInput& in) const {
    // The image says so (eq. 4, or tissue in view), as in the paper; or, where the robot measures a force,
    // the force does: a dim image (low gain, deep tissue) may never show contact while the probe presses on.
    return (image_ && (image_->contactEvent || image_->tissueVisible)) ||
           (in.forceN && *in.forceN >= params_.contactForceN);
}

void ProbeSequence::runContact(const SequenceInput& in, SequenceOutput& out) {
    if (phase_ == Phase::None || phase_ == Phase::Down) {
        phase_ = Phase::Down;
        const double step = params_.approachSpeedMmS * dtS_;
        cmd_ = translated(cmd_, {0.0, 0.0, step});
        travelMm_ += step;
        if (touchedSkin(in)) {
            const double travelled = travelMm_;
            onContactFound(in.tS, out);
            restartPath(cmd_);
            setPhase(Phase::Press);
            contactTravelMm_ = travelled;
        } else if (travelMm_ > params_.maxContactTravelMm) {
            retractFor(in.tS, "no skin contact within %.0f mm", params_.maxContactTravelMm);
        }
        return;
    }
    applyPartialContact();
    if (moveToward(translated(anchor_, {0.0, 0.0, params_.scanIndentationMm}), params_.approachSpeedMmS,
                   kTurnRadS)) {
        enter(State::SurfacePath, in.tS, "skin contact after %.1f mm", contactTravelMm_);
        setPhase(Phase::Up);
    }
}

void ProbeSequence::runSurfacePath(const SequenceInput& in, SequenceOutput& out) {
    const Eigen::Isometry3d last = path_.at(path_.end());
    switch (phase_) {
        case Phase::None:
        case Phase::Up:
            phase_ = Phase::Up;
            if (moveToward(translated(last, {0.0, 0.0, -params_.surfaceUpMm}), params_.moveSpeedMmS,
                           kTurnRadS)) {
                setPhase(Phase::Forward);
            }
            break;
        case Phase::Forward:
            if (moveToward(translated(anchor_, {0.0, params_.forwardSign * params_.surfaceForwardMm, 0.0}),
                           params_.moveSpeedMmS, kTurnRadS)) {
                setPhase(Phase::Down);
            }
            break;
        case Phase::Down: {
            // Down at the moving speed to a few millimetres above where the skin was at the last point (the
            // neck is a near-straight cylinder along the path), then at the approach speed until contact.
            const bool farAbove = travelMm_ < params_.surfaceUpMm - kNearSkinMm;
            const double step = (farAbove ? params_.moveSpeedMmS : params_.approachSpeedMmS) * dtS_;
            cmd_ = translated(cmd_, {0.0, 0.0, step});
            travelMm_ += step;
            if (touchedSkin(in)) {
                onContactFound(in.tS, out);
                // d: how far down the skin was from the top of the step; e = k (d - b) about probe x,
                // signed so that the beam turns to the surface's new normal.
                const double d = std::max(
                    0.0, travelMm_ - params_.approachSpeedMmS * std::max(0.0, in.tS - image_->frameS));
                surfaceTurnRad_ =
                    params_.forwardSign * params_.surfaceGainRadPerMm * (d - params_.surfaceUpMm);
                setPhase(Phase::Rotate);
                surfaceGoal_ = rotated(cmd_, Eigen::Vector3d::UnitX(), surfaceTurnRad_);
            } else if (travelMm_ > params_.surfaceUpMm + params_.maxContactTravelMm) {
                retractFor(in.tS, "lost the skin along the surface path");
            }
            break;
        }
        case Phase::Rotate:
            if (moveToward(surfaceGoal_, params_.moveSpeedMmS, kTurnRadS)) {
                path_.add(cmd_);
                if (path_.size() >= params_.surfaceSteps + 1) {
                    pathS_ = path_.end();
                    scanDirection_ = -1.0;
                    yawIndex_ = 0;
                    anglesTried_ = 0;
                    beginCcaSearch(in.tS, false);
                } else {
                    setPhase(Phase::Up);
                }
            }
            break;
        default:
            break;
    }
}

void ProbeSequence::beginCcaSearch(double tS, bool nextAngle, const char* why) {
    // A partial CCA (a wide locus of a small dark zone) seen along the path says the artery crosses it at an
    // angle: the reason for the next angle says so.
    const bool partial = nextAngle && partialSeen_;
    partialSeen_ = false;
    bool again = false;  // the same angle once more, with the deeper image
    if (nextAngle) {
        scanBack_ = false;
        scanDirection_ = -scanDirection_;  // scan back along the path
        // A search angle without the CCA: the artery may lie at the bottom of the preset's depth or below
        // it (the far wall of an 8 mm artery 37 mm deep is outside a 40 mm image), or its far wall in the
        // noise (the analysis then steps the frequency down for the deep image). So the image goes deeper, at
        // coarser pixels, and the angle that found nothing is scanned once more before the next: the probe
        // was set roughly along the artery, and the angles after it cross the artery at 10 degrees or more.
        // (Our addition: the paper's image is fixed.)
        if (params_.deepSearchDepthMm > 0.0) {
            again = !imagingDepthMm_;
            imagingDepthMm_ = params_.deepSearchDepthMm;
        }
        if (!again) {
            ++yawIndex_;
        }
    }
    if (!again && ++anglesTried_ > params_.maxSearchAngles) {
        std::array<char, 64> reason{};
        std::snprintf(reason.data(), reason.size(), "no clear CCA section at %d search angles",
                      params_.maxSearchAngles);
        if (leastCompressed_ && !fallbackTaken_) {
            returnToLeastCompressed(tS, reason.data());
        } else {
            retractFor(tS, "%s", reason.data());
        }
        return;
    }
    yawRad_ = yawFor(yawIndex_, params_.yawStepDeg);
    ++scanEpoch_;
    followDepthMm_.reset();
    const char* partialNote = partial ? "; a partial CCA was seen: artery and probe not parallel" : "";
    if (again) {
        enter(State::CcaSearch, tS, "%s%sscanning the path again at %+.0f deg with the image %.0f mm deep%s",
              why ? why : "", why ? "; " : "", yawRad_ / kDeg, *imagingDepthMm_, partialNote);
    } else {
        enter(State::CcaSearch, tS, "%s%sscanning the path at %+.0f deg (angle %d of %d)%s", why ? why : "",
              why ? "; " : "", yawRad_ / kDeg, anglesTried_, params_.maxSearchAngles, partialNote);
    }
    setPhase(Phase::ToStart);
}

void ProbeSequence::rememberIfLeastCompressed(int exclusion) {
    const double change = std::abs(ijvChange_);
    if (params_.ijvFallbackMaxChange > 0.0 && change < params_.ijvFallbackMaxChange &&
        (!leastCompressed_ || change < leastCompressed_->change)) {
        leastCompressed_ = LeastCompressed{.s = pathS_,
                                           .yawRad = yawRad_,
                                           .depthMm = followDepthMm_.value_or(crossDepthMm_),
                                           .change = change,
                                           .exclusion = exclusion};
    }
}

void ProbeSequence::returnToLeastCompressed(double tS, const char* why) {
    // No CCA at any search angle, and a vessel not taken for the CCA (rejected as the IJV, or measured on its
    // band) changed by less than ijv_fallback_max_change under the press: back to the one that changed least,
    // at its angle and where it was pressed, and on to the intima search as the CCA (its own checks, and the
    // hold's, judge it from there). The IJV collapses under the 7 mm press (it halves under 2-5 mm); an
    // artery pressed a millimetre or more off its axis narrows by the skin's slide as the face goes down, the
    // chord falling on its steep side: on the hard 120's test draw the arteries rejected so changed by
    // 20-26%, the veins by 21% and more (nearly all by 32% or more), and hard0015, 0016 and 0104 retracted
    // after rejecting their artery. A band that kept its width is mostly the artery (above). Once per Start;
    // retracting there instead gave up with the artery found. Also once the time budget is nearly spent in
    // the search (kFallbackTimeS left, about an intima search), where the angles would not be used up in
    // time (hard0104: its artery rejected at 26%, the budget spent at the fourth angle). (Ours.)
    fallbackTaken_ = true;
    const LeastCompressed c = *leastCompressed_;
    if (c.exclusion >= 0 && c.exclusion < exclusionCount_) {
        exclusions_[static_cast<std::size_t>(c.exclusion)] =
            exclusions_[static_cast<std::size_t>(--exclusionCount_)];
    }
    avoidDepthMm_.reset();
    yawRad_ = c.yawRad;
    pathS_ = c.s;
    lostAtS_.reset();
    followDepthMm_ = c.depthMm;
    toLeastCompressed_ = true;
    ++scanEpoch_;
    enter(State::CcaSearch, tS, "%s: to the least compressed vessel (%.0f%%), %.1f mm deep at %+.0f deg", why,
          100.0 * c.change, c.depthMm, c.yawRad / kDeg);
    setPhase(Phase::ToStart);
}

void ProbeSequence::runCcaSearch(const SequenceInput& in) {
    applyPartialContact();
    // Off the skin on the recorded path: the neck moved away from it since (a head turn dropped hard0009's
    // by 1-2 mm, and its scans ran in air, the image black, the vessels found lost in the IJV test nine
    // times). Where the robot measures a force and it reads none, the path is lowered along the beam at the
    // approach speed until the skin pushes back, by max_path_drop_mm at most. The image alone does not say
    // so: the deep search's 50 mm image shows too little tissue for the contact check. (Ours.)
    if (phase_ != Phase::ToStart && phase_ != Phase::None && in.forceN &&
        *in.forceN < params_.noContactForceN && pathDropMm_ < params_.maxPathDropMm) {
        if (pathDropMm_ == 0.0) {
            kLog.log(log::Level::Info, "CCA search: no contact force on the path (%.2f N); lowering it",
                     *in.forceN);
        }
        pathDropMm_ = std::min(params_.maxPathDropMm, pathDropMm_ + params_.approachSpeedMmS * dtS_);
    }
    // The budget counts to the first hold only (as its timeout does): after a hold the artery is known.
    const double budgetLeftS = params_.timeBudgetS - (in.tS - startS_);
    if (leastCompressed_ && !fallbackTaken_ && !firstHoldS_ &&
        (phase_ == Phase::Sweep || phase_ == Phase::ToStart) && budgetLeftS < kFallbackTimeS) {
        std::array<char, 64> reason{};
        std::snprintf(reason.data(), reason.size(), "%.0f s of the time budget left", budgetLeftS);
        returnToLeastCompressed(in.tS, reason.data());
        return;
    }
    if (phase_ == Phase::ToStart || phase_ == Phase::None) {
        if (moveToward(pathPose(pathS_), params_.moveSpeedMmS, kTurnRadS)) {
            if (toLeastCompressed_) {
                toLeastCompressed_ = false;
                ijvSinceCca_ = 0;
                beginIntimaSearch(in.tS);
                return;
            }
            setPhase(Phase::Sweep);
        }
        return;
    }
    if (phase_ == Phase::Return) {
        // Back to the found vessel's widest, where the IJV test presses.
        const double step = params_.scanSpeedMmS * dtS_ / path_.mmPerUnit(pathS_);
        pathS_ =
            std::abs(peakAt_ - pathS_) <= step ? peakAt_ : pathS_ + std::copysign(step, peakAt_ - pathS_);
        if (moveToward(pathPose(pathS_), 2.0 * params_.scanSpeedMmS, kTurnRadS) && pathS_ == peakAt_) {
            diameterCount_ = 0;
            unconfirmedCount_ = 0;
            byBand_ = false;
            framesSeen_ = 0;
            // The IJV test judges the vessel crossed, and the analysis follows it from here: at the depth
            // the crossing saw it, not the newest frame's, which may show a vein stacked over it.
            followDepthMm_ = crossDepthMm_;
            enter(State::IjvTest, in.tS,
                  "clear longitudinal section, diameter %.1f mm at its widest, %.1f mm along the path",
                  crossDiameterMm_, pathS_ * path_.mmPerUnit(pathS_));
            setPhase(Phase::Lift);
        }
        return;
    }
    // The artery lost, the neck may have carried it past the path's ends (hard0001 on the hard 120's third
    // draw: a head turn took it 4.7 mm round, 7.6 mm from the end the path ran to, the plane at that end
    // still 3.8 mm from the axis). The search then reaches lost_search_reach_mm either side of where the
    // artery was, past the ends along their tangents where needed; only there, as the scans past them cost
    // the time budget (scanning 10 mm past both ends ran hard0020 and hard0092 of the test's draw out of
    // it). (Ours.)
    // Every search also scans path_overscan_mm past the path's end, its last point, the one nearest the
    // midline: the four points span 22.5 mm forward from where the probe started, 10-20 mm lateral to the
    // artery, and the forward steps travel less than that along the skin where the probe tilts. An artery
    // just past the end was crossed only at its edge (hard0108: the end 1.8 mm from the axis, a clear section
    // on five frames as a sweep turned there, no widest, retracted on three draws of four). Not past the
    // start, which lies lateral to the artery by the set-up: 4 mm past both ends held 387 of the hard 120's
    // four draws against 391, the time spent there running others out of the budget; past the end alone 397.
    // (Ours.)
    const double reachMm = lostAtS_ ? params_.lostSearchReachMm : 0.0;
    const double lostS = lostAtS_.value_or(0.0);
    const double firstS = std::min(0.0, lostS - reachMm / path_.mmPerUnit(lostS));
    const double lastS = std::max(path_.end() + params_.pathOverscanMm / path_.mmPerUnit(path_.end()),
                                  lostS + reachMm / path_.mmPerUnit(lostS));
    const double endS = scanDirection_ < 0.0 ? firstS : lastS;
    pathS_ += scanDirection_ * params_.scanSpeedMmS * dtS_ / path_.mmPerUnit(pathS_);
    pathS_ = std::clamp(pathS_, firstS, lastS);
    (void)moveToward(pathPose(pathS_), 2.0 * params_.scanSpeedMmS, kTurnRadS);
    const bool usable = image_ && in.tS - phaseS_ > params_.maxResultAgeS;
    if (phase_ == Phase::Sweep && usable) {
        if (image_->vessel && image_->clear && !excluded(pathS_, image_->depthMm)) {
            // A clear section: scan on across the vessel, recording its diameter, to press it at its widest.
            // The first clear frame is usually near the vessel's edge, where a collapsing vein's chord
            // changes least under the press. (Our addition: the paper presses where the section appeared.)
            profile_.clear();
            heldCurvatureWrites_ = 0;  // this vessel's frames alone judge the alignment
            crossFromS_ = pathS_;
            lostFrames_ = 0;
            setPhase(Phase::Across);
        } else {
            partialSeen_ = partialSeen_ || (image_->partialCca && image_->scanEpoch == scanEpoch_);
        }
    }
    if (phase_ == Phase::Across) {
        if (image_ && image_->frameS >= phaseS_) {
            // A rejected vein over or beside the vessel, shown instead of it on some frames, is no sample:
            // as a gap or a jump it would cut the vessel's run into pieces too short to place it.
            const bool vein = image_->vessel && excluded(pathS_, image_->depthMm);
            const bool seen = image_->vessel && !vein;
            if (!vein) {
                profile_.add(sampleAt(pathS_, *image_, 0));
            }
            lostFrames_ = seen ? 0 : lostFrames_ + 1;
            if (seen && image_->chordCurvature) {
                heldCurvature_[heldCurvatureWrites_++ % heldCurvature_.size()] = *image_->chordCurvature;
            }
        }
        const double crossedMm = std::abs(pathS_ - crossFromS_) * path_.mmPerUnit(pathS_);
        if (lostFrames_ >= kCrossLostFrames || crossedMm >= kMaxCrossMm || pathS_ == endS) {
            // The vessel where the section first showed; where that was only a few frames of a spurious
            // band (a leaked contour, a sliver at another depth), the one seen longest on the way across.
            const double anchor =
                profile_.extent(crossFromS_) ? crossFromS_ : profile_.longestRun().value_or(crossFromS_);
            const auto peak = profile_.peak(anchor);
            const auto extent = profile_.extent(anchor);
            // A lumen wider than any CCA is not one: the IJV (11 +- 3 mm), or the IJV and the artery cut in
            // one band where the plane passes between them. The press may not tell (a vein pressed against
            // the artery, a press stopped at its force limit): on the hard cohort three such bands
            // of 12.6-13.8 mm passed the IJV test and were held. Passed over, the search goes on along the
            // path. (Ours.)
            if (peak && extent && params_.maxCcaDiameterMm > 0.0 &&
                extent->widestMm > params_.maxCcaDiameterMm) {
                kLog.log(
                    log::Level::Info,
                    "CCA search: a lumen %.1f mm wide at its widest, %.1f mm along the path, is wider than "
                    "a CCA (%.1f mm): passed over",
                    extent->widestMm, *peak * path_.mmPerUnit(*peak), params_.maxCcaDiameterMm);
                setPhase(Phase::Sweep);
                return;
            }
            if (peak && extent) {
                peakAt_ = *peak;
                crossLoS_ = extent->from;
                crossHiS_ = extent->to;
                crossDiameterMm_ = extent->widestMm;
                crossDepthMm_ = extent->depthMm;
                setPhase(Phase::Return);
                return;
            }
            setPhase(Phase::Sweep);  // too few frames of it to place it: search on
        }
        return;
    }
    if (pathS_ == endS && scanBack_) {
        // Lost from the hold, the artery moved (a head turn carries it round the neck by millimetres), either
        // way along the path: this angle, the held one, is scanned back before the next. (Our addition.)
        scanBack_ = false;
        scanDirection_ = -scanDirection_;
        enter(State::CcaSearch, in.tS,
              "the lost CCA is not this way along the path: scanning back at %+.0f deg (angle %d of %d)",
              yawRad_ / kDeg, anglesTried_, params_.maxSearchAngles);
    } else if (pathS_ == endS) {
        // Nothing clear along the path at this angle. A wide locus of a small dark zone (a partial CCA) says
        // the artery was crossed at an angle: either way, the next search angle.
        beginCcaSearch(in.tS, true);
    }
}

void ProbeSequence::searchForLostArtery(double tS, const char* why) {
    beginCcaSearch(tS, false, why);
    scanBack_ = true;
    lostAtS_ = pathS_;
}

bool ProbeSequence::isFollowed(const ImageFeedback& f) const {
    return showsFollowedVessel(f, followDepthMm_.has_value());
}

void ProbeSequence::runIjvTest(const SequenceInput& in) {
    applyPartialContact();
    switch (phase_) {
        case Phase::Lift:
            // Pressed harder than a light touch (the skin found late, by force, under a dim image; or the
            // neck breathing up): a vein over or beside the artery is already squashed, and the press would
            // stop at its force limit with little room left. Up along the beam until the touch is light;
            // the analysis follows the vessel as it rises in the image. The press goes to its depth below the
            // recorded skin, or that far below this pose where this lies above the recorded skin.
            if (in.forceN && *in.forceN > params_.ijvLightForceN && travelMm_ < kMaxLiftMm) {
                const double step = 0.5 * params_.approachSpeedMmS * dtS_;
                cmd_ = translated(cmd_, {0.0, 0.0, -step});
                travelMm_ += step;
                break;
            }
            if (travelMm_ > 0.0) {
                kLog.log(log::Level::Info, "IJV test: lifted %.1f mm to %.1f N before measuring", travelMm_,
                         in.forceN.value_or(0.0));
            }
            setPhase(Phase::Measure);
            [[fallthrough]];  // this frame is the first measured
        case Phase::None:
        case Phase::Measure: {
            if (image_) {
                ++framesSeen_;
                if (isFollowed(*image_)) {
                    diameters_[static_cast<std::size_t>(diameterCount_++)] = image_->diameterMm;
                }
                if (followDepthMm_ && image_->followedDiameterMm && unconfirmedCount_ < kDiameterFrames) {
                    unconfirmed_[static_cast<std::size_t>(unconfirmedCount_++)] = *image_->followedDiameterMm;
                }
            }
            // The vessel the crossing found, still there at its depth but failing the analysis' checks on
            // most frames (its walls' echo flickers against the tissue's on a dim image, or a vein over it
            // takes the frame): its band, the lumen's first contour at the followed depth, is compared
            // before and under the press, and a band that narrows past the threshold rejects it as the IJV.
            // Waiting for the vessel to pass gave up on it as out of view and left it to be found and lost
            // again: 45 of the 223 IJV tests on the hard 120's test draw, 37 with the band on 16 frames or
            // more (hard0009 nine times). A band that keeps its width does not confirm the artery (below).
            // The hard 120: 366 against 359 over four draws (11 runs gained, 4 lost), the default 100 99 as
            // before. (Ours.)
            // The band must be about as wide as the vessel crossed (its widest, of the grown contour: the
            // band runs a little narrower); a sliver or a wider merged band at that depth is something else
            // (hard0047: a 1.9 mm band where an 8.8 mm vessel was crossed).
            std::optional<double> bandMm;  // the band's median, where the test measures on it
            if (diameterCount_ < kDiameterFrames && framesSeen_ >= 2 * kDiameterFrames &&
                unconfirmedCount_ >= kDiameterFrames) {
                const double band = median(unconfirmed_, static_cast<std::size_t>(unconfirmedCount_));
                if (band >= kBandOfCrossedMin * crossDiameterMm_ &&
                    band <= kBandOfCrossedMax * crossDiameterMm_) {
                    bandMm = band;
                }
            }
            if (diameterCount_ >= kDiameterFrames || bandMm) {
                byBand_ = bandMm.has_value();
                diameterBeforeMm_ =
                    bandMm ? *bandMm : median(diameters_, static_cast<std::size_t>(diameterCount_));
                if (byBand_) {
                    kLog.log(log::Level::Info,
                             "IJV test: the vessel %.1f mm deep shows on %d of %d frames; measuring its band",
                             *followDepthMm_, diameterCount_, framesSeen_);
                }
                // The skin here is the path's contact pose: the press and the limiter's indentation limit
                // count from it.
                {
                    const Eigen::Isometry3d skin =
                        translated(path_.continued(pathS_), {0.0, 0.0, pathDropMm_});
                    skin_ = motion::SkinContact{.pointMm = skin.translation(),
                                                .outwardNormal = -skin.linear().col(2)};
                    skinOut_ = skin_;
                }
                setPhase(Phase::Press);
            } else if (framesSeen_ >= 2 * kDiameterFrames) {
                followDepthMm_.reset();
                enter(State::CcaSearch, in.tS, "the vessel did not stay in view; searching on");
                setPhase(Phase::Sweep);
            }
            break;
        }
        case Phase::Press: {
            // Down until the face is ijv_press_mm below the skin (the seed paper's 7 mm press), or until the
            // contact force reaches max_press_force_n: the recorded skin can lie above the real one (the neck
            // moves, the tissue shears), and the press must not run into the limiter's force limit.
            const bool forceReached = in.forceN && *in.forceN >= params_.maxPressForceN;
            const bool pressed = moveToward(
                translated(
                    anchor_,
                    {0.0, 0.0, params_.ijvPressMm - std::max(0.0, skin_->depthMm(anchor_.translation()))}),
                params_.approachSpeedMmS, kTurnRadS);
            if (forceReached || pressed) {
                pressTop_ = anchor_;
                if (forceReached) {
                    kLog.log(log::Level::Info, "IJV press stopped at %.1f N, %.1f mm below the skin",
                             *in.forceN, skin_->depthMm(in.setpoint.translation()));
                    cmd_ = withoutBreath(in.setpoint);  // no deeper than the robot already is
                }
                setPhase(Phase::Settle);
                diameterCount_ = 0;
                unconfirmedCount_ = 0;
                framesSeen_ = 0;
            }
            break;
        }
        case Phase::Settle:
            if (image_ && in.tS - phaseS_ > kSettleS) {
                ++framesSeen_;
                if (!byBand_ && isFollowed(*image_)) {
                    diameters_[static_cast<std::size_t>(diameterCount_++)] = image_->diameterMm;
                } else {
                    // Not a vessel under the press: a collapsed vein leaves no band there, or a sliver; an
                    // artery whose wall band the flattened vein beside it darkens still leaves its lumen.
                    // (The band's diameter is the analysis' first contour, before its growth: a little
                    // smaller, so only used when no frame showed the vessel, or on every frame where the
                    // test measures on the band.)
                    unconfirmed_[static_cast<std::size_t>(unconfirmedCount_++)] =
                        followDepthMm_ ? image_->followedDiameterMm.value_or(0.0) : 0.0;
                }
            }
            if (framesSeen_ >= kPressedFrames) {
                const double after =
                    diameterCount_ >= 2 ? median(diameters_, static_cast<std::size_t>(diameterCount_))
                    : unconfirmedCount_ ? median(unconfirmed_, static_cast<std::size_t>(unconfirmedCount_))
                                        : 0.0;
                ijvChange_ = diameterBeforeMm_ > 0.0 ? (diameterBeforeMm_ - after) / diameterBeforeMm_ : 1.0;
                ijvAfterMm_ = after;
                setPhase(Phase::Release);
            }
            break;
        case Phase::Release:
            if (moveToward(pressTop_, params_.approachSpeedMmS, kTurnRadS)) {
                if (ijvChange_ > params_.ijvChangeThreshold) {
                    ++ijvRejections_;
                    ++ijvSinceCca_;
                    const int excludedAt =
                        exclusionCount_ < static_cast<int>(exclusions_.size()) ? exclusionCount_ : -1;
                    if (excludedAt >= 0) {
                        exclusions_[static_cast<std::size_t>(exclusionCount_++)] = {
                            .from = std::min(crossLoS_, crossHiS_),
                            .to = std::max(crossLoS_, crossHiS_),
                            .depthMm = followDepthMm_.value_or(crossDepthMm_)};
                    }
                    rememberIfLeastCompressed(excludedAt);
                    // The vein is avoided, and no longer followed, in the search that follows.
                    avoidDepthMm_ = followDepthMm_.value_or(crossDepthMm_);
                    followDepthMm_.reset();
                    if (ijvSinceCca_ >= params_.maxIjvAttempts) {
                        // The cap (the paper's robot got trapped pressing veins) ends this angle's search,
                        // not the sequence: the next angle crosses the neck elsewhere, and the veins found
                        // stay excluded where they were. Retracting here gave up on subjects whose search
                        // met a vein and shallow dark bands before the artery (hard0046: three, at 5-6 mm,
                        // over an artery 15 mm deep). The angles cap the whole search. (Ours.)
                        std::array<char, 64> why{};
                        std::snprintf(why.data(), why.size(), "%d compressible vessels (IJV) and no CCA",
                                      ijvSinceCca_);
                        ijvSinceCca_ = 0;
                        beginCcaSearch(in.tS, true, why.data());
                        return;
                    }
                    ++scanEpoch_;
                    enter(
                        State::CcaSearch, in.tS,
                        "IJV: diameter %.1f -> %.1f mm (%.0f%%) under the %.0f mm press; searching beyond it",
                        diameterBeforeMm_, ijvAfterMm_, 100.0 * ijvChange_, params_.ijvPressMm);
                    setPhase(Phase::Sweep);
                } else if (byBand_) {
                    // The band kept its width, but the vessel passed the analysis' checks on too few frames
                    // to take it for the artery: a vein's walls echo less than an artery's, which those
                    // checks test, and a vein the press hardly reached keeps its width too. Confirmed on
                    // the band, the default 100 held 98 (s0064 a vein, 4.7 mm off the artery), the hard 120
                    // 366 as now. Searching on, as from a vessel out of view; but it is a candidate for the
                    // least compressed vessel, which it mostly is where no CCA is found: on the hard 120's
                    // first two draws 24 of the 36 bands so kept were the artery's (the plane across it, the
                    // band at its depth), and searches retracted with it tested three or four times
                    // (hard0043: 0-5%).
                    rememberIfLeastCompressed(-1);
                    followDepthMm_.reset();
                    enter(
                        State::CcaSearch, in.tS,
                        "the vessel's band kept its width under the press (%.1f -> %.1f mm), but the vessel "
                        "showed too seldom to be taken for the CCA; searching on",
                        diameterBeforeMm_, ijvAfterMm_);
                    setPhase(Phase::Sweep);
                } else {
                    ijvSinceCca_ = 0;  // the cap is per search: after a lost hold the search starts afresh
                    beginIntimaSearch(in.tS);
                }
            }
            break;
        default:
            break;
    }
}

void ProbeSequence::beginIntimaSearch(double tS, const char* why) {
    axis_ = Axis::Y;
    recentred_ = 0;
    realigned_ = 0;
    intimaPass_ = 0;
    // Back from the hold with the array still aligned (the chord's curvature over the last frames held): the
    // artery moved across, not round (a head turn about the neck's axis, a swallow), and only the last y pass
    // is run again. (Our shortcut; the paper reruns its whole step 6.)
    const bool fromHold = state_ == State::Holding;
    const std::size_t held = std::min(heldCurvatureWrites_, heldCurvature_.size());
    const std::optional<double> curvature =
        held >= kMinHeldCurvatures ? std::optional<double>(median(heldCurvature_, held)) : std::nullopt;
    const bool aligned = fromHold && curvature && *curvature > -kAlignedCurvature;
    // Far from aligned (the chord's curvature over the frames across the artery, or held): the lumen shows
    // at every offset along part of the image, so a y pass finds no widest (hard0049, 10 degrees off: three
    // y passes put the axis at -2.2, +2.2 and -1.7 mm). The z pass first, then the last y pass. (Ours.)
    const bool misaligned = !aligned && curvature && *curvature < -kMisalignedCurvature;
    if (aligned) {
        intimaPass_ = kIntimaPasses - 1;
    } else if (misaligned) {
        intimaPass_ = 1;
        axis_ = Axis::Z;
    }
    heldCurvatureWrites_ = 0;
    centre_ = cmd_;
    sweepPos_ = 0.0;
    sweepMax_ = 0;
    intimaAttempts_ = 0;
    bestScore_ = 0;
    scoreFloor_ = 0.0;
    if (state_ == State::IjvTest) {
        enter(State::IntimaSearch, tS, "CCA: diameter %.1f -> %.1f mm (%.0f%%) under the press",
              diameterBeforeMm_, ijvAfterMm_, 100.0 * ijvChange_);
    } else if (aligned) {
        enter(State::IntimaSearch, tS, "%s; still aligned: searching across the artery only",
              why != nullptr ? why : "intima score low");
    } else if (why != nullptr) {
        enter(State::IntimaSearch, tS, "%s: searching the intima", why);
    } else {
        enter(State::IntimaSearch, tS, "searching the intima");
    }
    setPhase(Phase::ToStart);
}

double ProbeSequence::placedAt(double tS) const {
    const std::size_t n = std::min(placedWrites_, placed_.size());
    const auto entry = [&](std::size_t i) { return placed_[(placedWrites_ - n + i) % placed_.size()]; };
    if (n == 0) {
        return sweepPos_;
    }
    if (tS <= entry(0).first) {
        return entry(0).second;
    }
    for (std::size_t i = 1; i < n; ++i) {
        const auto [t1, p1] = entry(i);
        if (tS <= t1) {
            const auto [t0, p0] = entry(i - 1);
            return t1 > t0 ? p0 + (p1 - p0) * (tS - t0) / (t1 - t0) : p1;
        }
    }
    return entry(n - 1).second;
}

std::optional<double> ProbeSequence::distinctLine(double range) const {
    const auto line = profile_.scorePeak(0.0, kScoreWindowMm, 0.0, range, &LumenProfile::Sample::lineScore);
    const auto score = profile_.scorePeak(0.0, kScoreWindowMm, 0.0, range);
    if (!line || !score || line->mean <= 0.0 || line->mean < kDistinctLineRatio * line->typical ||
        line->mean < kDistinctLineShare * score->mean) {
        return std::nullopt;
    }
    return line->pos;
}

void ProbeSequence::runIntimaSearch(const SequenceInput& in) {
    const double turned = applyPartialContact();
    centre_ = rotated(centre_, Eigen::Vector3d::UnitY(), turned);
    // Three scans and returns: in y, which brings the plane onto the artery's axis; about z, which aligns the
    // array with it; in y again, for the intima. The paper has y then z, both judged by the intima score
    // alone. With the array at an angle to the artery the double line spans only part of the image, so the
    // score hardly changes across it; each scan here also fits the lumen's diameter profile (LumenProfile:
    // the chord is widest on the axis, and the mean chord widest when aligned, at any angle or offset) and
    // stops only at its peak: the first two passes at the peak alone, the last where the peak and the paper's
    // rule (80% of the best score) agree. Where the last shows no clear intima, the z pass and the last run
    // again (kMaxRealigns). The extra passes and the profile are our choices.
    const bool y = axis_ == Axis::Y;
    const double range = y ? params_.intimaRangeMm : params_.intimaRangeDeg * kDeg;
    // Where each scan, and the approach to its peak, begins. The skin sticks to the probe until its shear
    // reaches the friction limit, so where the probe turns back the image follows it by only part of its
    // travel (the seed paper's positional hysteresis): on the virtual patient over about 2.5 mm, half a y
    // scan's range. Over that part the chord's profile is stretched on the near side, which put the fit's
    // top short of the axis: the holds on the lumen's widest of the hard 120's test draw stood 0.25 mm
    // short at the median, 49 of 58 on that side. The last y scans now begin a run-up before their range and
    // record only within it; the last y scans alone, as the first only centres the others (a run-up there
    // too cost 5 s to the first hold at the median, and runs ended mid-search). A turn about z does not move
    // the face across the skin. (Ours.)
    const bool runUp = y && intimaPass_ + 1 == kIntimaPasses;
    const double start = runUp ? -(range + params_.intimaRunUpMm) : -range;
    const double speed = y ? params_.intimaSpeedMmS : params_.intimaSpeedDegS * kDeg;
    const auto poseAt = [&](double pos) {
        return y ? translated(centre_, {0.0, pos, 0.0}) : rotated(centre_, Eigen::Vector3d::UnitZ(), pos);
    };
    // Where the setpoint stands along this scan now: frames are placed by where it stood when they were
    // taken. The command runs ahead of the setpoint (the limiter's smoothing), and a result arrives a
    // frame's age after its frame: at the scan's speed, tenths of a millimetre.
    const Eigen::Isometry3d rel = centre_.inverse() * withoutBreath(in.setpoint);
    const double placedNow = y ? rel.translation().y() : std::atan2(rel.linear()(1, 0), rel.linear()(0, 0));
    placed_[placedWrites_++ % placed_.size()] = {in.tS, placedNow};
    // The intima score of a frame is the median of the phase's last three, against speckle, placed where
    // the middle one of them was taken: at the newest frame's place the scan's scores lagged by a frame
    // (0.1 mm at 2 mm/s and 20 frames/s), and the holds on a distinct double line of the hard 120's test
    // draw stood past the axis in 26 of 30 (by 0.12 mm at the median).
    int score = 0;
    int lineScore = 0;                                           // the same for the double line alone
    std::optional<double> scorePos;                              // where the median's frames were taken
    const bool frameHere = image_ && image_->frameS >= phaseS_;  // taken in this phase
    const bool fresh = frameHere && image_->vessel;
    const double at = frameHere ? placedAt(image_->frameS) : 0.0;
    if (fresh) {
        recentLine_[recentCount_ % recent_.size()] = image_->doubleLineScore;
        recentAt_[recentCount_ % recent_.size()] = at;
        recent_[recentCount_++ % recent_.size()] = image_->intimaScore;
        const std::size_t n = std::min<std::size_t>(recentCount_, recent_.size());
        score = median(recent_, n);
        lineScore = median(recentLine_, n);
        scorePos = median(recentAt_, n);
    }
    switch (phase_) {
        case Phase::None:
        case Phase::ToStart:
            sweepPos_ = std::max(start, sweepPos_ - 2.0 * speed * dtS_);
            if (moveToward(poseAt(sweepPos_), 4.0 * params_.intimaSpeedMmS, 4.0 * kTurnRadS) &&
                sweepPos_ <= start) {
                sweepMax_ = 0;
                profile_.clear();
                followedSeen_ = 0;
                followedAtSum_ = 0.0;
                setPhase(Phase::Sweep);
            }
            break;
        case Phase::Sweep: {
            sweepPos_ = std::min(range, sweepPos_ + speed * dtS_);
            (void)moveToward(poseAt(sweepPos_), 4.0 * params_.intimaSpeedMmS, 4.0 * kTurnRadS);
            // Following the artery, a frame that shows another lumen, or none (its walls failed a check
            // on that frame: "walls not parallel" on one in five or six of a deep artery's, hard0107), is
            // left out of the profile rather than ending the artery's run there. Runs cut into pieces of
            // fewer than five frames placed no peak and the scan was run again, to the same end (hard0043:
            // a deeper band shown on two frames in five, five z passes in a row, 20 s; on the hard 120's
            // test draw 17 subjects ran a y pass, and 11 a z pass, that placed none). The run still ends
            // where the diameter or the depth jumps. (Ours.)
            if (frameHere && (!runUp || at >= -range) && (!followDepthMm_ || isFollowed(*image_))) {
                profile_.add(sampleAt(at, *image_, score, lineScore, scorePos));
                if (isFollowed(*image_)) {
                    ++followedSeen_;
                    followedAtSum_ += at;
                }
            }
            if (sweepPos_ < range) {
                break;
            }
            // The vessel followed is the one at the scan's centre, where the last pass left it. In y the
            // lumen's widest is the axis; about z the chord's curvature along the image places the alignment
            // (see LumenProfile), even beyond the turn's range (then it is scanned again about there).
            std::optional<double> peak =
                y ? profile_.peak(0.0) : profile_.alignment(0.0, kAlignBeyond * range);
            // Within a few degrees of alignment the specular intima shows along part of the image, which
            // bends the chord's curvature; there the paper's cue, the score, stands out and decides.
            if (const auto best = profile_.scorePeak(0.0, kScoreWindowRad, 0.0, range);
                !y && best && best->mean >= kClearScoreRatio * best->typical) {
                peak = best->pos;
            }
            kLog.log(log::Level::Debug, "intima search pass %d (%s) at %.2f s: %zu samples, peak %s%.2f %s",
                     intimaPass_ + 1, y ? "y" : "z", in.tS, profile_.size(), peak ? "" : "none ",
                     peak ? (y ? *peak : *peak / kDeg) : 0.0, y ? "mm" : "deg");
            if (followedSeen_ < kMinFollowedFrames) {
                // The followed artery on too few frames across the whole scan to place it: it left the image
                // (a head turn carried it off), and scanning here again finds nothing, or another vessel
                // (hard0049: four z passes, 14 s, with only a vein above it in view). Back to the search
                // along the path, either way, as from a lost hold. (Ours.)
                searchForLostArtery(in.tS, "the artery left the image");
                return;
            }
            if (!peak && recentred_ < kMaxRecentres) {
                // The artery seen, but too little of it to place the peak: it showed towards one end of the
                // scan (a turn that went the wrong way, hard0051: four z passes in a row about -4.8 deg
                // found none). Scanned again about where it showed, not again over the same range. (Ours.)
                ++recentred_;
                centre_ = poseAt(followedAtSum_ / followedSeen_);
                sweepPos_ = 0.0;
                setPhase(Phase::ToStart);
            } else if (!peak) {
                if (++intimaAttempts_ > params_.maxIntimaAttempts) {
                    beginCcaSearch(in.tS, false);
                    return;
                }
                setPhase(Phase::ToStart);
            } else if (std::abs(*peak) > 0.8 * range && recentred_ < kMaxRecentres) {
                // The lumen was still widening at the end: the axis lies beyond; scan again about there.
                ++recentred_;
                centre_ = poseAt(*peak);
                sweepPos_ = 0.0;
                setPhase(Phase::ToStart);
            } else {
                // The best score crossing the artery: the paper's "maximum score during the scan", taken
                // over the artery itself so that a neighbouring vessel or a speckle outlier does not set it.
                // On the last pass the stop is where the score peaks near the lumen's widest: the specular
                // intima shows only within a fraction of a millimetre of the axis, which the chord, blunt at
                // its top, cannot place as closely.
                peakAt_ = *peak;
                stopOn_ = "the lumen's widest";
                stoppedOnLine_ = false;
                const bool finalPass = intimaPass_ + 1 == kIntimaPasses;
                const auto best = y && finalPass
                                      ? profile_.scorePeak(0.0, kScoreWindowMm, peakAt_, kLastPassScoreNearMm)
                                      : std::nullopt;
                if (const auto distinct = y && finalPass ? distinctLine(range) : std::nullopt) {
                    // A distinct double line anywhere across the artery places the axis itself, even where
                    // the widest lies beyond the window (the dip on the axis and a vein beside it skew the
                    // blunt chord: hard0023 held 1.0 mm off with the double line 1.8 mm from its widest).
                    peakAt_ = *distinct;
                    scoreFloor_ = best ? best->typical : scoreFloor_;  // the score's median over the artery
                    stopOn_ = "a distinct double line";
                    stoppedOnLine_ = true;
                } else if (best) {
                    // Only a clear peak: where the intima does not show (an artery pitched across the
                    // image, say) the best score near the widest is speckle, anywhere within the window.
                    if (best->mean >= kClearScoreRatio * best->typical) {
                        // The intima shows near the widest; the stop stays on the widest. It stopped on
                        // the peak of the score, or of the double line where that peaked clearly too, but
                        // short of a distinct line those peaks stand further from the axis than the widest
                        // does: on the hard 120's four draws, the stops on a clear double line's peak held
                        // 0.42 mm from the axis at the median, 14 of 40 beyond 0.5 mm, and on the widest
                        // 0.18 mm, 11 of 43 (hard 120: 353 -> 359; the default 100 unchanged).
                        stopOn_ = "the lumen's widest, the intima clear near it";
                    } else if (realigned_ < kMaxRealigns) {
                        // No intima across the artery: the array is not aligned with it (the z pass was
                        // misled by breathing, or the neck moved since). Onto the widest, and the z pass
                        // again, then this one.
                        ++realigned_;
                        kLog.log(log::Level::Debug,
                                 "intima search: no clear intima across the artery; aligning again");
                        centre_ = poseAt(peakAt_);
                        sweepPos_ = 0.0;
                        intimaPass_ = 1;  // the z pass, the second
                        axis_ = Axis::Z;
                        setPhase(Phase::ToStart);
                        break;
                    }
                    scoreFloor_ = best->typical;
                }
                sweepMax_ = profile_.bestScoreNear(peakAt_, finalPass ? kOnAxisMm : kScoreNearMm);
                setPhase(Phase::Return);
            }
            break;
        }
        case Phase::Return:
            if (y) {
                // Back to the start without stopping: the skin drags the tissue along with the probe, so the
                // image lags the probe by the drag, one way on each pass. The peak was fitted moving forward;
                // it is only where it was seen when approached moving forward again (Final).
                sweepPos_ = std::max(start, sweepPos_ - 2.0 * speed * dtS_);
                (void)moveToward(poseAt(sweepPos_), 4.0 * params_.intimaSpeedMmS, 4.0 * kTurnRadS);
                if (sweepPos_ <= start) {
                    setPhase(Phase::Final);
                }
                break;
            }
            [[fallthrough]];
        case Phase::Final: {
            // To the peak at the scan's speed from the side the scan came from (so that the skin drags the
            // tissue as it did in the scan), and stop there.
            const double direction = y ? 1.0 : -1.0;
            sweepPos_ = direction > 0.0 ? std::min(peakAt_, sweepPos_ + speed * dtS_)
                                        : std::max(peakAt_, sweepPos_ - speed * dtS_);
            (void)moveToward(poseAt(sweepPos_), 4.0 * params_.intimaSpeedMmS, 4.0 * kTurnRadS);
            const double arrival = y ? kArrivedAlongMm : kArrivedAboutRad;
            if (sweepPos_ != peakAt_) {
                break;
            }
            if (!commandAtPeakS_) {
                commandAtPeakS_ = in.tS;
            }
            if (!heldShort_ && std::abs(placedNow - peakAt_) > arrival) {
                if (in.tS - *commandAtPeakS_ < kSettleAtPeakS) {
                    break;
                }
                // The limiter holds the setpoint short of the command: the command lies outside the
                // orientation cone (the surface path's turns and a search angle of 10-20 degrees use most of
                // it) or the workspace, and the setpoint stays on its edge. The stop is where it holds.
                // Waiting for the command instead stalled here until the state's timeout (hard0066: 27 s,
                // 0.15 degrees short of the z pass's peak). Held short, the setpoint may still creep along
                // the limit or move with the breath's follow (hard0097: 0.1 mm either way over a breath,
                // against an arrival of 0.05 mm): the stop is wherever it stands from then on, and every
                // frame there counts.
                heldShort_ = true;
                kLog.log(
                    log::Level::Debug,
                    "intima search: the limiter holds the probe %.2f %s short of the peak: stopping there",
                    y ? placedNow - peakAt_ : (placedNow - peakAt_) / kDeg, y ? "mm" : "deg");
            }
            const bool finalPass = intimaPass_ + 1 == kIntimaPasses;
            if (framesAtPeak_ < 0) {  // arrived: the score is now taken from the frames here alone
                framesAtPeak_ = 0;
                recentCount_ = 0;
                break;
            }
            if (finalPass) {
                // The paper's stop: the score at 80% of the best crossing the artery. The first y pass only
                // brings the plane onto the axis (the lumen's widest), the z pass aligns it.
                if (!frameHere || (!heldShort_ && std::abs(at - peakAt_) > arrival)) {
                    break;
                }
                // A frame here without the vessel counts against the stop too: where none shows (a breath or
                // the skin's drag took it out of the plane, the analysis lost it), waiting for one stalled
                // the last pass until the state's timeout (hard0097: 19 s at a peak whose frames showed
                // none).
                missedAtPeak_ += fresh ? 0 : 1;
                framesAtPeak_ += fresh ? 1 : 0;
                const bool scoreOk =
                    fresh && score >= static_cast<int>(std::ceil(params_.intimaStopFraction * sweepMax_));
                if (!scoreOk) {
                    if (framesAtPeak_ < kPeakFrames && missedAtPeak_ < kMissedAtPeakFrames) {
                        break;
                    }
                    // Not there after a few frames: scan again.
                    kLog.log(log::Level::Debug, "intima search: score %d at the peak, below %.0f%% of %d",
                             score, 100.0 * params_.intimaStopFraction, sweepMax_);
                    if (++intimaAttempts_ > params_.maxIntimaAttempts) {
                        beginCcaSearch(in.tS, false);
                        return;
                    }
                    setPhase(Phase::ToStart);
                    break;
                }
            }
            if (y) {
                bestScore_ = std::max(bestScore_, sweepMax_);
            }
            centre_ = cmd_;
            sweepPos_ = 0.0;
            intimaAttempts_ = 0;
            if (++intimaPass_ < kIntimaPasses) {
                axis_ = y ? Axis::Z : Axis::Y;
                setPhase(Phase::ToStart);
            } else {
                lowFrames_ = 0;
                lostFrames_ = 0;
                heldFrames_ = 0;
                depthPerForce_.reset();
                heldSlides_ = 0;
                holdDiameterMm_.reset();
                holdLineScore_.reset();
                if (!firstHoldS_) {
                    firstHoldS_ = in.tS;
                }
                enter(State::Holding, in.tS, "intima score %d, %.0f%% of the best %d, on %s", score,
                      100.0 * score / std::max(1, bestScore_), bestScore_, stopOn_);
            }
            break;
        }
        default:
            break;
    }
}

void ProbeSequence::runHolding(const SequenceInput& in) {
    applyPartialContact();
    if (!image_) {
        return;
    }
    // Only the identified vessel counts: after a head turn another lumen (the IJV beside the artery) can come
    // under the probe at another depth, and holding on it would be holding on the wrong vessel.
    // A frame that shows it takes one off the count of frames without it, rather than clearing it: on
    // a vein after a head turn a sliver of the artery at its depth showed on one frame in four or five, and
    // each cleared the count (hard0001 on the hard 120's third draw held the vein to the end).
    const bool seen = isFollowed(*image_);
    lostFrames_ = seen ? std::max(0, lostFrames_ - 1) : lostFrames_ + 1;
    if (image_->tissueAlongMm) {
        heldSlideMm_[heldSlides_ % heldSlideMm_.size()] = *image_->tissueAlongMm;
        heldSlideS_[heldSlides_++ % heldSlideS_.size()] = image_->frameS;
    }
    if (seen && image_->chordCurvature) {
        heldCurvature_[heldCurvatureWrites_++ % heldCurvature_.size()] = *image_->chordCurvature;
    }
    // Our addition: the chord narrows as the plane leaves the artery's axis (a head turn, a swallow), where
    // the score need not fall: an artery pitched across the image shows no specular intima anywhere, and the
    // far wall's plain echo scores on. Medians over about a heartbeat (the pulse is 5-10% of the diameter),
    // against the hold's first.
    bool narrowed = false;
    bool moved = false;
    bool faded = false;
    if (seen) {
        heldDiameter_[heldFrames_ % heldDiameter_.size()] = image_->diameterMm;
        heldLine_[heldFrames_ % heldLine_.size()] = image_->doubleLineScore;
        const std::size_t slot = heldFrames_ % heldDepth_.size();
        heldDepth_[slot] = image_->depthMm;
        heldForceN_[slot] = in.forceN.value_or(0.0);
        // Without a measured force nothing is learnt, and the slope stays 0.
        depthPerForce_.add(in.forceN.value_or(std::numeric_limits<double>::quiet_NaN()), heldDepth_[slot]);
        ++heldFrames_;
        narrowed = heldFrames_ >= heldDiameter_.size() &&
                   fellBelowFirst(heldDiameter_, holdDiameterMm_, kNarrowedFraction);
        // Ours too: held on a distinct double line (the specular intima-media pair, which shows only on the
        // axis), the line fading says the plane left the axis.
        faded = stoppedOnLine_ && heldFrames_ >= heldLine_.size() &&
                fellBelowFirst(heldLine_, holdLineScore_, kLineFadedFraction);
        // Also ours: the patient moved (a head turn, a shift along the neck over an artery at an angle to
        // it) when the lumen's depth in the image moves within a second while the probe rides the breath;
        // the plane can then lie a millimetre off the axis with score and width unchanged. Medians of the
        // ring's newest and oldest frames, against speckle and the pulse; less the part that the contact
        // force explains (the breath's swing of the indentation, depth_per_force.hpp).
        moved = params_.holdMovedDepthMm > 0.0 && heldFrames_ >= heldDepth_.size() &&
                std::abs(heldDepthShiftMm()) > params_.holdMovedDepthMm;
    }
    // Ours as well: the tissue sliding along the array, the speckle against the frame before (a swallow
    // moves the neck along itself by 5-10 mm within a second). Over an artery at an angle to the neck that
    // carries the axis across the plane by the slide times the angle's sine (hard0063 of the hard 120's test
    // draw, a swallow during its hold: 0.70 mm off the axis without this check), with the lumen's depth,
    // width and score unchanged. The probe stands still here, so the image's slide is the patient's; a
    // swallow during the intima search's y scans is not seen (the scan's own motion decorrelates the
    // speckle).
    const bool slid = params_.holdSlidMm > 0.0 && std::abs(heldSlideMm(image_->frameS)) > params_.holdSlidMm;
    // The paper's rule, hold while the score stays at or above half its maximum, on the score above its
    // floor: our score does not fall to nothing where the intima does not show (the far wall's plain echo
    // still scores; the last pass's median, mostly off the axis, is that floor), and half the raw maximum
    // lies about there, millimetres off the axis.
    const double floor = bestScore_ > scoreFloor_ + kMinScoreRise * bestScore_ ? scoreFloor_ : 0.0;
    const bool low = seen && image_->intimaScore - floor < params_.holdFraction * (bestScore_ - floor);
    lowFrames_ = low ? lowFrames_ + 1 : (seen ? 0 : lowFrames_);
    if (lostFrames_ >= params_.lostCcaFrames) {
        anglesTried_ = 0;
        searchForLostArtery(in.tS, nullptr);
    } else if (lowFrames_ >= params_.holdLowFrames || narrowed || moved || faded || slid) {
        beginIntimaSearch(in.tS, narrowed ? "the lumen narrowed"
                                 : moved  ? "the artery moved in the image"
                                 : faded  ? "the double line faded"
                                 : slid   ? "the tissue slid along the array"
                                          : nullptr);
    }
}

double ProbeSequence::heldSlideMm(double nowS) const {
    constexpr double kWindowS = 1.0;
    double sum = 0.0;
    for (std::size_t i = 0; i < std::min(heldSlides_, heldSlideMm_.size()); ++i) {
        sum += nowS - heldSlideS_[i] < kWindowS ? heldSlideMm_[i] : 0.0;
    }
    return sum;
}

double ProbeSequence::heldDepthShiftMm() const {
    return ringEndsShift(heldDepth_, heldFrames_) -
           depthPerForce_.slopeMmPerN() * ringEndsShift(heldForceN_, heldFrames_);
}

void ProbeSequence::runRetract(const SequenceInput& in) {
    if (phase_ == Phase::None) {
        const double depth = skin_ ? std::max(0.0, skin_->depthMm(cmd_.translation())) : 0.0;
        surfaceGoal_ = translated(cmd_, {0.0, 0.0, -(params_.retractHeightMm + depth)});
        setPhase(Phase::Up);
    }
    if (moveToward(surfaceGoal_, params_.retractSpeedMmS, kTurnRadS)) {
        enter(afterRetract_, in.tS, "retracted %.0f mm above the skin", params_.retractHeightMm);
    }
}

void ProbeSequence::resumeFromImage(double tS) {
    const bool fresh = newest_ && tS - newest_->frameS <= params_.maxResultAgeS;
    if (fresh && newest_->vessel && newest_->clear) {
        beginIntimaSearch(tS);
    } else if (fresh && newest_->tissueVisible && path_.size() >= 2) {
        anglesTried_ = 0;
        beginCcaSearch(tS, false);
    } else if (fresh && newest_->tissueVisible) {
        restartPath(cmd_);
        enter(State::SurfacePath, tS, "joystick handed back in contact: recording the surface path");
        setPhase(Phase::Up);
    } else {
        enter(State::Contact, tS, "joystick handed back off the skin: approaching");
    }
}

}  // namespace sonopilot::sequence
