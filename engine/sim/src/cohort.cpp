#include "sonopilot/sim/cohort.hpp"

#include <algorithm>
#include <cstdio>
#include <random>

#include "sonopilot/sim/anatomy.hpp"

namespace sonopilot::sim {
namespace {

// The beam over the artery passes the tracheal air by this, and the lumen the trachea's cartilage wall: the
// artery's own wall (intima-media and adventitia) at least lies between them.
constexpr double kTracheaClearanceMm = 1.0;

class Draw {
public:
    explicit Draw(std::uint64_t seed) : rng_(seed) {}
    double uniform(double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(rng_); }
    /// Normal(mean, sd) clipped to [lo, hi]: published means and spreads, kept inside a plausible range.
    double normal(double mean, double sd, double lo, double hi) {
        return std::clamp(std::normal_distribution<double>(mean, sd)(rng_), lo, hi);
    }
    bool chance(double p) { return uniform(0.0, 1.0) < p; }
    std::uint64_t seed() { return rng_(); }

private:
    std::mt19937_64 rng_;
};

// SplitMix64 step: a well-mixed per-subject seed from the cohort seed and the index.
std::uint64_t mix(std::uint64_t x) {
    x += 0x9E3779B97F4A7C15ULL;
    x = (x ^ (x >> 30U)) * 0xBF58476D1CE4E5B9ULL;
    x = (x ^ (x >> 27U)) * 0x94D049BB133111EBULL;
    return x ^ (x >> 31U);
}

Subject drawSubject(int index, std::uint64_t cohortSeed, bool hard) {
    Draw d(mix(cohortSeed ^ mix(static_cast<std::uint64_t>(index))));
    Subject s;
    std::array<char, 16> id{};
    std::snprintf(id.data(), id.size(), hard ? "hard%04d" : "s%04d", index + 1);
    s.id = id.data();
    s.seed = d.seed() >> 1U;            // fits a JSON unsigned on every reader
    const double w = hard ? 1.5 : 1.0;  // hard cohorts widen the spreads into the tails

    // Neck circumference 36 +- 3 cm (Ben-Noun 2001), as a radius.
    s.neckRadiusMm =
        d.normal(360.0, 30.0 * w, hard ? 290.0 : 320.0, hard ? 470.0 : 420.0) / (2.0 * 3.14159265);
    s.skinMm = d.uniform(1.2, 2.5);
    s.fatMm = d.uniform(2.0, hard ? 15.0 : 8.0);
    s.muscleMm = d.uniform(4.0, 10.0);
    // CCA: diameter 6.1 +- 0.8 mm (women) to 6.5 +- 1.0 mm (men) (Krejza 2006); depth 10-30 mm.
    s.ccaDiameterMm = d.normal(6.3, 0.9 * w, hard ? 4.0 : 5.0, hard ? 10.0 : 9.0);
    s.ccaDepthMm = d.uniform(hard ? 8.0 : 10.0, hard ? 38.0 : 30.0);
    s.ccaDepthMm = std::max(s.ccaDepthMm, s.skinMm + 0.5 * s.ccaDiameterMm + 2.0);
    s.ccaLateralMm = d.uniform(15.0, 30.0);
    s.ccaYawDeg = d.normal(0.0, 4.0 * w, hard ? -20.0 : -10.0, hard ? 20.0 : 10.0);
    s.ccaPitchDeg = d.normal(0.0, 3.0 * w, hard ? -15.0 : -8.0, hard ? 15.0 : 8.0);
    s.imtMm = d.normal(0.65, 0.12, 0.4, hard ? 1.3 : 1.0);
    // IJV: diameter 11 +- 3 mm supine (CT 14-17 +- 5 mm, Lobato 2009; ultrasound CSA 0-4.3 cm2, Czyzewska
    // 2015), lateral and anterior to the CCA (Lichtenstein 2001); it halves under 2-5 mm of probe pressure.
    s.ijvDiameterMm = d.normal(11.0, 3.0 * w, 5.0, hard ? 22.0 : 18.0);
    s.ijvLateralMm = d.uniform(4.0, 12.0);
    s.ijvAnteriorMm = d.uniform(0.0, 8.0);
    s.ijvCollapseMm = d.uniform(2.0, 5.0);
    // Heart rate 70 +- 10 bpm at rest; CCA distension 5-10% of the diameter (Hoeks 1990).
    s.heartRateBpm = d.normal(70.0, 10.0 * w, hard ? 45.0 : 55.0, hard ? 120.0 : 100.0);
    s.pulsePct = d.uniform(5.0, 10.0);
    // Acoustics: soft-tissue attenuation 0.5-0.8 dB/cm/MHz (Duck 1990); speckle fully developed (Wagner
    // 1983).
    s.gainDb = d.uniform(hard ? -12.0 : -6.0, hard ? 12.0 : 6.0);
    s.speckle = d.uniform(0.8, 1.0);
    s.attenuationDbCmMhz = d.uniform(hard ? 0.4 : 0.5, hard ? 1.2 : 0.8);
    // Quiet breathing moves the neck by up to about a millimetre.
    s.motion.breathingMm = d.uniform(0.0, hard ? 3.0 : 1.0);
    s.motion.breathingS = d.uniform(3.0, 6.0);

    if (hard) {
        if (d.chance(0.3)) {  // the IJV directly over the CCA
            s.ijvLateralMm = d.uniform(-1.0, 1.0);
            s.ijvAnteriorMm = 0.5 * (s.ccaDiameterMm + s.ijvDiameterMm) + d.uniform(1.0, 3.0);
            s.ccaDepthMm = std::max(s.ccaDepthMm, s.skinMm + s.ijvAnteriorMm + 0.5 * s.ijvDiameterMm + 2.0);
            s.ccaDepthMm = std::min(s.ccaDepthMm, 44.0);
        }
        const int gaps = d.chance(0.5) ? (d.chance(0.5) ? 2 : 1) : 0;
        for (int i = 0; i < gaps; ++i) {  // the paper's other transversal dark gaps (Fig. 8b)
            s.confounders.push_back({.depthMm = d.uniform(5.0, 15.0),
                                     .lengthMm = d.uniform(5.0, 20.0),
                                     .heightMm = d.uniform(2.0, 5.0),
                                     .lateralMm = d.uniform(-10.0, 10.0)});
        }
        if (d.chance(0.5)) {  // a head turn: rotation about the neck's long axis, with some shift
            s.motion.events.push_back({.tS = d.uniform(20.0, 80.0),
                                       .translationMm = {d.uniform(-3.0, 3.0), 0.0, d.uniform(-2.0, 2.0)},
                                       .rotationDeg = {0.0, d.uniform(-10.0, 10.0), 0.0}});
        }
        if (d.chance(0.3)) {  // swallowing: the larynx and tissue shift along the neck
            s.motion.events.push_back({.tS = d.uniform(20.0, 80.0),
                                       .translationMm = {0.0, d.uniform(5.0, 10.0), 0.0},
                                       .rotationDeg = {0.0, 0.0, 0.0}});
        }
    }
    // The artery lateral of the trachea: where the draws put a deep artery in a small neck close to the
    // midline, it moves out until the beam over it clears the tracheal air (before, 18 of the seed-1 hard
    // 120 and 2 of its default 100 had the air column under the artery, or the artery in it). No draw is
    // taken, so every other subject stays as it was.
    s.ccaLateralMm = std::max(s.ccaLateralMm, minCcaLateralMm(s, kTracheaClearanceMm));
    return s;
}

}  // namespace

std::vector<Subject> drawCohort(int count, std::uint64_t seed, bool hard) {
    std::vector<Subject> out;
    out.reserve(static_cast<std::size_t>(std::max(0, count)));
    for (int i = 0; i < count; ++i) {
        out.push_back(drawSubject(i, seed, hard));
    }
    return out;
}

nlohmann::json cohortToJson(const std::vector<Subject>& subjects) {
    nlohmann::json list = nlohmann::json::array();
    for (const auto& s : subjects) {
        list.push_back(toJson(s));
    }
    return {{"subjects", list}};
}

}  // namespace sonopilot::sim
