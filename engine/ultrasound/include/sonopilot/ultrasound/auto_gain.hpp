#pragma once
// Automatic gain and time-gain compensation, as a scanner's "auto optimise" does it once the probe is on the
// skin: tissue should look equally bright at every depth, whatever the patient's attenuation and the preset's
// gain. The seed paper's thresholds (section III) are relative to the image, but below a few grey levels the
// speckle is clipped to black and nothing relative is left; a sonographer would raise the gain first.
//
// Two depth bands of the image area are measured, the upper (from 3 mm below the face to 45% of the depth)
// and the lower (55% to 90%), each by a high percentile of its pixels: a dark lumen or shadow may cover most
// of a band without lowering it, while speckle's bright half sets it. Their errors against the target give an
// overall gain step and a TGC slope step (dB through the display's dynamic range). The controller starts at
// the first frame in full contact, measures on contact frames only (not the first few of a touch, and each
// step on the mean of a few frames), and settles once both bands are within the tolerance (or after a frame
// budget); then it holds, so that the gain does not move under the intima search's scores. Where the
// receiver's noise is what makes a band dark, more gain only lifts the noise: the lift is capped. Then, where
// the scanner offers a lower transmit frequency, the controller does what a sonographer does with a deep or
// strongly attenuating neck (the penetration preset): attenuation in dB is proportional to the frequency, so
// a lower one brings the deep echoes up out of the noise, at a coarser resolution. It steps down one
// frequency at a time, starting the gain over from the preset at each, while the artery's band (30-70% of the
// depth, where the CCA lies), settled, is still no brighter than the noise; otherwise the image is analysed
// as it is. (Testing the lower band instead stepped 51 of the hard 120 down, many of them with a shallow
// artery that showed well at the preset.) The noise's mean level at the setting goes to the analysis too
// (noise()), by depth, which takes it out of the CCA's wall-to-lumen ratio.

#include <cstddef>
#include <limits>
#include <optional>
#include <vector>

#include <opencv2/core/mat.hpp>

#include "sonopilot/ultrasound/receiver_noise.hpp"
#include "sonopilot/ultrasound/results.hpp"

namespace sonopilot::config {
class Config;
}

namespace sonopilot::ultrasound {

struct AutoGainParams {
    bool enabled = true;
    /// The bands' target, grey level of their `percentile`. 60 is the middle of the real development images'
    /// upper band (43-107 at the 80th percentile, `../shared/data/carotid-cy`).
    double targetGrey = 60.0;
    double percentile = 0.80;
    /// The display's map from echo level to grey: log compression over this range, then this gamma
    /// (grey = 255 ((dB + range) / range)^gamma), so that a grey level can be read back as dB.
    double dynamicRangeDb = 60.0;
    double displayGamma = 1.8;
    /// Either band may stay this far from the target untouched: the preset is the sonographer's, changed only
    /// where the image is clearly too dark or too bright. With 2 dB the default cohort's images changed
    /// enough to cost 3 of its 30 holds, and with 4 dB a typical subject's deep band (darker than its upper
    /// one, as in the real images) still moved its gain; 6 dB leaves the default cohort's presets alone.
    double toleranceDb = 6.0;
    /// A frame counts as in contact from this fraction of the image area above the noise floor: a dim
    /// subject's image, bright only near the skin, shows 16-30% in contact, the probe in air 3-8%.
    double contactTissueFraction = 0.15;
    int maxFrames = 40;         ///< contact frames measured to settle in; then it holds wherever it got to
    int settleFrames = 4;       ///< frames of each touch not measured: the face still settling into the skin
    int averageFrames = 3;      ///< frames whose levels are averaged for each step
    double stepFraction = 0.8;  ///< of the measured error applied per frame (the bands clip, so it iterates)
    double maxStepDb = 12.0;
    /// |gain + TGC x depth| over the image area of the frame measured, over the preset. More lifts the
    /// receiver's noise into the lumen (at +16 dB its mean shows near grey 23 where the preset shows it
    /// black, at +24 dB near grey 50). On the first 60 hard subjects 12 dB held 21, 16 dB 25 and 20 dB 23,
    /// before the analysis took the noise out of the wall ratio; with it, and the sequence since, 20 dB holds
    /// the hard 120 391 times over four draws against 380 at 16 dB (the default 100 99 either way).
    /// Where the deep part is still black the area found ends early, and the lift below it may grow past the
    /// cap (capping at the frame's bottom instead cost a default subject, whose dim deep tissue it
    /// brightened).
    double maxLiftDb = 20.0;
    /// Step the transmit frequency down where the artery's band is at the noise (the scanner must offer
    /// frequencies: setFrequencies).
    bool stepFrequency = true;
    /// The artery's band counts as noise while its level lies less than this above the level the receiver's
    /// noise alone reaches there (both at `percentile`, at the band's lift). Tissue as strong as the noise
    /// lifts the band 3 dB over it.
    double noiseMarginDb = 4.0;
    /// When the sequence images deeper after a search angle that found no artery (penetrate()): one frequency
    /// down where the settled lower band (55-90% of the depth) lay less than this above the noise (0: never).
    double deepNoiseMarginDb = 3.0;
};

/// From `ultrasound.auto_gain*`.
[[nodiscard]] AutoGainParams autoGainParamsFromConfig(const config::Config& config);

/// The receive gain the controller asks of the scanner, over its preset.
struct GainSetting {
    double gainDb = 0.0;
    double tgcDbPerCm = 0.0;
    std::optional<double> frequencyMhz;  ///< none: the scanner's preset
};

struct BandLevels {
    double upperGrey = 0.0;
    double lowerGrey = 0.0;
    double upperDepthMm = 0.0;  ///< the bands' centres below the face
    double lowerDepthMm = 0.0;
    double middleGrey = 0.0;  ///< 30% to 70% of the depth, where the CCA lies: what the frequency is for
    double middleDepthMm = 0.0;
};

/// The bands' levels in the frame's image area (spacing in mm per pixel).
[[nodiscard]] BandLevels measureBands(const cv::Mat& grey, const cv::Rect& area, double spacingMm,
                                      double percentile);

class AutoGain {
public:
    enum class Phase { Waiting, Adjusting, Settled };

    explicit AutoGain(AutoGainParams params = {});

    /// Feeds one analysed frame; returns the setting to apply from the next frame on, when it changes.
    [[nodiscard]] std::optional<GainSetting> update(const cv::Mat& grey, const FrameAnalysis& analysis);
    /// Starts over from the preset (a new patient, or the operator asks again).
    void restart();
    /// The transmit frequencies the scanner offers, the preset's first and then downwards (empty: it offers
    /// none, and the frequency is never changed). Starts over from the preset.
    void setFrequencies(std::vector<double> frequenciesMhz);
    /// How far the settled artery's band lay above the noise's level, dB (what the frequency step tests); NaN
    /// before it settled.
    [[nodiscard]] double arteryBandOverNoiseDb() const noexcept { return arteryOverNoiseDb_; }
    /// The same for the lower band (what penetrate() tests).
    [[nodiscard]] double lowerBandOverNoiseDb() const noexcept { return lowerOverNoiseDb_; }
    /// The sequence found no artery at the first search angle and images deeper (the artery may lie in the
    /// lower band or below it): settled, where that band lay within deepNoiseMarginDb of the noise and a
    /// lower frequency is left, steps down to it, the gain over again from the preset, and returns the
    /// setting to apply; and on down, settling at each, while that band stays within the margin. (Our
    /// addition: testing the lower band from the start stepped many subjects down whose shallow artery showed
    /// well at the preset.)
    [[nodiscard]] std::optional<GainSetting> penetrate();

    [[nodiscard]] Phase phase() const noexcept { return phase_; }
    [[nodiscard]] const GainSetting& setting() const noexcept { return setting_; }
    [[nodiscard]] const BandLevels& lastLevels() const noexcept { return levels_; }
    [[nodiscard]] int framesUsed() const noexcept { return frames_; }
    /// The grey level the receiver's noise reaches at the present setting where it lifts the noise (the
    /// level one pixel in five of the noise passes at the preset, lifted by the largest lift in the image);
    /// 0 at or below the preset.
    [[nodiscard]] int noiseGrey() const noexcept { return noiseGrey_; }
    /// The receiver's noise at the present setting, by depth (what a lumen shows there).
    [[nodiscard]] ReceiverNoise noise() const noexcept;

private:
    /// Settles with the levels measured last; or, where the artery's band is the noise and a lower frequency
    /// is left, steps down to it and returns the setting to apply.
    [[nodiscard]] std::optional<GainSetting> settle();
    /// One frequency down, the gain over again from the preset there.
    GainSetting stepDown();

    AutoGainParams params_;
    Phase phase_ = Phase::Waiting;
    GainSetting setting_;
    BandLevels levels_;
    int frames_ = 0;
    int noiseGrey_ = 0;
    std::vector<double> frequenciesMhz_;
    std::size_t frequency_ = 0;  // index into frequenciesMhz_
    double arteryOverNoiseDb_ = std::numeric_limits<double>::quiet_NaN();
    double lowerOverNoiseDb_ = std::numeric_limits<double>::quiet_NaN();
    bool deep_ = false;   // penetrate() stepped down: the lower band too sets the frequency
    int contactRun_ = 0;  // consecutive frames in contact
    BandLevels sum_;      // levels summed over the frames of the present step
    int summed_ = 0;
    bool skipNext_ = false;  // the frame after a change may have been formed before it took effect
};

}  // namespace sonopilot::ultrasound
