// The scanner's automatic gain and TGC (ultrasound::AutoGain) in closed loop with the virtual scanner, and
// the analysis stage's use of it: dim, bright and strongly attenuating subjects are brought to the target, a
// subject already as the preset wants it is left alone, the amplified noise of a lifted probe is not taken
// for skin contact, and a source that takes no settings is not asked.

#include <QtTest>

#include <cmath>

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
            if (!source.setImaging({.gainDb = s->gainDb, .tgcDbPerCm = s->tgcDbPerCm})) {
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
        QTest::newRow("dim preset, -12 dB") << -12.0 << 0.6 << 1 << false << false;
        QTest::newRow("bright preset, +10 dB") << 10.0 << 0.6 << -1 << false << false;
        QTest::newRow("attenuation 0.75 dB/cm/MHz") << 0.0 << 0.75 << 0 << true << false;
        QTest::newRow("attenuation 1.0 dB/cm/MHz") << 0.0 << 1.0 << 0 << true << false;
        QTest::newRow("attenuation 1.2 dB/cm/MHz, beyond the cap") << 0.0 << 1.2 << 0 << true << true;
    }
    void bringsTissueToTheTarget() {
        QFETCH(double, presetGainDb);
        QFETCH(double, attenuation);
        QFETCH(int, expectGainSign);
        QFETCH(bool, expectTgcUp);
        QFETCH(bool, expectCap);
        sim::Subject s;
        s.gainDb = presetGainDb;
        s.attenuationDbCmMhz = attenuation;
        sim::SimUltrasoundSource source(s);
        source.setProbePose(sim::probeOverCca(s, 0.0, -2.0));
        const ultrasound::AutoGainParams p;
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

    void theStageSetsTheScannerAndLeavesAFixedSourceAlone() {
        sim::Subject s;
        s.gainDb = -12.0;
        runtime::AnalysisStage stage;
        sim::SimUltrasoundSource scanner(s);
        scanner.setProbePose(sim::probeOverCca(s, 0.0, -2.0));
        FixedGainSource fixed(s);
        for (int i = 0; i < 20; ++i) {
            (void)stage.process(scanner.next(), scanner, 0.05 * i, {});
        }
        QVERIFY(scanner.imaging().gainDb > 6.0);
        runtime::AnalysisStage other;
        for (int i = 0; i < 20; ++i) {
            (void)other.process(fixed.next(), fixed, 0.05 * i, {});
        }
        QCOMPARE(fixed.asked, 0);
        QCOMPARE(other.autoGain().phase(), ultrasound::AutoGain::Phase::Waiting);
    }
};

QTEST_GUILESS_MAIN(TestAutoGain)
#include "test_auto_gain.moc"
