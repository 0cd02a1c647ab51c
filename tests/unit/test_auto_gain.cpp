// The scanner's automatic gain and TGC (ultrasound::AutoGain) in closed loop with the virtual scanner, and
// the analysis stage's use of it: dim, bright and strongly attenuating subjects are brought to the target, a
// subject already as the preset wants it is left alone, the amplified noise of a lifted probe is not taken
// for skin contact, and a source that takes no settings is not asked.

#include <QtTest>

#include <cmath>

#include <opencv2/core.hpp>

#include "sonopilot/runtime/analysis_stage.hpp"
#include "sonopilot/sim/anatomy.hpp"
#include "sonopilot/sim/ultrasound_source.hpp"
#include "sonopilot/ultrasound/analyzer.hpp"
#include "sonopilot/ultrasound/auto_gain.hpp"

using namespace sonopilot;

namespace {

// Grey level to dB below white through the virtual scanner's display map (60 dB, gamma 1.8).
double dbOf(double grey, const ultrasound::AutoGainParams& p) {
    return p.dynamicRangeDb * (std::pow(std::clamp(grey, 0.0, 255.0) / 255.0, 1.0 / p.displayGamma) - 1.0);
}

struct Settled {
    ultrasound::AutoGain::Phase phase;
    ultrasound::GainSetting setting;
    ultrasound::BandLevels after;  // measured on a frame taken with the final setting
    int noiseGrey;
};

Settled settle(sim::SimUltrasoundSource& source, ultrasound::AutoGain& gain, int frames) {
    ultrasound::BModeAnalyzer analyzer;
    for (int i = 0; i < frames && gain.phase() != ultrasound::AutoGain::Phase::Settled; ++i) {
        const devices::ReadResult r = source.next();
        const ultrasound::FrameAnalysis& a = analyzer.analyze(r.frame.grey, source.spacingMm());
        if (const auto s = gain.update(r.frame.grey, a)) {
            if (!source.setImaging(
                    {.gainDb = s->gainDb, .tgcDbPerCm = s->tgcDbPerCm, .frequencyMhz = s->frequencyMhz})) {
                qFatal("the virtual scanner refused settings");
            }
        }
    }
    const devices::ReadResult r = source.next();
    const ultrasound::FrameAnalysis& a = analyzer.analyze(r.frame.grey, source.spacingMm());
    return {gain.phase(), gain.setting(),
            ultrasound::measureBands(r.frame.grey, a.area.rect, a.spacingMm,
                                     ultrasound::AutoGainParams{}.percentile),
            gain.noiseGrey()};
}

// A stream that takes no settings, and counts the times it was asked anyway.
class FixedGainSource final : public devices::UltrasoundSource {
public:
    explicit FixedGainSource(const sim::Subject& s) : inner_(s) {
        inner_.setProbePose(sim::probeOverCca(s, 0.0, -2.0));
    }
    [[nodiscard]] std::string_view backend() const override { return "fixed"; }
    [[nodiscard]] devices::ReadResult next() override { return inner_.next(); }
    [[nodiscard]] std::optional<double> spacingMm() const override { return inner_.spacingMm(); }
    [[nodiscard]] bool setImaging(const devices::ImagingSettings& /*settings*/) override {
        ++asked;
        return false;
    }
    int asked = 0;

private:
    sim::SimUltrasoundSource inner_;
};

}  // namespace

class TestAutoGain : public QObject {
    Q_OBJECT

private slots:
    void bringsTissueToTheTarget_data() {
        QTest::addColumn<double>("presetGainDb");
        QTest::addColumn<double>("attenuation");
        QTest::addColumn<int>("expectGainSign");  // of the overall change: -1 or +1; 0: either
        QTest::addColumn<bool>("expectTgcUp");
        QTest::addColumn<bool>("expectCap");  // the deep band needs more than the lift cap allows
        QTest::addColumn<double>("maxLiftDb");
        const double cap = ultrasound::AutoGainParams{}.maxLiftDb;
        QTest::newRow("dim preset, -12 dB") << -12.0 << 0.6 << 1 << false << false << cap;
        QTest::newRow("bright preset, +10 dB") << 10.0 << 0.6 << -1 << false << false << cap;
        QTest::newRow("attenuation 0.75 dB/cm/MHz") << 0.0 << 0.75 << 0 << true << false << cap;
        QTest::newRow("attenuation 1.0 dB/cm/MHz") << 0.0 << 1.0 << 0 << true << false << cap;
        QTest::newRow("attenuation 1.2 dB/cm/MHz") << 0.0 << 1.2 << 0 << true << false << cap;
        QTest::newRow("attenuation 1.2 dB/cm/MHz, beyond a 16 dB cap")
            << 0.0 << 1.2 << 0 << true << true << 16.0;
    }
    void bringsTissueToTheTarget() {
        QFETCH(double, presetGainDb);
        QFETCH(double, attenuation);
        QFETCH(int, expectGainSign);
        QFETCH(bool, expectTgcUp);
        QFETCH(bool, expectCap);
        QFETCH(double, maxLiftDb);
        sim::Subject s;
        s.gainDb = presetGainDb;
        s.attenuationDbCmMhz = attenuation;
        sim::SimUltrasoundSource source(s);
        source.setProbePose(sim::probeOverCca(s, 0.0, -2.0));
        ultrasound::AutoGainParams p;
        p.maxLiftDb = maxLiftDb;
        sim::SimUltrasoundSource untouched(s);
        untouched.setProbePose(sim::probeOverCca(s, 0.0, -2.0));
        ultrasound::AutoGain none(ultrasound::AutoGainParams{.enabled = false});
        const Settled before = settle(untouched, none, 1);
        ultrasound::AutoGain gain(p);
        const Settled r = settle(source, gain, 2 * p.maxFrames);
        QCOMPARE(r.phase, ultrasound::AutoGain::Phase::Settled);
        qInfo(
            "gain %+.1f dB, TGC %+.2f dB/cm; tissue at grey %.0f -> %.0f (%.0f mm) and %.0f -> %.0f (%.0f "
            "mm), "
            "target %.0f",
            r.setting.gainDb, r.setting.tgcDbPerCm, before.after.upperGrey, r.after.upperGrey,
            r.after.upperDepthMm, before.after.lowerGrey, r.after.lowerGrey, r.after.lowerDepthMm,
            p.targetGrey);
        if (expectGainSign != 0) {
            QVERIFY(r.setting.gainDb * expectGainSign > 3.0);
        }
        if (expectTgcUp) {
            QVERIFY(r.setting.tgcDbPerCm > 1.0);
        }
        const double target = dbOf(p.targetGrey, p);
        QVERIFY2(std::abs(dbOf(r.after.upperGrey, p) - target) <= p.toleranceDb + 1.0,
                 "upper band off target");
        QVERIFY(std::abs(r.setting.gainDb) <= p.maxLiftDb);  // the lift at the face
        if (expectCap) {
            // As far as the cap allows: the deep band brighter than the preset showed it, short of the
            // target.
            QVERIFY(r.after.lowerGrey > before.after.lowerGrey + 5.0);
            QVERIFY(dbOf(r.after.lowerGrey, p) < target - p.toleranceDb);
        } else {
            QVERIFY2(std::abs(dbOf(r.after.lowerGrey, p) - target) <= p.toleranceDb + 1.0,
                     "lower band off target");
        }
        // The scanner the source models took exactly what was asked.
        QCOMPARE(source.imaging().gainDb, r.setting.gainDb);
        QCOMPARE(source.imaging().tgcDbPerCm, r.setting.tgcDbPerCm);
    }

    // Where the artery's band (30-70% of the depth) stays at the receiver's noise with the gain at its cap,
    // the frequency steps down (a penetration preset), one step at a time, until the tissue there shows over
    // the noise; a subject whose tissue shows, or a controller told not to, keeps the preset's frequency.
    void anArteryBandAtTheNoiseStepsTheFrequencyDown_data() {
        QTest::addColumn<double>("presetGainDb");
        QTest::addColumn<double>("attenuation");
        QTest::addColumn<double>("fatMm");
        QTest::addColumn<bool>("stepFrequency");
        QTest::addColumn<double>("expectMhz");  // 0: the preset's, left unset
        QTest::newRow("the built-in subject") << 0.0 << 0.65 << 5.0 << true << 0.0;
        QTest::newRow("dim preset, -12 dB: gain is enough") << -12.0 << 0.65 << 5.0 << true << 0.0;
        QTest::newRow("attenuation 1.1 dB/cm/MHz: one step") << 0.0 << 1.1 << 5.0 << true << 10.25;
        QTest::newRow("attenuation 1.3 dB/cm/MHz: two") << 0.0 << 1.3 << 5.0 << true << 7.5;
        QTest::newRow("attenuation 1.2, preset -8 dB: the bottom, still dim")
            << -8.0 << 1.2 << 5.0 << true << 7.5;
        QTest::newRow("attenuation 1.2, not allowed to step") << 0.0 << 1.2 << 5.0 << false << 0.0;
    }
    void anArteryBandAtTheNoiseStepsTheFrequencyDown() {
        QFETCH(double, presetGainDb);
        QFETCH(double, attenuation);
        QFETCH(double, fatMm);
        QFETCH(bool, stepFrequency);
        QFETCH(double, expectMhz);
        sim::Subject s;
        s.gainDb = presetGainDb;
        s.attenuationDbCmMhz = attenuation;
        s.fatMm = fatMm;
        const auto pose = sim::probeOverCca(s, 0.0, -2.0);
        ultrasound::AutoGainParams p;
        p.stepFrequency = stepFrequency;
        // The gain alone, at the preset's frequency: what the artery's band reaches over the noise there.
        sim::SimUltrasoundSource fixedFrequency(s);
        fixedFrequency.setProbePose(pose);
        ultrasound::AutoGain gainOnly(p);
        const Settled atPreset = settle(fixedFrequency, gainOnly, 4 * p.maxFrames);
        sim::SimUltrasoundSource source(s);
        source.setProbePose(pose);
        ultrasound::AutoGain gain(p);
        gain.setFrequencies(source.frequenciesMhz());
        const Settled r = settle(source, gain, 4 * p.maxFrames);
        qInfo(
            "%s: artery's band %.1f dB over the noise at 13 MHz, %.1f dB at %.2f MHz (gain %+.1f, TGC %+.2f)",
            QTest::currentDataTag(), gainOnly.arteryBandOverNoiseDb(), gain.arteryBandOverNoiseDb(),
            r.setting.frequencyMhz.value_or(13.0), r.setting.gainDb, r.setting.tgcDbPerCm);
        QCOMPARE(r.phase, ultrasound::AutoGain::Phase::Settled);
        QCOMPARE(r.setting.frequencyMhz.value_or(0.0), expectMhz);
        QCOMPARE(source.imaging().frequencyMhz.value_or(0.0), expectMhz);  // the scanner took it
        if (expectMhz == 0.0) {
            QCOMPARE(r.setting.gainDb, atPreset.setting.gainDb);  // the same as without frequencies
            QCOMPARE(r.setting.tgcDbPerCm, atPreset.setting.tgcDbPerCm);
            QVERIFY(!stepFrequency || gain.arteryBandOverNoiseDb() >= p.noiseMarginDb);
        } else {
            // Stepped because the preset's frequency left the artery's band at the noise, and stopped where
            // it shows (or at the probe band's bottom); the band further over the noise than the gain alone
            // got it.
            QVERIFY(gainOnly.arteryBandOverNoiseDb() < p.noiseMarginDb);
            QVERIFY(gain.arteryBandOverNoiseDb() > gainOnly.arteryBandOverNoiseDb() + 1.0);
            if (expectMhz > source.frequenciesMhz().back()) {
                QVERIFY(gain.arteryBandOverNoiseDb() >= p.noiseMarginDb);
            }
        }
    }

    // When a search angle found no artery and the sequence images deeper, the analysis stage asks the auto
    // gain for a lower frequency where the deep band lay near the noise at the settled one: the artery's band
    // (what the first step tests) may show well while a deep artery's far wall is in the noise.
    void aDeepSearchStepsTheFrequencyDownWhereTheDeepBandIsAtTheNoise_data() {
        QTest::addColumn<double>("attenuation");
        QTest::addColumn<double>("deepMarginDb");
        QTest::addColumn<bool>("expectStep");
        QTest::newRow("attenuation 1.05: the deep band at the noise") << 1.05 << 3.0 << true;
        QTest::newRow("attenuation 1.05, the deep test off") << 1.05 << 0.0 << false;
        QTest::newRow("the built-in subject: the deep band shows") << 0.65 << 3.0 << false;
    }
    void aDeepSearchStepsTheFrequencyDownWhereTheDeepBandIsAtTheNoise() {
        QFETCH(double, attenuation);
        QFETCH(double, deepMarginDb);
        QFETCH(bool, expectStep);
        sim::Subject s;
        s.attenuationDbCmMhz = attenuation;
        s.ccaDepthMm = 30.0;
        ultrasound::AutoGainParams p;
        p.deepNoiseMarginDb = deepMarginDb;
        runtime::AnalysisStage stage({}, p);
        sim::SimUltrasoundSource scanner(s);
        scanner.setProbePose(sim::probeOverCca(s, 0.0, -2.0));
        const auto run = [&](std::optional<double> depthMm, int frames) {
            for (int i = 0;
                 i < frames && (depthMm || stage.autoGain().phase() != ultrasound::AutoGain::Phase::Settled);
                 ++i) {
                (void)stage.process(scanner.next(), scanner, 0.05 * i, {.imagingDepthMm = depthMm});
            }
        };
        run(std::nullopt, 4 * p.maxFrames);
        const auto& gain = stage.autoGain();
        QCOMPARE(gain.phase(), ultrasound::AutoGain::Phase::Settled);
        const double artery = gain.arteryBandOverNoiseDb();
        const double deep = gain.lowerBandOverNoiseDb();
        qInfo("%s: at %.2f MHz the artery's band %.1f dB over the noise, the deep band %.1f dB",
              QTest::currentDataTag(), gain.setting().frequencyMhz.value_or(13.0), artery, deep);
        QVERIFY(artery >= p.noiseMarginDb);  // the first step left the preset's frequency
        QVERIFY(!gain.setting().frequencyMhz);
        run(50.0, 1);  // the deep search asks its image
        QCOMPARE(scanner.imaging().depthMm.value_or(0.0), 50.0);
        QCOMPARE(scanner.imaging().frequencyMhz.has_value(), expectStep);
        // The rows test what they say: the deep band within the default margin exactly where they say so.
        const bool deepAtNoise = deep < ultrasound::AutoGainParams{}.deepNoiseMarginDb;
        QCOMPARE(deepAtNoise, attenuation > 0.9);
        if (expectStep) {
            QVERIFY(*scanner.imaging().frequencyMhz < sim::ProbeSpec{}.frequencyMhz);
            run(50.0, 4 * p.maxFrames);
            QCOMPARE(gain.phase(), ultrasound::AutoGain::Phase::Settled);
            QVERIFY2(gain.lowerBandOverNoiseDb() > deep + 1.0,
                     qPrintable(QString::number(gain.lowerBandOverNoiseDb())));
        }
    }

    // Where the gain lifted the receiver's noise into the image, a lumen shows the noise, not black: the
    // analysis takes the noise's mean out of the wall-to-lumen ratio, so that a dim subject's artery, walls
    // well above the noise, is still a vessel. (A dark gap in such an image, 6 or 9 mm deep, showed only as
    // pieces too short across the image, rejected before the wall test; so no row here shows the wall
    // contrast telling a gap from a vessel under the noise correction.)
    void theLiftedNoiseIsTakenOutOfTheWallRatio() {
        sim::Subject s;
        s.gainDb = -12.0;  // deep under much fat, in strongly attenuating tissue: the gain at its cap
        s.attenuationDbCmMhz = 1.1;
        s.fatMm = 14.0;
        s.ccaDepthMm = 32.0;
        sim::SimUltrasoundSource source(s);
        source.setProbePose(sim::probeOverCca(s, 0.0, -2.0));
        ultrasound::AutoGain gain;
        gain.setFrequencies(source.frequenciesMhz());
        const Settled r = settle(source, gain, 4 * ultrasound::AutoGainParams{}.maxFrames);
        const double noiseAtCca = gain.noise().meanGreyAt(s.ccaDepthMm);
        QVERIFY(noiseAtCca > 5.0);          // the gain lifted the noise into the image
        QVERIFY(noiseAtCca < r.noiseGrey);  // below the level one pixel in five of it passes
        const devices::ReadResult frame = source.next();
        ultrasound::BModeAnalyzer told;
        told.setNoiseGrey(gain.noiseGrey());
        told.setReceiverNoise(gain.noise());
        ultrasound::BModeAnalyzer untold;
        untold.setNoiseGrey(gain.noiseGrey());
        const ultrasound::CcaResult withNoise = told.analyze(frame.frame.grey, source.spacingMm()).cca;
        const ultrasound::CcaResult raw = untold.analyze(frame.frame.grey, source.spacingMm()).cca;
        const sim::RenderedFrame& truth = source.lastFrame();
        const auto why = [](const ultrasound::CcaResult& c) { return c.reason != nullptr ? c.reason : "-"; };
        qInfo(
            "at %.2f MHz, noise mean grey %.1f at the CCA: CCA %d with the noise taken out (%s), %d without "
            "(%s)",
            r.setting.frequencyMhz.value_or(13.0), noiseAtCca, withNoise.cca ? 1 : 0, why(withNoise),
            raw.cca ? 1 : 0, why(raw));
        QVERIFY2(!raw.cca, "the raw ratio already finds it: the test shows nothing");
        QVERIFY2(withNoise.cca, "the dim artery missed");
        const double depthMm =
            (static_cast<double>(withNoise.candidates.front().centre.y) - truth.imageArea.y) *
            *source.spacingMm();
        QVERIFY2(truth.showsCcaAt(depthMm), "a vessel other than the CCA");
    }

    // What the analysis takes out of the wall ratio is what the receiver's noise shows: with the probe in the
    // air the image is the noise alone, and its mean grey at each depth is the noise model's there, whatever
    // the gain and TGC. (The map of the noise's log-mean level, the model before, gave 17 grey levels where
    // a 16 dB lift shows 29: the display's map is convex, and the mean of the map is above the map of the
    // mean.) The model's noise is a receiver's, Gaussian; the virtual probe draws each part uniform (a
    // cheaper draw, with a narrower spread of the envelope's level), which shows some 8% brighter.
    void theNoiseModelIsTheNoisesGreyAtEveryDepth_data() {
        QTest::addColumn<double>("gainDb");
        QTest::addColumn<double>("tgcDbPerCm");
        QTest::newRow("+8 dB") << 8.0 << 0.0;
        QTest::newRow("+16 dB") << 16.0 << 0.0;
        QTest::newRow("+4 dB, +4 dB/cm") << 4.0 << 4.0;
        QTest::newRow("+22 dB, -3 dB/cm") << 22.0 << -3.0;
    }
    void theNoiseModelIsTheNoisesGreyAtEveryDepth() {
        QFETCH(double, gainDb);
        QFETCH(double, tgcDbPerCm);
        const sim::Subject s;
        sim::SimUltrasoundSource source(s);
        source.setProbePose(sim::probeOverCca(s, 0.0, 15.0));  // in the air, 15 mm above the skin
        QVERIFY(source.setImaging({.gainDb = gainDb, .tgcDbPerCm = tgcDbPerCm}));
        const devices::ReadResult frame = source.next();
        const cv::Rect area = source.lastFrame().imageArea;
        const double spacing = *source.spacingMm();
        const ultrasound::AutoGainParams p;
        const ultrasound::ReceiverNoise noise{.liftAtFaceDb = gainDb,
                                              .liftDbPerMm = tgcDbPerCm / 10.0,
                                              .dynamicRangeDb = p.dynamicRangeDb,
                                              .displayGamma = p.displayGamma};
        for (const double depthMm : {8.0, 20.0, 32.0}) {
            const int y = area.y + static_cast<int>(std::lround(depthMm / spacing));
            const cv::Rect band(area.x, y - 5, area.width, 11);
            const double shown = cv::mean(frame.frame.grey(band))[0];
            const double model = noise.meanGreyAt(depthMm);
            qInfo("%.0f mm: the noise shows grey %.1f, the model %.1f", depthMm, shown, model);
            QVERIFY2(model > 3.0, "the lift leaves the noise black: the row shows nothing");
            QVERIFY2(
                std::abs(shown - model) <= 0.08 * model + 0.5,
                qPrintable(
                    QString("%1 mm: grey %2 against the model's %3").arg(depthMm).arg(shown).arg(model)));
        }
    }

    void aPresetThatShowsTissueWellIsLeftAlone() {
        const sim::Subject s;  // the built-in subject: preset gain and TGC match it
        sim::SimUltrasoundSource source(s);
        source.setProbePose(sim::probeOverCca(s, 0.0, -2.0));
        ultrasound::AutoGain gain;
        const Settled r = settle(source, gain, 10);
        QCOMPARE(r.phase, ultrasound::AutoGain::Phase::Settled);
        QCOMPARE(r.setting.gainDb, 0.0);
        QCOMPARE(r.setting.tgcDbPerCm, 0.0);
        QCOMPARE(gain.framesUsed(), ultrasound::AutoGainParams{}.averageFrames);  // one look was enough
    }

    void waitsForContactAndHoldsOnceSettled() {
        sim::Subject s;
        s.gainDb = -12.0;
        sim::SimUltrasoundSource source(s);
        source.setProbePose(sim::probeOverCca(s, 0.0, 10.0));  // 10 mm above the skin: air
        ultrasound::AutoGain gain;
        ultrasound::BModeAnalyzer analyzer;
        for (int i = 0; i < 5; ++i) {
            const devices::ReadResult r = source.next();
            QVERIFY(!gain.update(r.frame.grey, analyzer.analyze(r.frame.grey, source.spacingMm())));
        }
        QCOMPARE(gain.phase(), ultrasound::AutoGain::Phase::Waiting);
        source.setProbePose(sim::probeOverCca(s, 0.0, -2.0));
        const Settled r = settle(source, gain, 60);
        QCOMPARE(r.phase, ultrasound::AutoGain::Phase::Settled);
        // Settled: later frames, however dark, change nothing until a restart.
        const devices::ReadResult dark = source.next();
        cv::Mat black = cv::Mat::zeros(dark.frame.grey.size(), CV_8UC1);
        QVERIFY(!gain.update(black, analyzer.analyze(dark.frame.grey, source.spacingMm())));
        gain.restart();
        QCOMPARE(gain.phase(), ultrasound::AutoGain::Phase::Waiting);
        QCOMPARE(gain.setting().gainDb, 0.0);
    }

    void aLiftedProbesNoiseIsNotTakenForContact() {
        sim::Subject s;
        s.gainDb = -12.0;
        sim::SimUltrasoundSource source(s);
        source.setProbePose(sim::probeOverCca(s, 0.0, -2.0));
        ultrasound::AutoGain gain;
        const Settled r = settle(source, gain, 60);
        QVERIFY(r.setting.gainDb > 6.0);
        QVERIFY(r.noiseGrey > 3);
        source.setProbePose(sim::probeOverCca(s, 0.0, 10.0));  // lifted off the skin, gain still up
        const devices::ReadResult air = source.next();
        ultrasound::BModeAnalyzer told;
        told.setNoiseGrey(r.noiseGrey);
        ultrasound::BModeAnalyzer untold;
        const auto& a = told.analyze(air.frame.grey, source.spacingMm());
        qInfo("noise above grey %d in %.0f%% of the area", r.noiseGrey, 100.0 * a.contact.tissueFraction);
        QVERIFY(!a.contact.tissueVisible);
        // The guard is what decides: without the noise level the amplified noise looks like tissue.
        QVERIFY(untold.analyze(air.frame.grey, source.spacingMm()).contact.tissueVisible);
        // On the skin again, with the noise level, tissue shows.
        source.setProbePose(sim::probeOverCca(s, 0.0, -2.0));
        const devices::ReadResult skin = source.next();
        QVERIFY(told.analyze(skin.frame.grey, source.spacingMm()).contact.tissueVisible);
    }

    void disabledItAsksNothing() {
        sim::Subject s;
        s.gainDb = -12.0;
        sim::SimUltrasoundSource source(s);
        source.setProbePose(sim::probeOverCca(s, 0.0, -2.0));
        ultrasound::AutoGainParams p;
        p.enabled = false;
        ultrasound::AutoGain gain(p);
        const Settled r = settle(source, gain, 20);
        QCOMPARE(r.phase, ultrasound::AutoGain::Phase::Waiting);
        QCOMPARE(source.imaging().gainDb, 0.0);
    }

    // The stage sets the scanner's gain; a depth the sequence asks that the scanner refuses (beyond its
    // 60 mm) leaves its own depth, and the gain's settings still apply. A fixed source is left alone.
    void theStageSetsTheScannerAndLeavesAFixedSourceAlone_data() {
        QTest::addColumn<double>("askedDepthMm");  // < 0: none asked
        QTest::newRow("no depth asked") << -1.0;
        QTest::newRow("a depth the scanner refuses") << 80.0;
    }
    void theStageSetsTheScannerAndLeavesAFixedSourceAlone() {
        QFETCH(double, askedDepthMm);
        sim::Subject s;
        s.gainDb = -12.0;
        runtime::AnalysisStage stage;
        sim::SimUltrasoundSource scanner(s);
        scanner.setProbePose(sim::probeOverCca(s, 0.0, -2.0));
        FixedGainSource fixed(s);
        sequence::AnalysisCue cue;
        if (askedDepthMm >= 0.0) {
            cue.imagingDepthMm = askedDepthMm;
        }
        for (int i = 0; i < 20; ++i) {
            (void)stage.process(scanner.next(), scanner, 0.05 * i, cue);
        }
        QVERIFY2(scanner.imaging().gainDb > 6.0, qPrintable(QString::number(scanner.imaging().gainDb)));
        QVERIFY(!scanner.imaging().depthMm);
        QCOMPARE(scanner.spacingMm().value_or(0.0), sim::ProbeSpec{}.depthMm / 480.0);
        runtime::AnalysisStage other;
        for (int i = 0; i < 20; ++i) {
            (void)other.process(fixed.next(), fixed, 0.05 * i, {});
        }
        QCOMPARE(fixed.asked, 0);
        QCOMPARE(other.autoGain().phase(), ultrasound::AutoGain::Phase::Waiting);
    }

    // The sequence asks for a deeper image through the cue: the stage sets it on the scanner, which keeps the
    // frame's pixels (coarser ones, spread over the depth) and the gain it has; the preset's depth again
    // when the cue drops it. Depths beyond the scanner's it refuses, and keeps its own.
    void theStageSetsTheImagingDepthTheSequenceAsks() {
        sim::Subject s;
        s.ccaDepthMm = 38.0;  // the far wall 41.5 mm deep, below the preset's 40 mm image
        runtime::AnalysisStage stage;
        sim::SimUltrasoundSource scanner(s);
        scanner.setProbePose(sim::probeOverCca(s, 0.0, -2.0));
        const double presetMm = sim::ProbeSpec{}.depthMm;
        const auto pixelMm = [&] { return scanner.spacingMm().value_or(0.0); };
        const auto run = [&](std::optional<double> depthMm) {
            int seen = 0;
            for (int i = 0; i < 10; ++i) {
                const auto f = stage.process(scanner.next(), scanner, 0.05 * i, {.imagingDepthMm = depthMm});
                seen += f.vessel && std::abs(f.depthMm - scanner.lastFrame().ccaDepthMm) < 2.0 ? 1 : 0;
            }
            return seen;
        };
        QCOMPARE(run(std::nullopt), 0);
        QCOMPARE(pixelMm(), presetMm / 480.0);
        const int seenDeep = run(50.0);
        QCOMPARE(pixelMm(), 50.0 / 480.0);
        QCOMPARE(scanner.imaging().depthMm.value_or(0.0), 50.0);
        QVERIFY2(seenDeep >= 8, qPrintable(QString::number(seenDeep)));
        (void)run(std::nullopt);
        QCOMPARE(pixelMm(), presetMm / 480.0);
        QVERIFY(!scanner.setImaging({.depthMm = 80.0}));
        QCOMPARE(pixelMm(), presetMm / 480.0);
    }
};

QTEST_GUILESS_MAIN(TestAutoGain)
#include "test_auto_gain.moc"
