#include "sonopilot/ultrasound/receiver_noise.hpp"

#include <algorithm>
#include <array>
#include <cmath>

namespace sonopilot::ultrasound {
namespace {

double liftAt(const ReceiverNoise& n, double depthMm) {
    return n.liftAtFaceDb + n.liftDbPerMm * depthMm;
}

double displayed(const ReceiverNoise& n, double dbOverFloor) {
    return 255.0 * std::pow(std::clamp(dbOverFloor / n.dynamicRangeDb, 0.0, 1.0), n.displayGamma);
}

// The noise's power over its rms level per component, in dB, at 32 evenly spaced quantiles: |n|^2 / sigma^2
// = 2u with u exponential (a Rayleigh envelope). The display's map is not linear, so a lumen's mean grey is
// the mean of the map over the distribution, not the map at a mean level: with a lift of 16 dB, 27 grey
// levels where the map of the log-mean gives 17 (the virtual probe's noise shows 29: it draws each part
// uniform, not Gaussian).
constexpr int kQuantiles = 32;
const std::array<double, kQuantiles>& noiseQuantilesDb() {
    static const std::array<double, kQuantiles> q = [] {
        std::array<double, kQuantiles> out{};
        for (int i = 0; i < kQuantiles; ++i) {
            const double u = -std::log(1.0 - (i + 0.5) / kQuantiles);
            out[static_cast<std::size_t>(i)] = 10.0 * std::log10(2.0 * u);
        }
        return out;
    }();
    return q;
}

}  // namespace

double ReceiverNoise::meanGreyAt(double depthMm) const {
    const double lift = liftAt(*this, depthMm);
    if (!(lift > 0.0) || !(dynamicRangeDb > 0.0)) {
        return 0.0;
    }
    double sum = 0.0;
    for (const double db : noiseQuantilesDb()) {
        sum += displayed(*this, lift + db);
    }
    return sum / kQuantiles;
}

double ReceiverNoise::tailGreyAt(double depthMm) const {
    const double lift = liftAt(*this, depthMm);
    return lift > 0.0 && dynamicRangeDb > 0.0 ? displayed(*this, lift + kNoiseTailDb) : 0.0;
}

}  // namespace sonopilot::ultrasound
