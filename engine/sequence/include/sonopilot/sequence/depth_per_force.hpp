#pragma once
// How far the held lumen's depth in the image moves per newton of contact force, learnt over a hold: a
// least-squares slope of depth on force.
//
// Why the hold needs it: the breath lifts the neck into the probe and lets it fall away; the force follow
// rides it with some lag, so the indentation still swings with the breath, and the lumen's depth with it,
// while the plane stays on the axis. On hard0115 of the seed-1 hard cohort (a 2.6 mm breath every 3.8 s) the
// indentation swung between 2.2 and 3.2 mm and the lumen's depth by 0.9 mm, and the depth watch took each
// swing for the patient moving: every hold was left within 3 s. Depth that follows the force is the
// indentation; depth that moves at a steady force (a head turn rolls the neck under the probe) is not.

#include <algorithm>
#include <cmath>

namespace sonopilot::sequence {

class DepthPerForce {
public:
    /// Soft tissue at its softest (about 0.3 N/mm) moves the lumen no further than this per newton.
    static constexpr double kMaxMmPerN = 3.0;
    /// Below this spread of force (N, standard deviation) the slope is not learnt: nothing to learn it from.
    static constexpr double kMinSpreadN = 0.1;
    static constexpr int kMinFrames = 10;

    void reset() { *this = DepthPerForce{}; }
    void add(double forceN, double depthMm) {
        if (!std::isfinite(forceN) || !std::isfinite(depthMm)) {
            return;
        }
        ++n_;
        f_ += forceN;
        d_ += depthMm;
        ff_ += forceN * forceN;
        fd_ += forceN * depthMm;
    }
    /// mm per N, within [-kMaxMmPerN, 0] (more force presses the lumen towards the probe); 0 where too few
    /// frames came or the force barely varied.
    [[nodiscard]] double slopeMmPerN() const {
        if (n_ < kMinFrames) {
            return 0.0;
        }
        const double n = n_;
        const double varF = ff_ / n - (f_ / n) * (f_ / n);
        if (varF < kMinSpreadN * kMinSpreadN) {
            return 0.0;
        }
        const double cov = fd_ / n - (f_ / n) * (d_ / n);
        return std::clamp(cov / varF, -kMaxMmPerN, 0.0);
    }

private:
    int n_ = 0;
    double f_ = 0.0;
    double d_ = 0.0;
    double ff_ = 0.0;
    double fd_ = 0.0;
};

}  // namespace sonopilot::sequence
