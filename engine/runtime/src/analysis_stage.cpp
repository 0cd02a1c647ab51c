#include "sonopilot/runtime/analysis_stage.hpp"

#include "sonopilot/core/log.hpp"

namespace sonopilot::runtime {
namespace {
constexpr log::Category kLog{"runtime"};
}

AnalysisStage::AnalysisStage(ultrasound::AnalysisParams params, ultrasound::AutoGainParams gain)
    : analyzer_(params), gain_(gain) {}

sequence::ImageFeedback AnalysisStage::process(const devices::ReadResult& frame,
                                               devices::UltrasoundSource& source, double analysedS,
                                               const sequence::AnalysisCue& cue) {
    sequence::ImageFeedback feedback = process(frame, source.spacingMm(), analysedS, cue);
    if (last_ == nullptr || !source.takesImagingSettings()) {
        return feedback;
    }
    if (!frequenciesAsked_) {
        frequenciesAsked_ = true;
        gain_.setFrequencies(source.frequenciesMhz());
    }
    const auto before = gain_.phase();
    const std::optional<double> frequencyBefore = gain_.setting().frequencyMhz;
    const int framesBefore = gain_.framesUsed();
    // A depth the sequence asks is set once, with the gain the scanner has; the gain's later settings carry
    // the depth the scanner took. A scanner that refuses the depth keeps its own, and the gain still applies.
    std::optional<devices::ImagingSettings> settings;
    if (cue.imagingDepthMm != askedDepthMm_) {
        askedDepthMm_ = cue.imagingDepthMm;
        const auto& g = gain_.setting();
        settings = devices::ImagingSettings{.gainDb = g.gainDb,
                                            .tgcDbPerCm = g.tgcDbPerCm,
                                            .frequencyMhz = g.frequencyMhz,
                                            .depthMm = cue.imagingDepthMm};
        if (cue.imagingDepthMm) {
            kLog.log(log::Level::Info, "imaging depth %.0f mm, at the sequence's request",
                     *cue.imagingDepthMm);
            // Deeper after an angle without the artery: the deep tissue at the noise asks a lower frequency.
            if (const auto lower = gain_.penetrate()) {
                kLog.log(
                    log::Level::Info,
                    "auto gain: the deep tissue is at the receiver's noise (%.1f dB over it at %.0f mm): "
                    "transmit frequency down to %.2f MHz for the deep search, gain from the preset",
                    gain_.lowerBandOverNoiseDb(), gain_.lastLevels().lowerDepthMm,
                    lower->frequencyMhz.value_or(0.0));
                settings->gainDb = lower->gainDb;
                settings->tgcDbPerCm = lower->tgcDbPerCm;
                settings->frequencyMhz = lower->frequencyMhz;
            }
        } else {
            kLog.log(log::Level::Info, "imaging depth back to the preset's, at the sequence's request");
        }
    }
    if (const auto setting = gain_.update(frame.frame.grey, *last_)) {
        if (setting->frequencyMhz != frequencyBefore) {
            const auto& b = gain_.lastLevels();
            kLog.log(log::Level::Info,
                     "auto gain: the tissue at the artery's depths is at the receiver's noise (grey %.0f at "
                     "%.0f mm, %.1f dB over it, after %d frames): transmit frequency down to %.2f MHz, gain "
                     "from the preset",
                     b.middleGrey, b.middleDepthMm, gain_.arteryBandOverNoiseDb(), framesBefore,
                     setting->frequencyMhz.value_or(0.0));
        }
        settings = devices::ImagingSettings{.gainDb = setting->gainDb,
                                            .tgcDbPerCm = setting->tgcDbPerCm,
                                            .frequencyMhz = setting->frequencyMhz,
                                            .depthMm = settings ? settings->depthMm : depthMm_};
    }
    if (settings) {
        bool taken = source.setImaging(*settings);
        if (!taken && settings->depthMm != depthMm_) {
            kLog.log(log::Level::Warn, "the B-mode source refused the imaging depth asked: keeping its own");
            settings->depthMm = depthMm_;
            taken = source.setImaging(*settings);
        }
        if (taken) {
            depthMm_ = settings->depthMm;
            analyzer_.setNoiseGrey(gain_.noiseGrey());
            analyzer_.setReceiverNoise(gain_.noise());
        } else {
            kLog.log(log::Level::Warn, "the B-mode source refused gain, TGC or frequency settings");
        }
    }
    if (before != gain_.phase() && gain_.phase() == ultrasound::AutoGain::Phase::Settled) {
        const auto& g = gain_.setting();
        const auto& b = gain_.lastLevels();
        kLog.log(log::Level::Info,
                 "auto gain settled after %d frames: gain %+.1f dB, TGC %+.2f dB/cm over the preset%s "
                 "(tissue at grey %.0f at %.0f mm, %.0f at %.0f mm; %.1f dB over the noise at %.0f mm)",
                 gain_.framesUsed(), g.gainDb, g.tgcDbPerCm, g.frequencyMhz ? ", at a lower frequency" : "",
                 b.upperGrey, b.upperDepthMm, b.lowerGrey, b.lowerDepthMm, gain_.arteryBandOverNoiseDb(),
                 b.middleDepthMm);
    }
    return feedback;
}

sequence::ImageFeedback AnalysisStage::process(const devices::ReadResult& frame,
                                               std::optional<double> spacingMm, double analysedS,
                                               const sequence::AnalysisCue& cue) {
    const std::uint32_t scanEpoch = cue.scanEpoch;
    analyzer_.setFollowDepth(cue.followDepthMm);
    analyzer_.setAvoidDepth(cue.avoidDepthMm);
    // The near wall's layers have no reader here; the far wall's only while the sequence reads the score.
    analyzer_.setWallLayersWanted(cue.intimaWanted ? ultrasound::WallLayersWanted::Far
                                                   : ultrasound::WallLayersWanted::None);
    if (scanEpoch != epoch_) {
        epoch_ = scanEpoch;
        tracker_.reset();
    }
    const ultrasound::PartialCcaResult none;
    if (frame.status != devices::ReadStatus::Ok) {
        ++corrupt_;
        // Log the first of a run, and then every hundredth, so a broken stream does not flood the log.
        if (corrupt_ % 100 == 1) {
            kLog.log(log::Level::Warn, "corrupt B-mode frame %llu: %s (%llu so far)",
                     static_cast<unsigned long long>(frame.frame.index), frame.error.c_str(),
                     static_cast<unsigned long long>(corrupt_));
        }
        analyzer_.resetStream();
        motion_.reset();
        last_ = nullptr;
        return sequence::feedbackFrom(ultrasound::FrameAnalysis{}, none, frame.frame.index, frame.frame.tS,
                                      analysedS, cue);
    }
    const ultrasound::FrameAnalysis& a = analyzer_.analyze(frame.frame.grey, spacingMm);
    last_ = &a;
    if (!a.ok) {
        motion_.reset();
        ++corrupt_;
        if (corrupt_ % 100 == 1) {
            kLog.log(log::Level::Warn, "B-mode frame %llu cannot be analysed: %s",
                     static_cast<unsigned long long>(frame.frame.index), a.error != nullptr ? a.error : "?");
        }
        return sequence::feedbackFrom(a, none, frame.frame.index, frame.frame.tS, analysedS, cue);
    }
    sequence::ImageFeedback feedback =
        sequence::feedbackFrom(a, tracker_.update(a), frame.frame.index, frame.frame.tS, analysedS, cue);
    if (!cue.slideWanted) {
        motion_.reset();
        return feedback;
    }
    const auto shift = motion_.update(frame.frame.grey, a.area.rect,
                                      a.spacingKnown ? std::optional(a.spacingMm) : std::nullopt);
    feedback.tissueAlongMm = shift ? shift->alongMm : std::nullopt;
    return feedback;
}

}  // namespace sonopilot::runtime
