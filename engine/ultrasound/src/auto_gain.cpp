#include "sonopilot/ultrasound/auto_gain.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <utility>

#include "internal.hpp"
#include "sonopilot/core/config.hpp"

namespace sonopilot::ultrasound {
namespace {

constexpr double kSkipBelowFaceMm = 3.0;  // the skin's reverberation and the gel
constexpr int kRowStep = 2;               // every other row and column: 1/4 of the pixels is plenty

// A grey level read back through the display map: its place in the dynamic range, 0 at the floor, 1 at white.
double displayLevel(double grey, double gamma) {
    return std::pow(std::clamp(grey, 0.0, 255.0) / 255.0, 1.0 / gamma);
}

double bandPercentile(const cv::Mat& grey, const cv::Rect& area, int y0, int y1, double q) {
    std::array<int, 256> histogram{};
    int total = 0;
    for (int y = std::max(y0, area.y); y < std::min(y1, area.y + area.height); y += kRowStep) {
        const unsigned char* row = grey.ptr<unsigned char>(y);
        for (int x = area.x; x < area.x + area.width; x += kRowStep) {
            ++histogram[row[x]];
            ++total;
        }
    }
    return total > 0 ? detail::histogramPercentile(histogram, total, q) : 0.0;
}

}  // namespace

BandLevels measureBands(const cv::Mat& grey, const cv::Rect& area, double spacingMm, double percentile) {
    BandLevels b;
    const int h = area.height;
    const int skip = static_cast<int>(std::lround(kSkipBelowFaceMm / spacingMm));
    const int upper0 = area.y + std::min(skip, h / 4);
    const int upper1 = area.y + static_cast<int>(0.45 * h);
    const int lower0 = area.y + static_cast<int>(0.55 * h);
    const int lower1 = area.y + static_cast<int>(0.90 * h);
    b.upperGrey = bandPercentile(grey, area, upper0, upper1, percentile);
    b.lowerGrey = bandPercentile(grey, area, lower0, lower1, percentile);
    const int middle0 = area.y + static_cast<int>(0.30 * h);
    const int middle1 = area.y + static_cast<int>(0.70 * h);
    b.middleGrey = bandPercentile(grey, area, middle0, middle1, percentile);
    b.middleDepthMm = 0.5 * (middle0 + middle1 - 2 * area.y) * spacingMm;
    b.upperDepthMm = 0.5 * (upper0 + upper1 - 2 * area.y) * spacingMm;
    b.lowerDepthMm = 0.5 * (lower0 + lower1 - 2 * area.y) * spacingMm;
    return b;
}

AutoGainParams autoGainParamsFromConfig(const config::Config& config) {
    AutoGainParams p;
    p.enabled = config.getBool("ultrasound.auto_gain");
    p.targetGrey = config.getNumber("ultrasound.auto_gain_target_grey");
    p.maxLiftDb = config.getNumber("ultrasound.auto_gain_max_lift_db");
    p.toleranceDb = config.getNumber("ultrasound.auto_gain_tolerance_db");
    p.settleFrames = static_cast<int>(config.getInt("ultrasound.auto_gain_settle_frames"));
    p.averageFrames = static_cast<int>(config.getInt("ultrasound.auto_gain_average_frames"));
    p.stepFrequency = config.getBool("ultrasound.auto_frequency");
    p.noiseMarginDb = config.getNumber("ultrasound.auto_frequency_noise_margin_db");
    p.deepNoiseMarginDb = config.getNumber("ultrasound.auto_frequency_deep_margin_db");
    return p;
}

AutoGain::AutoGain(AutoGainParams params) : params_(params) {}

ReceiverNoise AutoGain::noise() const noexcept {
    return {.liftAtFaceDb = setting_.gainDb,
            .liftDbPerMm = setting_.tgcDbPerCm / 10.0,
            .dynamicRangeDb = params_.dynamicRangeDb,
            .displayGamma = params_.displayGamma};
}

void AutoGain::restart() {
    phase_ = Phase::Waiting;
    setting_ = {};
    levels_ = {};
    frames_ = 0;
    noiseGrey_ = 0;
    frequency_ = 0;
    arteryOverNoiseDb_ = std::numeric_limits<double>::quiet_NaN();
    lowerOverNoiseDb_ = std::numeric_limits<double>::quiet_NaN();
    deep_ = false;
    contactRun_ = 0;
    sum_ = {};
    summed_ = 0;
    skipNext_ = false;
}

void AutoGain::setFrequencies(std::vector<double> frequenciesMhz) {
    frequenciesMhz_ = std::move(frequenciesMhz);
    restart();
}

std::optional<GainSetting> AutoGain::settle() {
    phase_ = Phase::Settled;
    // The receiver's noise at the artery's band's lift, and the band over it (dB above the display's floor:
    // the preset shows the noise's rms level at the floor, kNoiseTailDb below the level one pixel in five of
    // it passes, the band's percentile).
    const auto overNoiseDb = [&](double grey, double depthMm) {
        const double liftDb = setting_.gainDb + setting_.tgcDbPerCm * depthMm / 10.0;
        return params_.dynamicRangeDb * displayLevel(grey, params_.displayGamma) - (liftDb + kNoiseTailDb);
    };
    arteryOverNoiseDb_ = overNoiseDb(levels_.middleGrey, levels_.middleDepthMm);
    lowerOverNoiseDb_ = overNoiseDb(levels_.lowerGrey, levels_.lowerDepthMm);
    const bool deepAtNoise = deep_ && lowerOverNoiseDb_ < params_.deepNoiseMarginDb;
    if (!params_.stepFrequency || frequency_ + 1 >= frequenciesMhz_.size() ||
        (arteryOverNoiseDb_ >= params_.noiseMarginDb && !deepAtNoise)) {
        return std::nullopt;
    }
    return stepDown();  // the artery's band is the noise, or the deep search's
}

std::optional<GainSetting> AutoGain::penetrate() {
    if (!params_.stepFrequency || phase_ != Phase::Settled || frequency_ + 1 >= frequenciesMhz_.size() ||
        !(lowerOverNoiseDb_ < params_.deepNoiseMarginDb)) {
        return std::nullopt;
    }
    deep_ = true;  // and on down while the lower band stays at the noise
    return stepDown();
}

GainSetting AutoGain::stepDown() {
    ++frequency_;
    phase_ = Phase::Adjusting;
    setting_ = {.frequencyMhz = frequenciesMhz_[frequency_]};
    frames_ = 0;
    noiseGrey_ = 0;
    sum_ = {};
    summed_ = 0;
    skipNext_ = true;
    return setting_;
}

std::optional<GainSetting> AutoGain::update(const cv::Mat& grey, const FrameAnalysis& analysis) {
    // In contact: enough of the image above the noise floor (less than the analysis asks to call tissue
    // visible, which a dim subject's image, bright only near the skin, does not reach until the gain is up),
    // and no partial contact.
    const bool inContact = analysis.ok && analysis.contact.tissueFraction >= params_.contactTissueFraction &&
                           !analysis.partialContact.partial;
    if (!params_.enabled || phase_ == Phase::Settled || grey.empty()) {
        return std::nullopt;
    }
    if (!inContact) {
        contactRun_ = 0;
        sum_ = {};
        summed_ = 0;
        return std::nullopt;
    }
    phase_ = Phase::Adjusting;
    // The first frames of a touch show the face still settling into the skin (gel gaps, a light press).
    if (++contactRun_ <= params_.settleFrames) {
        return std::nullopt;
    }
    if (skipNext_) {
        skipNext_ = false;
        return std::nullopt;
    }
    ++frames_;
    const BandLevels b = measureBands(grey, analysis.area.rect, analysis.spacingMm, params_.percentile);
    sum_.upperGrey += b.upperGrey;
    sum_.lowerGrey += b.lowerGrey;
    sum_.middleGrey += b.middleGrey;
    sum_.middleDepthMm = b.middleDepthMm;
    sum_.upperDepthMm = b.upperDepthMm;
    sum_.lowerDepthMm = b.lowerDepthMm;
    if (++summed_ < params_.averageFrames && frames_ < params_.maxFrames) {
        return std::nullopt;
    }
    levels_ = sum_;
    levels_.upperGrey /= summed_;
    levels_.lowerGrey /= summed_;
    levels_.middleGrey /= summed_;
    sum_ = {};
    summed_ = 0;
    // Grey back to dB below white through the display map; a clipped band reads as the floor, so the error
    // is too small and the next frames take the rest.
    const auto db = [&](double g) {
        return params_.dynamicRangeDb * (displayLevel(g, params_.displayGamma) - 1.0);
    };
    const double errUpperDb = db(params_.targetGrey) - db(levels_.upperGrey);
    const double errLowerDb = db(params_.targetGrey) - db(levels_.lowerGrey);
    if (std::abs(errUpperDb) <= params_.toleranceDb && std::abs(errLowerDb) <= params_.toleranceDb) {
        return settle();
    }
    // Lifts at the two bands' depths that would put both on target, each step limited; then the line through
    // them is capped at the face and at the bottom of the image area measured (AutoGainParams::maxLiftDb).
    const double limit = params_.maxStepDb;
    const double f = params_.stepFraction;
    const auto lift = [](const GainSetting& g, double depthMm) {
        return g.gainDb + g.tgcDbPerCm * depthMm / 10.0;
    };
    const double upper = lift(setting_, levels_.upperDepthMm) + std::clamp(f * errUpperDb, -limit, limit);
    const double lower = lift(setting_, levels_.lowerDepthMm) + std::clamp(f * errLowerDb, -limit, limit);
    const double slope =
        (lower - upper) / std::max(1.0, levels_.lowerDepthMm - levels_.upperDepthMm);  // dB/mm
    const double bottomMm = analysis.area.rect.height * analysis.spacingMm;
    const double cap = params_.maxLiftDb;
    const double atFace = std::clamp(upper - slope * levels_.upperDepthMm, -cap, cap);
    const double atBottom = std::clamp(upper + slope * (bottomMm - levels_.upperDepthMm), -cap, cap);
    GainSetting next;
    next.gainDb = atFace;
    next.tgcDbPerCm = (atBottom - atFace) / std::max(0.1, bottomMm / 10.0);
    next.frequencyMhz = setting_.frequencyMhz;
    if (frames_ >= params_.maxFrames || (std::abs(next.gainDb - setting_.gainDb) < 0.1 &&
                                         std::abs(next.tgcDbPerCm - setting_.tgcDbPerCm) < 0.05)) {
        return settle();  // out of frames, or against the cap: hold what it has, or step down
    }
    setting_ = next;
    skipNext_ = true;
    const ReceiverNoise lifted = noise();
    noiseGrey_ = static_cast<int>(std::ceil(std::max(lifted.tailGreyAt(0.0), lifted.tailGreyAt(bottomMm))));
    return setting_;
}

}  // namespace sonopilot::ultrasound
