// The B-mode analysis on synthetic frames with known geometry: what must and must not be a CCA section, the
// candidate choice, gain and speckle robustness, bad inputs, contact, partial contact, partial CCA,
// compressibility.

#include <QtTest>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "sonopilot/ultrasound/analyzer.hpp"
#include "sonopilot/ultrasound/partial_cca.hpp"
#include "sonopilot/ultrasound/tissue_motion.hpp"
#include "support/synthetic_bmode.hpp"

using namespace sonopilot;
using namespace sonopilot::ultrasound;
using sonopilot::testing::makeFrame;
using sonopilot::testing::SyntheticSpec;
using sonopilot::testing::Vessel;

Q_DECLARE_METATYPE(cv::Mat)

namespace {

// Median |far LI - truth| over the far-wall LI points, in mm.
double farLiErrorMm(const FrameAnalysis& a, double truthY, double spacing) {
    std::vector<double> e;
    for (const auto& p : a.farWall.li) {
        e.push_back(std::abs(p.y - truthY) * spacing);
    }
    if (e.empty()) {
        return 1e9;
    }
    std::nth_element(e.begin(), e.begin() + static_cast<std::ptrdiff_t>(e.size() / 2), e.end());
    return e[e.size() / 2];
}

}  // namespace

class TestUltrasoundSynthetic : public QObject {
    Q_OBJECT

private slots:
    void notALongitudinalSection_data() {
        QTest::addColumn<int>("vessel");
        QTest::addColumn<QString>("reason");
        QTest::newRow("no vessel") << static_cast<int>(Vessel::None) << "";
        QTest::newRow("transverse round vessel") << static_cast<int>(Vessel::Transverse) << "transverse";
        QTest::newRow("transverse oval (flattened vein)") << static_cast<int>(Vessel::Oval) << "";
        QTest::newRow("dark gap without walls (Fig. 8b)") << static_cast<int>(Vessel::DarkGap) << "";
    }
    void notALongitudinalSection() {
        QFETCH(int, vessel);
        QFETCH(QString, reason);
        SyntheticSpec spec;
        spec.vessel = static_cast<Vessel>(vessel);
        BModeAnalyzer analyzer;
        const auto& a = analyzer.analyze(makeFrame(spec).grey, spec.spacingMm);
        QVERIFY(a.ok);
        QVERIFY2(!a.cca.cca, "a longitudinal CCA section was reported");
        QVERIFY(!a.cca.clear);
        QVERIFY(a.cca.reason != nullptr);
        QVERIFY2(QString(a.cca.reason).contains(reason), a.cca.reason);
        QVERIFY(a.farWall.li.empty());
        QCOMPARE(a.farWall.intimaScore, 0);
    }

    void longitudinalCcaIsFoundAndMeasured() {
        SyntheticSpec spec;
        const auto frame = makeFrame(spec);
        BModeAnalyzer analyzer;
        const auto& a = analyzer.analyze(frame.grey, spec.spacingMm);
        QVERIFY(a.ok);
        QVERIFY(a.cca.cca);
        QVERIFY(a.cca.clear);
        QVERIFY(a.cca.penalty < 0.2 * a.cca.totalColumns);
        QVERIFY(a.cca.diameterMm.has_value());
        QVERIFY2(std::abs(*a.cca.diameterMm - spec.diameterMm) < 0.8,
                 qPrintable(QString::number(*a.cca.diameterMm)));
        QVERIFY2(farLiErrorMm(a, frame.farLiY, spec.spacingMm) < 0.15,
                 qPrintable(QString::number(farLiErrorMm(a, frame.farLiY, spec.spacingMm))));
        QVERIFY(a.farWall.imtMm.has_value());
        QVERIFY2(std::abs(*a.farWall.imtMm - spec.imtMm) < 0.15,
                 qPrintable(QString::number(*a.farWall.imtMm)));
        QVERIFY(!a.nearWall.li.empty());
        for (const auto& p : a.nearWall.li) {
            QVERIFY(std::abs(p.y - frame.nearLiY) * spec.spacingMm < 0.4);
        }
        // Every polyline point is in full-frame pixels, one per sampled column, inside the image area.
        for (const auto& p : a.farWall.li) {
            QVERIFY(a.area.rect.contains(cv::Point(static_cast<int>(p.x), static_cast<int>(p.y))));
        }
    }

    void withoutSpacingMillimetresAreEmpty() {
        SyntheticSpec spec;
        BModeAnalyzer analyzer;
        const auto& a = analyzer.analyze(makeFrame(spec).grey, std::nullopt);
        QVERIFY(a.cca.cca);
        QVERIFY(!a.cca.diameterMm.has_value());
        QVERIFY(!a.farWall.imtMm.has_value());
        QVERIFY(a.farWall.imtPx.has_value());
        QVERIFY(a.cca.diameterPx > 0.0);
    }

    void ccaAndIjvBothFoundCcaChosen() {
        SyntheticSpec spec;
        spec.ijvAbove = true;
        const auto frame = makeFrame(spec);
        BModeAnalyzer analyzer;
        const auto& a = analyzer.analyze(frame.grey, spec.spacingMm);
        QVERIFY(a.cca.cca);
        int longitudinal = 0;
        for (const auto& c : a.cca.candidates) {
            longitudinal += c.longitudinal ? 1 : 0;
        }
        QVERIFY2(longitudinal >= 2, "both dark bands should be longitudinal candidates");
        // The choice: among the continuous bands, the one with the more echogenic walls (the artery).
        QVERIFY2(std::abs(a.cca.candidates.front().centre.y - spec.depthMm / spec.spacingMm) < 10.0,
                 qPrintable(QString::number(a.cca.candidates.front().centre.y)));
        QVERIFY(farLiErrorMm(a, frame.farLiY, spec.spacingMm) < 0.3);
    }

    // The walls' echo is judged against the tissue at their depth and up to the next lumen: a deep artery
    // on a frame that darkens with depth (the attenuation outran the TGC), and an artery under the IJV with
    // only a septum between them, are longitudinal sections.
    void wallsAreJudgedAtTheirDepthAndUpToTheNextLumen_data() {
        QTest::addColumn<double>("depthMm");
        QTest::addColumn<double>("falloffPerMm");
        QTest::addColumn<bool>("ijvAbove");
        QTest::addColumn<double>("ijvGapMm");
        QTest::newRow("deep artery, the frame darkening with depth") << 20.0 << 0.04 << false << 0.0;
        QTest::newRow("deeper, darkening less") << 22.0 << 0.03 << false << 0.0;
        QTest::newRow("artery under the IJV, a 0.4 mm septum") << 14.0 << 0.0 << true << 0.4;
        QTest::newRow("both") << 20.0 << 0.04 << true << 0.4;
    }
    void wallsAreJudgedAtTheirDepthAndUpToTheNextLumen() {
        QFETCH(double, depthMm);
        QFETCH(double, falloffPerMm);
        QFETCH(bool, ijvAbove);
        QFETCH(double, ijvGapMm);
        SyntheticSpec spec;
        spec.depthMm = depthMm;
        spec.falloffPerMm = falloffPerMm;
        spec.ijvAbove = ijvAbove;
        spec.ijvGapMm = ijvGapMm;
        BModeAnalyzer analyzer;
        analyzer.setFollowDepth(depthMm);
        const auto& a = analyzer.analyze(makeFrame(spec).grey, spec.spacingMm);
        QVERIFY2(a.cca.cca, a.cca.reason);
        QVERIFY(a.cca.followed.has_value());
        QCOMPARE(*a.cca.followed, std::size_t{0});
        const auto& c = a.cca.candidates.front();
        QVERIFY2(c.longitudinal, c.rejected);
        QVERIFY2(c.wallContrast >= AnalysisParams{}.minWallContrast,
                 qPrintable(QString::number(c.wallContrast)));
        // And against the tissue at the walls' depth, not against a line gone dark: the fixture's wall band
        // (intima, media, adventitia) echoes about twice its tissue (1.6-1.9 in even frames, 2.1-2.6 here;
        // 4.1-4.4 with the line's rows misplaced).
        QVERIFY2(c.wallContrast < 3.0, qPrintable(QString::number(c.wallContrast)));
    }

    void followedVesselIsChosen_data() {
        QTest::addColumn<double>("followMm");  // < 0: none
        QTest::addColumn<double>("avoidMm");   // < 0: none
        QTest::addColumn<bool>("expectIjv");
        QTest::addColumn<bool>("bandAtFollowed");  // a band lies at the followed depth (and is chosen)
        const SyntheticSpec spec;
        const double ijvMm = spec.depthMm - spec.diameterMm / 2.0 - 4.0;
        QTest::newRow("nothing followed: the artery") << -1.0 << -1.0 << false << false;
        QTest::newRow("the IJV followed") << ijvMm + 0.8 << -1.0 << true << true;
        QTest::newRow("the CCA followed") << spec.depthMm - 1.0 << -1.0 << false << true;
        QTest::newRow("followed depth between them: the usual choice")
            << ijvMm + 3.5 << -1.0 << false << false;
        QTest::newRow("the CCA avoided: the other one") << -1.0 << spec.depthMm + 0.5 << true << false;
        QTest::newRow("the IJV avoided: the CCA") << -1.0 << ijvMm << false << false;
        QTest::newRow("following wins over avoiding") << spec.depthMm << spec.depthMm << false << true;
    }
    void followedVesselIsChosen() {
        QFETCH(double, followMm);
        QFETCH(double, avoidMm);
        QFETCH(bool, expectIjv);
        QFETCH(bool, bandAtFollowed);
        SyntheticSpec spec;
        spec.ijvAbove = true;
        const auto frame = makeFrame(spec);
        BModeAnalyzer analyzer;
        analyzer.setFollowDepth(followMm >= 0.0 ? std::optional<double>(followMm) : std::nullopt);
        analyzer.setAvoidDepth(avoidMm >= 0.0 ? std::optional<double>(avoidMm) : std::nullopt);
        const auto& a = analyzer.analyze(frame.grey, spec.spacingMm);
        QVERIFY(a.cca.cca);
        const double chosenMm =
            (static_cast<double>(a.cca.candidates.front().centre.y) - a.area.rect.y) * spec.spacingMm;
        const double ijvMm = spec.depthMm - spec.diameterMm / 2.0 - 4.0;
        const double expectedMm = expectIjv ? ijvMm : spec.depthMm;
        QVERIFY2(std::abs(chosenMm - expectedMm) < 0.6, qPrintable(QString("chose %1 mm").arg(chosenMm)));
        // The band at the followed depth is reported, and is the chosen one where it was followed to a
        // vessel.
        QCOMPARE(a.cca.followed.has_value(), bandAtFollowed);
        if (bandAtFollowed) {
            QCOMPARE(*a.cca.followed, std::size_t{0});
        }
    }

    void gainAndSpeckleDoNotChangeTheDetection_data() {
        QTest::addColumn<double>("gain");
        QTest::addColumn<double>("speckle");
        for (const double gain : {0.3, 0.5, 1.0, 2.0, 3.0}) {
            for (const double speckle : {0.5, 1.0}) {
                QTest::addRow("gain %.1fx speckle %.1f", gain, speckle) << gain << speckle;
            }
        }
    }
    void gainAndSpeckleDoNotChangeTheDetection() {
        QFETCH(double, gain);
        QFETCH(double, speckle);
        SyntheticSpec spec;
        spec.gain = gain;
        spec.speckle = speckle;
        spec.seed = static_cast<unsigned>(gain * 10 + speckle * 100);
        const auto frame = makeFrame(spec);
        BModeAnalyzer analyzer;
        const auto& a = analyzer.analyze(frame.grey, spec.spacingMm);
        QVERIFY2(a.cca.cca, a.cca.reason);
        QVERIFY(a.cca.clear);
        const double err = farLiErrorMm(a, frame.farLiY, spec.spacingMm);
        QVERIFY2(err < 0.3, qPrintable(QString("far LI error %1 mm").arg(err)));
    }

    void intimaScoreIsHigherWhenTheIntimaShows() {
        SyntheticSpec onAxis;
        SyntheticSpec merged;
        merged.intima = false;
        BModeAnalyzer analyzer;
        const WallLayers withIntima = analyzer.analyze(makeFrame(onAxis).grey, onAxis.spacingMm).farWall;
        const WallLayers without = analyzer.analyze(makeFrame(merged).grey, merged.spacingMm).farWall;
        QVERIFY2(withIntima.intimaScore > without.intimaScore + 100,
                 qPrintable(QString("%1 vs %2").arg(withIntima.intimaScore).arg(without.intimaScore)));
        // The double line alone: the on-axis wall's two lines, most of its score; the merged wall's single
        // line (the paper's score still counts it) nothing or next to it.
        QVERIFY2(withIntima.doubleLineScore > withIntima.intimaScore / 2 &&
                     withIntima.doubleLineScore <= withIntima.intimaScore,
                 qPrintable(QString("%1 of %2").arg(withIntima.doubleLineScore).arg(withIntima.intimaScore)));
        QVERIFY2(without.doubleLineScore * 4 < without.intimaScore,
                 qPrintable(QString("%1 of %2").arg(without.doubleLineScore).arg(without.intimaScore)));
        QCOMPARE(withIntima.doubleLineScore % 2, 0);  // two counted candidates per column
    }

    // A caller may leave out the walls' layers it does not read: those come back empty with a score of 0,
    // and the rest of the analysis is the same as with both (the same frame through one analyzer each).
    void wallLayersLeftOutAreEmptyAndChangeNothingElse_data() {
        QTest::addColumn<int>("wanted");
        QTest::addColumn<bool>("far");
        QTest::addColumn<bool>("near");
        QTest::newRow("both walls") << static_cast<int>(WallLayersWanted::FarAndNear) << true << true;
        QTest::newRow("the far wall") << static_cast<int>(WallLayersWanted::Far) << true << false;
        QTest::newRow("none") << static_cast<int>(WallLayersWanted::None) << false << false;
    }
    void wallLayersLeftOutAreEmptyAndChangeNothingElse() {
        QFETCH(int, wanted);
        QFETCH(bool, far);
        QFETCH(bool, near);
        const SyntheticSpec spec;
        const auto frame = makeFrame(spec);
        BModeAnalyzer reference;
        const FrameAnalysis full = reference.analyze(frame.grey, spec.spacingMm);
        QVERIFY(full.cca.cca && !full.farWall.li.empty() && !full.nearWall.li.empty());
        QVERIFY(full.farWall.intimaScore > 0);
        BModeAnalyzer analyzer;
        analyzer.setWallLayersWanted(static_cast<WallLayersWanted>(wanted));
        const auto& a = analyzer.analyze(frame.grey, spec.spacingMm);
        QCOMPARE(a.cca.cca, full.cca.cca);
        QCOMPARE(a.cca.diameterPx, full.cca.diameterPx);
        QCOMPARE(a.cca.farWall.size(), full.cca.farWall.size());
        QCOMPARE(a.contact.tissueVisible, full.contact.tissueVisible);
        QCOMPARE(a.farWall.intimaScore, far ? full.farWall.intimaScore : 0);
        QCOMPARE(a.farWall.doubleLineScore, far ? full.farWall.doubleLineScore : 0);
        QCOMPARE(a.farWall.li.size(), far ? full.farWall.li.size() : std::size_t{0});
        QCOMPARE(a.farWall.imtMm.has_value(), far && full.farWall.imtMm.has_value());
        QCOMPARE(a.nearWall.li.size(), near ? full.nearWall.li.size() : std::size_t{0});
        QCOMPARE(a.nearWall.intimaScore, near ? full.nearWall.intimaScore : 0);
    }

    void badInputGivesAnErrorNotACrash_data() {
        QTest::addColumn<cv::Mat>("frame");
        QTest::addColumn<bool>("ok");
        QTest::newRow("empty") << cv::Mat() << false;
        QTest::newRow("1x1") << cv::Mat(1, 1, CV_8UC1, cv::Scalar(10)) << false;
        QTest::newRow("16-bit") << cv::Mat(480, 640, CV_16UC1, cv::Scalar(1000)) << false;
        QTest::newRow("3-channel") << cv::Mat(480, 640, CV_8UC3, cv::Scalar(1, 2, 3)) << false;
        QTest::newRow("float") << cv::Mat(480, 640, CV_32FC1, cv::Scalar(0.5)) << false;
        QTest::newRow("blank") << cv::Mat(480, 640, CV_8UC1, cv::Scalar(0)) << true;
        QTest::newRow("saturated") << cv::Mat(480, 640, CV_8UC1, cv::Scalar(255)) << true;
        QTest::newRow("16x16 noise") << [] {
            cv::Mat m(16, 16, CV_8UC1);
            cv::randu(m, 0, 255);
            return m;
        }() << true;
        QTest::newRow("thin strip") << cv::Mat(480, 20, CV_8UC1, cv::Scalar(90)) << true;
    }
    void badInputGivesAnErrorNotACrash() {
        QFETCH(cv::Mat, frame);
        QFETCH(bool, ok);
        BModeAnalyzer analyzer;
        const auto& a = analyzer.analyze(frame, 0.06);
        QCOMPARE(a.ok, ok);
        if (!ok) {
            QVERIFY(a.error != nullptr);
        } else {
            QVERIFY(!a.cca.cca);  // nothing in these frames is a vessel
        }
    }

    void badSpacingIsRejected() {
        BModeAnalyzer analyzer;
        const cv::Mat frame = makeFrame({}).grey;
        for (const double bad : {0.0, -1.0, std::nan(""), std::numeric_limits<double>::infinity()}) {
            QVERIFY(!analyzer.analyze(frame, bad).ok);
        }
        QVERIFY(analyzer.analyze(frame, 0.06).ok);
    }

    void fixedAreaIsUsedAndChecked() {
        BModeAnalyzer analyzer;
        analyzer.setFixedArea(cv::Rect(20, 10, 600, 460));
        const auto& a = analyzer.analyze(makeFrame({}).grey, 0.06);
        QVERIFY(a.ok);
        QCOMPARE(a.area.source, AreaSource::Fixed);
        QCOMPARE(a.area.rect, cv::Rect(20, 10, 600, 460));
        analyzer.setFixedArea(cv::Rect(5000, 5000, 100, 100));
        QVERIFY(!analyzer.analyze(makeFrame({}).grey, 0.06).ok);
    }

    void areaIsFoundInsideAFrameGrabberCapture() {
        // The synthetic image pasted into a larger black capture with a header of text-like strokes.
        const cv::Mat image = makeFrame({}).grey;
        cv::Mat capture(576, 768, CV_8UC1, cv::Scalar(0));
        image.copyTo(capture(cv::Rect(90, 60, 640, 480)));
        cv::RNG rng(7);
        for (int i = 0; i < 40; ++i) {  // header "text": short bright strokes on a flat grey bar
            const int x = rng.uniform(10, 700);
            capture(cv::Rect(x, 20, 3, 12)).setTo(255);
        }
        capture(cv::Rect(0, 0, 768, 50)) += 10;
        BModeAnalyzer analyzer;
        const auto& a = analyzer.analyze(capture, 0.06);
        QVERIFY(a.area.found);
        QVERIFY2(std::abs(a.area.rect.y - 60) <= 6 && std::abs(a.area.rect.x - 90) <= 12 &&
                     std::abs(a.area.rect.width - 640) <= 24 && std::abs(a.area.rect.height - 480) <= 40,
                 qPrintable(QString("%1 %2 %3 %4")
                                .arg(a.area.rect.x)
                                .arg(a.area.rect.y)
                                .arg(a.area.rect.width)
                                .arg(a.area.rect.height)));
        QVERIFY(a.cca.cca);
    }

    void contactFromInterFrameDifference() {
        BModeAnalyzer analyzer;
        SyntheticSpec air;
        air.noContact = true;
        const auto& first = analyzer.analyze(makeFrame(air).grey, 0.06);
        QVERIFY(!first.contact.tissueVisible);
        QVERIFY(!first.contact.contactEvent);  // no previous frame yet
        QVERIFY(!analyzer.analyze(makeFrame(air).grey, 0.06).contact.contactEvent);
        const auto& touch = analyzer.analyze(makeFrame({}).grey, 0.06);
        QVERIFY2(touch.contact.contactEvent, qPrintable(QString::number(touch.contact.meanDiff)));
        QVERIFY(touch.contact.tissueVisible);
        SyntheticSpec moved;
        moved.seed = 99;
        moved.depthMm = 14.5;
        const auto& scanning = analyzer.analyze(makeFrame(moved).grey, 0.06);
        QVERIFY(!scanning.contact.contactEvent);  // speckle moving under the probe is not a new contact
        QVERIFY(scanning.contact.tissueVisible);
        analyzer.resetStream();
        QVERIFY(!analyzer.analyze(makeFrame({}).grey, 0.06).contact.contactEvent);
    }

    void partialContactSide_data() {
        QTest::addColumn<double>("left");
        QTest::addColumn<double>("right");
        QTest::addColumn<int>("side");
        QTest::newRow("full contact") << 0.0 << 0.0 << static_cast<int>(Side::None);
        QTest::newRow("lifted on the left") << 0.2 << 0.0 << static_cast<int>(Side::Left);
        QTest::newRow("lifted on the right") << 0.0 << 0.25 << static_cast<int>(Side::Right);
    }
    void partialContactSide() {
        QFETCH(double, left);
        QFETCH(double, right);
        QFETCH(int, side);
        SyntheticSpec spec;
        spec.leftDarkFraction = left;
        spec.rightDarkFraction = right;
        BModeAnalyzer analyzer;
        analyzer.setFixedArea(cv::Rect(0, 0, 640, 480));  // the band is part of the image, not outside it
        const auto& a = analyzer.analyze(makeFrame(spec).grey, 0.06);
        QCOMPARE(static_cast<int>(a.partialContact.side), side);
        QCOMPARE(a.partialContact.partial, side != static_cast<int>(Side::None));
        if (a.partialContact.partial) {
            QVERIFY(std::abs(a.partialContact.bandFraction - std::max(left, right)) < 0.05);
        }
    }

    void partialCcaLocusWidensOnlyWhenTheGapMoves() {
        PartialCcaTracker moving;
        PartialCcaTracker still;
        BModeAnalyzer analyzer;
        for (int i = 0; i < 12; ++i) {
            SyntheticSpec spec;
            spec.vessel = Vessel::Transverse;  // the oblique CCA: a short ellipsoid gap
            spec.seed = static_cast<unsigned>(i + 1);
            spec.centreXFraction = 0.25 + 0.04 * i;  // scanning sweeps it across the frame
            (void)moving.update(analyzer.analyze(makeFrame(spec).grey, 0.06));
            spec.centreXFraction = 0.5;
            (void)still.update(analyzer.analyze(makeFrame(spec).grey, 0.06));
        }
        SyntheticSpec last;
        last.vessel = Vessel::Transverse;
        last.centreXFraction = 0.25 + 0.04 * 12;
        const auto& m = moving.update(analyzer.analyze(makeFrame(last).grey, 0.06));
        last.centreXFraction = 0.5;
        const auto& s = still.update(analyzer.analyze(makeFrame(last).grey, 0.06));
        QVERIFY2(m.partialCca, qPrintable(QString::number(m.locusWidthPx)));
        QVERIFY(m.locusWidthMm.has_value());
        QVERIFY(*m.locusWidthMm > 15.0);
        QVERIFY2(!s.partialCca, qPrintable(QString::number(s.locusWidthPx)));
        QVERIFY(s.zones >= 1);
        moving.reset();
        QCOMPARE(moving.update(analyzer.analyze(makeFrame({}).grey, 0.06)).locusWidthPx, 0.0);
    }

    void compressibilityTellsTheVeinFromTheArtery() {
        BModeAnalyzer analyzer;
        SyntheticSpec before;
        const CcaResult a = analyzer.analyze(makeFrame(before).grey, 0.06).cca;
        SyntheticSpec pressed = before;
        pressed.diameterMm = 3.0;  // a vein under 7 mm of indentation
        const CcaResult b = analyzer.analyze(makeFrame(pressed).grey, 0.06).cca;
        const auto change = compressibility(a, b);
        QVERIFY(change.has_value());
        QVERIFY2(*change > 0.4, qPrintable(QString::number(*change)));
        QVERIFY(std::abs(*compressibility(a, a)) < 1e-9);
        CcaResult none;
        QVERIFY(!compressibility(a, none).has_value());
    }

    // The tissue's motion from one frame to the next: a speckle field moved by a known shift (sub-pixel, by
    // interpolation) is measured to within half a pixel, over the part of the image area both frames
    // show; another field altogether is no match, and a reset forgets the frame before.
    void tissueMotionMeasuresTheShift_data() {
        QTest::addColumn<double>("alongPx");
        QTest::addColumn<double>("downPx");
        QTest::addColumn<int>("bottomRows");  // the second frame's image area ends this many rows higher
        QTest::addColumn<bool>("sameField");
        QTest::newRow("still") << 0.0 << 0.0 << 0 << true;
        QTest::newRow("6 px along") << 6.0 << 0.0 << 0 << true;
        QTest::newRow("10.5 px back, 2 down") << -10.5 << 2.0 << 0 << true;
        QTest::newRow("4 px along, the area's bottom higher") << 4.0 << 0.0 << 60 << true;
        QTest::newRow("another field") << 0.0 << 0.0 << 0 << false;
    }
    void tissueMotionMeasuresTheShift() {
        QFETCH(double, alongPx);
        QFETCH(double, downPx);
        QFETCH(int, bottomRows);
        QFETCH(bool, sameField);
        const auto speckle = [](int seed) {
            cv::Mat field(480, 640, CV_32F);
            cv::theRNG().state = static_cast<std::uint64_t>(seed);
            cv::randn(field, 0.0, 1.0);
            cv::GaussianBlur(field, field, cv::Size(), 2.0);
            cv::Mat grey;
            cv::normalize(field, field, 0.0, 255.0, cv::NORM_MINMAX);
            field.convertTo(grey, CV_8U);
            return grey;
        };
        const cv::Mat first = speckle(1);
        cv::Mat second;
        const cv::Mat shift = (cv::Mat_<double>(2, 3) << 1.0, 0.0, alongPx, 0.0, 1.0, downPx);
        cv::warpAffine(sameField ? first : speckle(2), second, shift, first.size(), cv::INTER_LINEAR,
                       cv::BORDER_REFLECT);
        const cv::Rect area(80, 0, 480, 480);
        const cv::Rect shorter(80, 0, 480, 480 - bottomRows);
        constexpr double kSpacingMm = 0.08;
        TissueMotion motion;
        QVERIFY(!motion.update(first, area, kSpacingMm));
        const auto measured = motion.update(second, shorter, kSpacingMm);
        if (!sameField) {
            QVERIFY(!measured);
            return;
        }
        QVERIFY(measured && measured->alongMm && measured->depthMm);
        QVERIFY2(std::abs(measured->alongPx - alongPx) < 0.5 && std::abs(measured->depthPx - downPx) < 0.5,
                 qPrintable(QString("%1, %2 px").arg(measured->alongPx).arg(measured->depthPx)));
        QVERIFY(std::abs(*measured->alongMm - measured->alongPx * kSpacingMm) < 1e-9);
        motion.reset();
        QVERIFY(!motion.update(second, shorter, kSpacingMm));
        QVERIFY(!motion.update(second, shorter, std::nullopt)->alongMm);  // no spacing, no millimetres
    }
};

QTEST_GUILESS_MAIN(TestUltrasoundSynthetic)
#include "test_ultrasound_synthetic.moc"
