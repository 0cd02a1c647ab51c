#include "sonopilot/sequence/lumen_profile.hpp"

#include <algorithm>
#include <cmath>

#include <Eigen/Dense>

namespace sonopilot::sequence {

void LumenProfile::add(double pos, double diameterMm, int score) noexcept {
    if (count_ < kCapacity && std::isfinite(pos) && std::isfinite(diameterMm) && diameterMm >= 0.0) {
        pos_[count_] = pos;
        diameter_[count_] = diameterMm;
        score_[count_] = score;
        ++count_;
    }
}

int LumenProfile::bestScoreNear(double pos, double halfWidth) const noexcept {
    int best = 0;
    for (std::size_t i = 0; i < count_; ++i) {
        if (std::abs(pos_[i] - pos) <= halfWidth) {
            best = std::max(best, score_[i]);
        }
    }
    return best;
}

std::optional<double> LumenProfile::peak(double anchor) const {
    constexpr std::size_t kMinSamples = 5;
    constexpr double kMaxJump = 0.3;  // relative change between neighbouring samples within one vessel
    std::size_t best = count_;
    for (std::size_t i = 0; i < count_; ++i) {
        if (diameter_[i] > 0.0 &&
            (best == count_ || std::abs(pos_[i] - anchor) < std::abs(pos_[best] - anchor))) {
            best = i;
        }
    }
    if (best == count_) {
        return std::nullopt;
    }
    const auto sameVessel = [&](std::size_t a, std::size_t b) {
        return diameter_[a] > 0.0 && diameter_[b] > 0.0 &&
               std::abs(diameter_[a] - diameter_[b]) <= kMaxJump * std::max(diameter_[a], diameter_[b]);
    };
    std::size_t lo = best;
    std::size_t hi = best;
    while (lo > 0 && sameVessel(lo - 1, lo)) {
        --lo;
    }
    while (hi + 1 < count_ && sameVessel(hi + 1, hi)) {
        ++hi;
    }
    if (hi - lo + 1 < kMinSamples) {
        return std::nullopt;
    }
    std::size_t widest = lo;
    for (std::size_t i = lo; i <= hi; ++i) {
        widest = diameter_[i] > diameter_[widest] ? i : widest;
    }
    // Least squares d^2 = a + b p + c p^2 over the run, about its middle for conditioning.
    const double mid = 0.5 * (pos_[lo] + pos_[hi]);
    Eigen::Matrix3d ata = Eigen::Matrix3d::Zero();
    Eigen::Vector3d atb = Eigen::Vector3d::Zero();
    for (std::size_t i = lo; i <= hi; ++i) {
        const double p = pos_[i] - mid;
        const Eigen::Vector3d row(1.0, p, p * p);
        ata += row * row.transpose();
        atb += row * (diameter_[i] * diameter_[i]);
    }
    const double span = std::abs(pos_[hi] - pos_[lo]);
    if (span <= 0.0) {
        return pos_[widest];
    }
    const Eigen::Vector3d coef = ata.ldlt().solve(atb);
    if (!coef.allFinite() || coef[2] >= 0.0) {
        return pos_[widest];  // no top inside the run: the widest sample
    }
    const double top = -coef[1] / (2.0 * coef[2]);
    return mid + std::clamp(top, -0.5 * span, 0.5 * span);
}

}  // namespace sonopilot::sequence
