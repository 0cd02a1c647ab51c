#include "sonopilot/sequence/lumen_profile.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/Dense>

namespace sonopilot::sequence {
namespace {
// Of the fitted squared chord: a sample this far below it is left out. At 20% the default cohort held 5 of
// 100 (seed 1) 0.5-1.1 mm off the axis, where the dip (the media's share, some 15% of the square) stayed in
// the fit: with 10%, default 100: 93 -> 98 (seed 7: 95 -> 98), none lost; hard 120: 56 -> 53 (5 gained, 8
// lost, most held 0.5-0.9 mm off under breathing, whose chords a tighter cut also drops).
constexpr double kDipFraction = 0.1;
// The measured chord curvature over the ideal -4 sin^2 t: the contour's smoothing and the columns left out
// at the image's edges flatten it (about 0.75 on the virtual patient, over 2-15 degrees).
constexpr double kCurvatureGain = 0.75;
// A curvature residual counts as its square up to this much, and linearly beyond (Huber's loss), so that a
// frame whose contour leaked weighs little. A hard cap on the square instead made every p0 far from the
// frames' fit cost the same: with the alignment beyond the window (hard0020, 14 degrees off with the window
// at 12), the first of them won, 12 degrees the wrong way, and the vessel was lost there.
constexpr double kMaxResidual = 0.03;
}  // namespace

void LumenProfile::add(const Sample& sample) noexcept {
    if (count_ < kCapacity && std::isfinite(sample.pos) && std::isfinite(sample.diameterMm) &&
        sample.diameterMm >= 0.0 && std::isfinite(sample.depthMm) &&
        (!sample.chordCurvature || std::isfinite(*sample.chordCurvature)) &&
        (!sample.scorePos || std::isfinite(*sample.scorePos))) {
        samples_[count_++] = sample;
    }
}

int LumenProfile::bestScoreNear(double pos, double halfWidth) const noexcept {
    int best = 0;
    for (std::size_t i = 0; i < count_; ++i) {
        if (std::abs(samples_[i].scoreAt() - pos) <= halfWidth) {
            best = std::max(best, samples_[i].score);
        }
    }
    return best;
}

namespace {
constexpr std::size_t kMinSamples = 5;
constexpr double kMaxJump = 0.3;        // relative change between neighbouring samples within one vessel
constexpr double kMaxDepthJump = 0.25;  // of the centre's depth, relative to the diameter
}  // namespace

bool LumenProfile::sameVessel(std::size_t a, std::size_t b) const noexcept {
    const double wider = std::max(samples_[a].diameterMm, samples_[b].diameterMm);
    return samples_[a].diameterMm > 0.0 && samples_[b].diameterMm > 0.0 &&
           std::abs(samples_[a].diameterMm - samples_[b].diameterMm) <= kMaxJump * wider &&
           std::abs(samples_[a].depthMm - samples_[b].depthMm) <= kMaxDepthJump * wider;
}

std::pair<std::size_t, std::size_t> LumenProfile::runThrough(std::size_t i) const noexcept {
    std::size_t lo = i;
    std::size_t hi = i;
    while (lo > 0 && sameVessel(lo - 1, lo)) {
        --lo;
    }
    while (hi + 1 < count_ && sameVessel(hi + 1, hi)) {
        ++hi;
    }
    return {lo, hi};
}

std::optional<std::pair<std::size_t, std::size_t>> LumenProfile::run(double anchor) const {
    std::size_t best = count_;
    for (std::size_t i = 0; i < count_; ++i) {
        if (samples_[i].diameterMm > 0.0 &&
            (best == count_ || std::abs(samples_[i].pos - anchor) < std::abs(samples_[best].pos - anchor))) {
            best = i;
        }
    }
    if (best == count_) {
        return std::nullopt;
    }
    const auto [lo, hi] = runThrough(best);
    if (hi - lo + 1 < kMinSamples) {
        return std::nullopt;
    }
    return std::pair{lo, hi};
}

std::optional<double> LumenProfile::longestRun() const {
    std::optional<std::pair<std::size_t, std::size_t>> longest;
    for (std::size_t i = 0; i < count_; ++i) {
        if (samples_[i].diameterMm > 0.0) {
            const auto r = runThrough(i);
            if (r.second - r.first + 1 >= kMinSamples &&
                (!longest || r.second - r.first > longest->second - longest->first)) {
                longest = r;
            }
            i = r.second;
        }
    }
    if (!longest) {
        return std::nullopt;
    }
    return samples_[(longest->first + longest->second) / 2].pos;
}

std::optional<LumenProfile::Extent> LumenProfile::extent(double anchor) const {
    const auto found = run(anchor);
    if (!found) {
        return std::nullopt;
    }
    const auto [lo, hi] = *found;
    Extent e{.from = samples_[lo].pos, .to = samples_[hi].pos};
    for (std::size_t i = lo; i <= hi; ++i) {
        if (samples_[i].diameterMm > e.widestMm) {
            e.widestMm = samples_[i].diameterMm;
            e.depthMm = samples_[i].depthMm;
        }
    }
    return e;
}

std::optional<LumenProfile::ScorePeak> LumenProfile::scorePeak(double anchor, double halfWidth, double around,
                                                               double within, int Sample::*score) const {
    const auto found = run(anchor);
    if (!found) {
        return std::nullopt;
    }
    const auto [lo, hi] = *found;
    std::optional<ScorePeak> best;
    std::array<int, kCapacity> scores{};
    std::size_t n = 0;
    for (std::size_t i = lo; i <= hi; ++i) {
        scores[n++] = samples_[i].*score;
        if (std::abs(samples_[i].scoreAt() - around) > within) {
            continue;
        }
        double sum = 0.0;
        int count = 0;
        for (std::size_t j = lo; j <= hi; ++j) {
            if (std::abs(samples_[j].scoreAt() - samples_[i].scoreAt()) <= halfWidth) {
                sum += samples_[j].*score;
                ++count;
            }
        }
        if (!best || sum / count > best->mean) {
            best = ScorePeak{.pos = samples_[i].scoreAt(), .mean = sum / count};
        }
    }
    if (best) {
        std::nth_element(scores.begin(), scores.begin() + static_cast<std::ptrdiff_t>(n / 2),
                         scores.begin() + static_cast<std::ptrdiff_t>(n));
        best->typical = scores[n / 2];
    }
    return best;
}

std::optional<double> LumenProfile::alignment(double anchor, double within) const {
    constexpr std::size_t kMinMeasured = 8;
    constexpr double kStepRad = 0.001;
    const auto found = run(anchor);
    if (!found) {
        return std::nullopt;
    }
    const auto [lo, hi] = *found;
    std::size_t measured = 0;
    for (std::size_t i = lo; i <= hi; ++i) {
        measured += samples_[i].chordCurvature ? 1U : 0U;
    }
    if (measured < kMinMeasured) {
        return std::nullopt;
    }
    // The p0 whose c = c0 - 4 k (p - p0)^2 fits best, with k fixed: fitting k as well lets a flat profile
    // (near alignment, where the specular intima bends the chord) put p0 anywhere, where a fixed k puts it
    // at the flat part. The offset c0 is the median residual: the aligned chord is not always flat (hard0041:
    // -0.05 at alignment, a 7-degree turn's worth, and the turns then swung 7 degrees either way of it).
    // Large residuals count linearly (kMaxResidual), so a frame whose contour leaked weighs little while a
    // p0 the wrong way still costs more than one towards the frames' fit.
    double bestResidual = std::numeric_limits<double>::infinity();
    std::optional<double> best;
    std::array<double, kCapacity> e{};
    for (double p0 = -within; p0 <= within; p0 += kStepRad) {
        std::size_t n = 0;
        for (std::size_t i = lo; i <= hi; ++i) {
            if (const auto& c = samples_[i].chordCurvature) {
                e[n++] = *c + 4.0 * kCurvatureGain * (samples_[i].pos - p0) * (samples_[i].pos - p0);
            }
        }
        // The residuals' sum below does not depend on their order: the median is taken in place.
        const auto mid = e.begin() + static_cast<std::ptrdiff_t>(n / 2);
        std::nth_element(e.begin(), mid, e.begin() + static_cast<std::ptrdiff_t>(n));
        const double c0 = *mid;
        double residual = 0.0;
        for (std::size_t i = 0; i < n; ++i) {
            const double a = std::abs(e[i] - c0);
            residual += a <= kMaxResidual ? a * a : kMaxResidual * (2.0 * a - kMaxResidual);
        }
        if (residual < bestResidual) {
            bestResidual = residual;
            best = p0;
        }
    }
    return best;
}

std::optional<double> LumenProfile::peak(double anchor) const {
    const auto found = run(anchor);
    if (!found) {
        return std::nullopt;
    }
    const auto [lo, hi] = *found;
    std::size_t widest = lo;
    for (std::size_t i = lo; i <= hi; ++i) {
        widest = samples_[i].diameterMm > samples_[widest].diameterMm ? i : widest;
    }
    // Least squares d^2 = a + b p + c p^2 over the run, about its middle for conditioning; then again without
    // the samples far below the first fit. Those are where the plane is on the axis and the specular intima
    // shows: the lumen's edge there is the intima, where off the axis the dark media adds to the lumen, so
    // the chord dips just where it should peak.
    const double mid = 0.5 * (samples_[lo].pos + samples_[hi].pos);
    const auto fit = [&](const Eigen::Vector3d* first) {
        Eigen::Matrix3d ata = Eigen::Matrix3d::Zero();
        Eigen::Vector3d atb = Eigen::Vector3d::Zero();
        for (std::size_t i = lo; i <= hi; ++i) {
            const double p = samples_[i].pos - mid;
            const Eigen::Vector3d row(1.0, p, p * p);
            const double d2 = samples_[i].diameterMm * samples_[i].diameterMm;
            if (first != nullptr && d2 < (1.0 - kDipFraction) * row.dot(*first)) {
                continue;
            }
            ata += row * row.transpose();
            atb += row * d2;
        }
        return Eigen::Vector3d(ata.ldlt().solve(atb));
    };
    const Eigen::Vector3d firstFit = fit(nullptr);
    const Eigen::Vector3d coef = firstFit.allFinite() ? fit(&firstFit) : firstFit;
    const double span = std::abs(samples_[hi].pos - samples_[lo].pos);
    if (span <= 0.0) {
        return samples_[widest].pos;
    }
    if (!coef.allFinite() || coef[2] >= 0.0) {
        return samples_[widest].pos;  // no top inside the run: the widest sample
    }
    const double top = -coef[1] / (2.0 * coef[2]);
    return mid + std::clamp(top, -0.5 * span, 0.5 * span);
}

}  // namespace sonopilot::sequence
