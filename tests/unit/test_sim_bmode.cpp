// Realism checks of the virtual patient's B-mode image formation. The detector (engine/ultrasound) is used
// only as a measuring instrument, and the real images' contrast is measured here, not typed in.

#include <QtTest>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "sonopilot/core/errors.hpp"
#include "sonopilot/sim/anatomy.hpp"
#include "sonopilot/sim/bmode.hpp"
#include "sonopilot/sim/cohort.hpp"
#include "sonopilot/sim/point_spread.hpp"
#include "sonopilot/sim/ultrasound_source.hpp"
#include "sonopilot/ultrasound/analyzer.hpp"
#include "sonopilot/ultrasound/tissue_motion.hpp"

using namespace sonopilot;
using namespace sonopilot::sim;

namespace {

double spacing() {
    return ProbeSpec{}.pixelMm();
}

// Mean envelope over a row band of the image area: the strength of an echo at those depths.
double bandMean(const RenderedFrame& f, int y0, int y1) {
    return cv::mean(f.envelope(f.imageArea).rowRange(std::max(0, y0), std::min(f.envelope.rows, y1)))[0];
}

// Speckle in a patch of homogeneous tissue: the envelope's SNR per row (Rayleigh: 1.91), and its grain, the
// lateral lag where each row's autocorrelation falls to a half, both averaged over the rows.
struct Speckle {
    double snr = 0.0;
    double halfLagPx = 0.0;
};
Speckle speckleIn(const cv::Mat& patch) {
    Speckle out;
    for (int r = 0; r < patch.rows; ++r) {
        cv::Scalar mean;
        cv::Scalar sd;
        cv::meanStdDev(patch.row(r), mean, sd);
        out.snr += mean[0] / sd[0];
        cv::Mat centred;
        cv::subtract(patch.row(r), mean, centred, cv::noArray(), CV_64F);
        const auto at = [&](int lag) {
            return centred.colRange(lag, centred.cols).dot(centred.colRange(0, centred.cols - lag));
        };
        double previous = at(0);
        const double half = 0.5 * previous;
        for (int lag = 1; lag < centred.cols / 2; ++lag) {
            const double c = at(lag);
            if (c < half) {
                out.halfLagPx += lag - 1 + (previous - half) / (previous - c);
                break;
            }
            previous = c;
        }
    }
    out.snr /= patch.rows;
    out.halfLagPx /= patch.rows;
    return out;
}

}  // namespace

class TestSimBmode : public QObject {
    Q_OBJECT

private slots:
    void speckleIsFullyDeveloped() {
        // Homogeneous deep tissue: lateral to the IJV, below the muscle, above the bone.
        Subject s;
        s.speckle = 1.0;
        BModeRenderer renderer;
        const auto& f = renderer.render(s, probeOverCca(s, 25.0, 0.0), 0.0);
        const double dz = renderer.spec().pixelMm();
        const cv::Rect area = f.imageArea;
        const cv::Mat patch = f.envelope(cv::Range(static_cast<int>(16.0 / dz), static_cast<int>(26.0 / dz)),
                                         cv::Range(area.x + 30, area.x + area.width - 30));
        // SNR per row (the TGC-corrected gain is constant along a row), then averaged.
        const double snr = speckleIn(patch).snr;
        qInfo("envelope SNR in homogeneous tissue: %.3f (Rayleigh: 1.91)", snr);
        QVERIFY2(std::abs(snr - 1.91) < 0.191, qPrintable(QString::number(snr)));
    }

    void lumenToWallContrastIsInTheRealRange() {
        // The real images' range of wall-to-lumen contrast, measured by the same instrument on every one.
        ultrasound::BModeAnalyzer analyzer;
        double lo = 1e9;
        double hi = 0.0;
        const std::string dir = SONOPILOT_SHARED_DATA "/carotid-cy/images/";
        for (const char* id : {"AAAAA", "AAAAU", "AAABD", "AAACE", "AAAER", "AAAFB", "AAAGR", "AAAHG",
                               "AAAIO", "AAAIX", "AAAJY", "AAAKM", "AAAMG", "AAAMS", "AAANS", "AAAOO"}) {
            const cv::Mat grey = cv::imread(dir + id + ".png", cv::IMREAD_GRAYSCALE);
            QVERIFY2(!grey.empty(), id);
            const auto& a = analyzer.analyze(grey, 0.06);
            QVERIFY(a.cca.cca);
            lo = std::min(lo, a.cca.candidates.front().wallRatio);
            hi = std::max(hi, a.cca.candidates.front().wallRatio);
        }
        Subject s;
        BModeRenderer renderer;
        const auto& f = renderer.render(s, probeOverCca(s, 0.0, -0.5), 0.0);
        const auto& sim = analyzer.analyze(f.grey, spacing());
        QVERIFY2(sim.cca.cca, sim.cca.reason);
        const double ratio = sim.cca.candidates.front().wallRatio;
        qInfo("wall-to-lumen contrast: real %.1f-%.1f, virtual patient %.1f", lo, hi, ratio);
        QVERIFY2(ratio >= lo && ratio <= hi,
                 qPrintable(QString("%1 not in [%2, %3]").arg(ratio).arg(lo).arg(hi)));
    }

    void farWallDoubleLineFadesOffAxis() {
        Subject s;
        BModeRenderer renderer;
        const double dz = renderer.spec().pixelMm();
        double previous = 1e9;
        for (const double offset : {0.0, 0.5, 1.0, 1.5, 2.0, 3.0}) {
            const auto& f = renderer.render(s, probeOverCca(s, offset, -0.5), 0.0);
            // The far wall's lumen-intima echo: around depth + lumen radius below the face.
            const double rL = 0.5 * std::sqrt(std::max(0.0, s.ccaDiameterMm * s.ccaDiameterMm / 4.0 * 4.0 -
                                                                4.0 * offset * offset));
            const int row = static_cast<int>((s.ccaDepthMm + 0.5 + rL) / dz);
            const double echo = bandMean(f, row - 4, row + 4);
            qInfo("probe %.1f mm along the skin, plane %.2f mm off the axis: far-wall LI echo %.3f", offset,
                  f.planeOffsetMm, echo);
            QVERIFY2(echo < previous, qPrintable(QString("not fading at %1 mm").arg(offset)));
            previous = echo;
        }
    }

    void ijvHalvesWhereTheCcaHolds() {
        Subject s;
        QCOMPARE(ijvCompressedDiameterMm(s, s.ijvCollapseMm), 0.5 * s.ijvDiameterMm);
        const double cca = ccaCompressedDiameterMm(s, s.ijvCollapseMm);
        QVERIFY(cca > 0.9 * s.ccaDiameterMm);
        QVERIFY(ccaCompressedDiameterMm(s, 7.0) > 0.9 * s.ccaDiameterMm);  // even at the paper's 7 mm press
        QVERIFY(ijvCompressedDiameterMm(s, 7.0) < 0.35 * s.ijvDiameterMm);
    }

    // The image agrees with the anatomy under a press: the tissue above the artery compresses (the artery
    // comes closer to the face), the pressurised artery itself keeps its diameter but for its few percent.
    void theArteryKeepsItsDiameterUnderThePress() {
        const auto cohort = drawCohort(8, 3, false);
        BModeRenderer renderer;
        int compared = 0;
        for (const auto& s : cohort) {
            ultrasound::BModeAnalyzer analyzer;
            const auto& light = analyzer.analyze(renderer.render(s, probeOverCca(s, 0.0, -0.5), 0.0).grey,
                                                 renderer.spec().pixelMm());
            if (!light.cca.cca || std::abs(*light.cca.diameterMm - s.ccaDiameterMm) > 1.0) {
                continue;  // not the artery measured (see theDetectorFindsTheCcaAcrossACohort)
            }
            const double before = *light.cca.diameterMm;
            const double depthBefore = light.cca.candidates.front().centre.y;
            const auto& pressed = analyzer.analyze(renderer.render(s, probeOverCca(s, 0.0, -7.5), 0.0).grey,
                                                   renderer.spec().pixelMm());
            if (!pressed.cca.cca) {
                continue;
            }
            ++compared;
            const double after = *pressed.cca.diameterMm;
            QVERIFY2(after > 0.85 * before && after < 1.05 * before,
                     qPrintable(QString("%1: %2 -> %3 mm").arg(s.id.c_str()).arg(before).arg(after)));
            QVERIFY(pressed.cca.candidates.front().centre.y < depthBefore - 10.0);  // pixels: moved up
        }
        QVERIFY(compared >= 4);
    }

    // The scan's judge tells the CCA from another vessel by the depth the renderer reports (the lumen's
    // centre where the centre beam crosses the axis): it must be where the lumen shows, pressed or not. The
    // undeformed depth below the pressed face is not: the tissue above the artery is squashed.
    void theCcaDepthIsWhereTheLumenShows_data() {
        QTest::addColumn<double>("pressMm");
        QTest::newRow("light touch") << 0.5;
        QTest::newRow("the IJV test's press") << 7.5;
    }
    void theCcaDepthIsWhereTheLumenShows() {
        QFETCH(double, pressMm);
        const auto cohort = drawCohort(8, 3, false);
        BModeRenderer renderer;
        int compared = 0;
        for (const auto& s : cohort) {
            ultrasound::BModeAnalyzer analyzer;
            const ProbePose pose = probeOverCca(s, 0.0, -pressMm);
            const auto& f = renderer.render(s, pose, 0.0);
            const auto& a = analyzer.analyze(f.grey, renderer.spec().pixelMm());
            if (!a.cca.cca || std::abs(*a.cca.diameterMm - s.ccaDiameterMm) > 1.0) {
                continue;  // not the artery measured (see theDetectorFindsTheCcaAcrossACohort)
            }
            ++compared;
            const double shownMm =
                (static_cast<double>(a.cca.candidates.front().centre.y) - f.imageArea.y) * spacing();
            QVERIFY2(std::abs(shownMm - f.ccaDepthMm) < 0.6,
                     qPrintable(QString("%1: lumen at %2 mm, reported %3 mm")
                                    .arg(s.id.c_str())
                                    .arg(shownMm)
                                    .arg(f.ccaDepthMm)));
            QVERIFY(f.showsCcaAt(shownMm));  // the scan's judge takes this lumen for the artery
            const Eigen::Isometry3d& probe = pose.patientFromProbe;
            const double undeformedMm = (anatomyAt(s, 0.0, f.indentationMm).ccaCentre - probe.translation())
                                            .dot(probe.linear().col(2));
            if (pressMm > 5.0) {
                QVERIFY2(f.ccaDepthMm > undeformedMm + 1.0, qPrintable(QString("%1").arg(s.id.c_str())));
            }
        }
        QVERIFY(compared >= 4);
    }

    // The scan's judge of the held vessel (RenderedFrame::showsCcaAt): a lumen at the artery's depth in the
    // image, with the image plane through its axis; not one a lumen radius (or 2 mm) away in depth, and not
    // with the plane beside the artery.
    void theJudgeTakesOnlyTheArterysLumen_data() {
        QTest::addColumn<double>("planeOffMm");  // the probe moved across the artery, along the skin
        QTest::addColumn<double>("depthOffMm");  // the lumen measured this far from the artery's depth
        QTest::addColumn<bool>("cca");
        QTest::newRow("on the axis, at its depth") << 0.0 << 0.0 << true;
        QTest::newRow("on the axis, 1.5 mm deeper") << 0.0 << 1.5 << true;
        QTest::newRow("on the axis, beyond the lumen") << 0.0 << 4.5 << false;
        QTest::newRow("on the axis, above the lumen") << 0.0 << -4.5 << false;
        QTest::newRow("the plane beside it") << 4.0 << 0.0 << false;
    }
    void theJudgeTakesOnlyTheArterysLumen() {
        QFETCH(double, planeOffMm);
        QFETCH(double, depthOffMm);
        QFETCH(bool, cca);
        const Subject s;  // a 3.3 mm lumen radius: a 4.5 mm error is beyond it
        QVERIFY(s.ccaDiameterMm / 2.0 < 4.0);
        BModeRenderer renderer;
        const auto& f = renderer.render(s, probeOverCca(s, planeOffMm, -0.5), 0.0);
        // Moved along the skin, round the neck: the plane then lies some 3 mm from the axis.
        QVERIFY2(planeOffMm == 0.0 ? f.planeOffsetMm < 0.1 : f.planeOffsetMm > 2.5,
                 qPrintable(QString::number(f.planeOffsetMm)));
        QCOMPARE(f.showsCcaAt(f.ccaDepthMm + depthOffMm), cca);
    }

    // The vertebra under a deep image: a bright surface where the anatomy puts it, and its acoustic shadow
    // below, a few percent of the tissue above it.
    void theVertebraShowsItsSurfaceAndShadowsWhatLiesBelow() {
        Subject s;
        ProbeSpec spec;
        spec.depthMm = 60.0;
        BModeRenderer renderer(spec);
        const auto& f = renderer.render(s, probeOverCca(s, 0.0, -0.5), 0.0);
        const Anatomy a = anatomyAt(s, 0.0, f.indentationMm);
        const double mmPerRow = spec.pixelMm();
        const cv::Rect area = f.imageArea;
        const cv::Mat centre =
            f.envelope(cv::Rect(area.x + area.width * 2 / 5, 0, area.width / 5, area.height));
        cv::Mat rowMeans;
        cv::reduce(centre, rowMeans, 1, cv::REDUCE_AVG, CV_64F);
        const auto rowAt = [&](double depthMm) {
            return std::clamp(static_cast<int>(depthMm / mmPerRow), 0, area.height - 1);
        };
        const auto meanOver = [&](double fromMm, double toMm) {
            return cv::mean(rowMeans.rowRange(rowAt(fromMm), rowAt(toMm)))[0];
        };
        const int below = rowAt(f.ccaDepthMm + a.ccaLumenRadiusMm + 3.0);
        cv::Point peak;
        cv::minMaxLoc(rowMeans.rowRange(below, area.height), nullptr, nullptr, nullptr, &peak);
        const double surfaceMm = (below + peak.y + 0.5) * mmPerRow;
        const double expectedMm = a.boneDepthMm - f.indentationMm;
        QVERIFY2(std::abs(surfaceMm - expectedMm) < 3.0,
                 qPrintable(QString("surface at %1 mm, the anatomy's at %2").arg(surfaceMm).arg(expectedMm)));
        const double tissue = meanOver(surfaceMm - 6.0, surfaceMm - 2.0);
        const double surface = rowMeans.at<double>(below + peak.y);
        const double shadow = meanOver(surfaceMm + 2.0, surfaceMm + 8.0);
        qInfo("bone surface %.1f mm: tissue above %.3g, surface %.3g, shadow %.3g", surfaceMm, tissue,
              surface, shadow);
        QVERIFY(surface > 2.0 * tissue);
        QVERIFY(shadow < 0.2 * tissue);
    }

    void noContactIsBlack() {
        Subject s;
        BModeRenderer renderer;
        const auto& f = renderer.render(s, probeOverCca(s, 0.0, 5.0), 0.0);  // 5 mm above the skin
        QCOMPARE(f.contactFraction, 0.0);
        QVERIFY2(cv::mean(f.grey)[0] < 3.0, qPrintable(QString::number(cv::mean(f.grey)[0])));
        double maxGrey = 0.0;
        cv::minMaxLoc(f.grey, nullptr, &maxGrey);
        QVERIFY(maxGrey > 0.0);  // the probe's own noise is there
    }

    void tiltGivesADarkBandOnTheLiftedSide_data() {
        QTest::addColumn<double>("tiltDeg");
        QTest::addColumn<int>("side");
        QTest::newRow("tilted one way") << 8.0 << static_cast<int>(ultrasound::Side::Right);
        QTest::newRow("tilted the other") << -8.0 << static_cast<int>(ultrasound::Side::Left);
    }
    void tiltGivesADarkBandOnTheLiftedSide() {
        QFETCH(double, tiltDeg);
        QFETCH(int, side);
        Subject s;
        // Rotate about the elevation axis (tilt along the array): one end of the face lifts off the skin.
        ProbePose pose = probeOverCca(s, 0.0, 0.0);
        pose.patientFromProbe.rotate(
            Eigen::AngleAxisd(tiltDeg * 3.14159265 / 180.0, Eigen::Vector3d::UnitY()));
        BModeRenderer renderer;
        const auto& f = renderer.render(s, pose, 0.0);
        QVERIFY(f.contactFraction < 0.95 && f.contactFraction > 0.3);
        ultrasound::BModeAnalyzer analyzer;
        analyzer.setFixedArea(f.imageArea);
        const auto& a = analyzer.analyze(f.grey, spacing());
        QVERIFY(a.partialContact.partial);
        QCOMPARE(static_cast<int>(a.partialContact.side), side);
    }

    // The transmit frequency (a scanner's penetration preset): attenuation in dB is proportional to it, so
    // a lower one shows deep tissue brighter, less the tissue's weaker backscatter (amplitude as f^0.6); the
    // speckle stays fully developed, its grain grows with the wavelength; at the preset nothing changes.
    void aLowerFrequencyReachesDeeperAtACoarserGrain_data() {
        QTest::addColumn<double>("frequencyMhz");
        QTest::newRow("the preset, 13 MHz") << 13.0;
        QTest::newRow("10.25 MHz") << 10.25;
        QTest::newRow("7.5 MHz, the band's bottom") << 7.5;
    }
    void aLowerFrequencyReachesDeeperAtACoarserGrain() {
        QFETCH(double, frequencyMhz);
        Subject s;
        s.speckle = 1.0;
        s.attenuationDbCmMhz = 0.9;                    // 0.25 over the preset's TGC
        const auto pose = probeOverCca(s, 25.0, 0.0);  // homogeneous deep tissue, as for the speckle check
        BModeRenderer preset;
        const RenderedFrame atPreset = preset.render(s, pose, 0.0);
        const cv::Mat presetEnvelope = atPreset.envelope.clone();
        BModeRenderer renderer;
        renderer.setFrequency(frequencyMhz);
        QCOMPARE(renderer.frequencyMhz(), frequencyMhz);
        const cv::Mat envelope = renderer.render(s, pose, 0.0).envelope.clone();  // it draws again below
        const cv::Rect area = atPreset.imageArea;
        const double dz = renderer.spec().pixelMm();
        const int y0 = static_cast<int>(16.0 / dz);
        const int y1 = static_cast<int>(26.0 / dz);
        const cv::Range cols(area.x + 30, area.x + area.width - 30);
        // Brightness at 21 mm against the preset's: the round trip's excess attenuation saved, less the
        // backscatter lost.
        const double ratio = cv::mean(envelope(cv::Range(y0, y1), cols))[0] /
                             cv::mean(presetEnvelope(cv::Range(y0, y1), cols))[0];
        const double savedDb = (s.attenuationDbCmMhz - 0.65) * (13.0 - frequencyMhz) * 2.0 * 2.1;
        const double expected = std::pow(10.0, savedDb / 20.0) * std::pow(frequencyMhz / 13.0, 0.6);
        const Speckle speckle = speckleIn(envelope(cv::Range(y0, y1), cols));
        // The grain where the receiver's white noise does not narrow it: no excess attenuation, 10 dB more
        // gain.
        Subject clear = s;
        clear.attenuationDbCmMhz = 0.65;
        clear.gainDb = 10.0;
        const Speckle presetSpeckle =
            speckleIn(preset.render(clear, pose, 0.0).envelope(cv::Range(y0, y1), cols));
        const Speckle clearSpeckle =
            speckleIn(renderer.render(clear, pose, 0.0).envelope(cv::Range(y0, y1), cols));
        const double grain = clearSpeckle.halfLagPx / presetSpeckle.halfLagPx;
        qInfo(
            "%.2f MHz: deep tissue x%.2f the preset's (model %.2f), speckle SNR %.2f, grain %.2f px (x%.2f)",
            frequencyMhz, ratio, expected, speckle.snr, clearSpeckle.halfLagPx, grain);
        QVERIFY2(std::abs(ratio / expected - 1.0) < 0.15, "deep tissue's brightness off the model");
        QVERIFY2(std::abs(speckle.snr - 1.91) < 0.191, "speckle no longer fully developed");
        QVERIFY2(std::abs(grain / (13.0 / frequencyMhz) - 1.0) < 0.2, "grain not as the wavelength");
        if (frequencyMhz == 13.0) {
            QCOMPARE(cv::norm(envelope, presetEnvelope, cv::NORM_INF), 0.0);  // the preset is untouched
        }
        QVERIFY_THROWS_EXCEPTION(UsageError, renderer.setFrequency(5.0));  // below the band
        QVERIFY_THROWS_EXCEPTION(UsageError, renderer.setFrequency(15.0));
        QCOMPARE(renderer.frequencyMhz(), frequencyMhz);  // a refused setting changes nothing
    }

    // The renderer's own blur is OpenCV's separable filter with reflected borders, along the beams and across
    // them: a random complex field through both, written beam by beam and read row by row; for the preset's
    // kernels, the widest ones (7.5 MHz), and a field barely wider than its lateral kernel. The beams come in
    // the renderer's order, with some under air (cleared, not taken) between them, or in reverse: the image
    // must not depend on the order. With beam lines several pixels apart, the filter runs on the lines laid
    // onto the pixel grid, zeros between them, times the pixels per line (reflected about the first and the
    // last line), and the image has pixels past the last line as well.
    void thePointSpreadIsOpenCvsSeparableBlur_data() {
        QTest::addColumn<int>("axialTaps");
        QTest::addColumn<int>("lateralTaps");
        QTest::addColumn<int>("pixels");
        QTest::addColumn<int>("samples");
        QTest::addColumn<int>("pixelsPerLine");
        QTest::addColumn<bool>("reverse");
        QTest::addColumn<int>("clearEvery");  // every n-th beam is under air; 0: none
        QTest::newRow("preset, in reverse") << 7 << 11 << 456 << 480 << 1 << true << 0;
        QTest::newRow("preset, in order, every 7th under air") << 7 << 11 << 456 << 480 << 1 << false << 7;
        QTest::newRow("7.5 MHz, in order") << 11 << 19 << 456 << 480 << 1 << false << 0;
        QTest::newRow("small field, in reverse, every 3rd under air") << 5 << 7 << 4 << 21 << 1 << true << 3;
        QTest::newRow("small field, in order") << 5 << 7 << 4 << 21 << 1 << false << 0;
        QTest::newRow("lines 2 px apart, preset, every 7th under air")
            << 7 << 11 << 456 << 480 << 2 << false << 7;
        QTest::newRow("lines 2 px apart, 7.5 MHz, in reverse") << 11 << 19 << 456 << 480 << 2 << true << 0;
        QTest::newRow("lines 2 px apart, the last on the last pixel")
            << 7 << 11 << 455 << 480 << 2 << false << 0;
        QTest::newRow("lines 5 px apart, 20 mm deep") << 7 << 21 << 456 << 480 << 5 << false << 3;
        QTest::newRow("lines 3 px apart, small field") << 5 << 7 << 10 << 21 << 3 << true << 0;
    }
    void thePointSpreadIsOpenCvsSeparableBlur() {
        QFETCH(int, axialTaps);
        QFETCH(int, lateralTaps);
        QFETCH(int, pixels);
        QFETCH(int, samples);
        QFETCH(int, pixelsPerLine);
        QFETCH(bool, reverse);
        QFETCH(int, clearEvery);
        const auto kernel = [](int taps) {
            const cv::Mat k = cv::getGaussianKernel(taps, taps / 4.0, CV_32F) * 1.3;
            return std::vector<float>(k.begin<float>(), k.end<float>());
        };
        detail::PointSpread psf;
        psf.configure(kernel(axialTaps), kernel(lateralTaps), pixels, samples, pixelsPerLine);
        const int lines = psf.lines();
        QCOMPARE(lines, (pixels - 1) / pixelsPerLine + 1);
        cv::Mat field(lines, samples, CV_32FC2);  // a row per beam line, as the renderer writes it
        cv::randn(field, 0.0, 1.0);
        const auto underAir = [&](int b) { return clearEvery > 0 && b % clearEvery == clearEvery - 1; };
        // The lines on the pixel grid, reflected about the first and the last line as far as the kernel
        // reaches from any pixel, then filtered in the middle.
        const int spanned = (lines - 1) * pixelsPerLine + 1;  // pixel columns from the first line to the last
        const int half = lateralTaps / 2;
        cv::Mat grid = cv::Mat::zeros(spanned, samples, CV_32FC2);
        for (int b = 0; b < lines; ++b) {
            if (!underAir(b)) {
                field.row(b).copyTo(grid.row(b * pixelsPerLine));
            }
        }
        grid *= pixelsPerLine;
        cv::Mat padded;
        cv::copyMakeBorder(grid, padded, half, half + pixels - spanned, 0, 0, cv::BORDER_REFLECT_101);
        cv::Mat expected;
        cv::sepFilter2D(padded, expected, CV_32F, cv::Mat(kernel(axialTaps)), cv::Mat(kernel(lateralTaps)),
                        cv::Point(-1, -1), 0.0, cv::BORDER_REFLECT_101);
        expected = expected.rowRange(half, half + pixels).t();  // a row per image row
        for (int i = 0; i < lines; ++i) {
            const int b = reverse ? lines - 1 - i : i;
            std::copy_n(field.ptr<float>(b), 2 * samples, psf.beamField());  // what a cleared beam ignores
            if (underAir(b)) {
                psf.clearBeam(b);
            } else {
                psf.takeBeam(b);
            }
        }
        double worst = 0.0;
        for (int v = 0; v < samples; ++v) {
            const cv::Mat row(1, pixels, CV_32FC2, const_cast<float*>(psf.row(v)));
            worst = std::max(worst, cv::norm(row, expected.row(v), cv::NORM_INF));
        }
        QVERIFY2(worst < 1e-5, qPrintable(QString::number(worst)));
        // Beams without echo blur to zeros, whatever was written before.
        for (int b = 0; b < lines; ++b) {
            psf.clearBeam(b);
        }
        QCOMPARE(
            cv::norm(cv::Mat(1, pixels, CV_32FC2, const_cast<float*>(psf.row(samples - 1))), cv::NORM_INF),
            0.0);
        QVERIFY_THROWS_EXCEPTION(UsageError, psf.takeBeam(lines));
        QVERIFY_THROWS_EXCEPTION(UsageError, (void)psf.row(-1));
        QVERIFY_THROWS_EXCEPTION(UsageError, psf.configure(kernel(4), kernel(3), pixels, samples));
        QVERIFY_THROWS_EXCEPTION(UsageError,
                                 psf.configure(kernel(3), kernel(2 * pixels + 1), pixels, samples));
        QVERIFY_THROWS_EXCEPTION(UsageError, psf.configure(kernel(3), kernel(3), pixels, samples, 0));
    }

    // Beam lines some pixels apart (ProbeSpec::lineSpacingMm) leave the image as a line on every pixel
    // column gave it: deep tissue's speckle (its mean, still fully developed, its grain the beam's and not
    // the lines'), the bone surface's coherent echo (the brightest row over the artery), and speckle that
    // moves with the tissue: the probe slid by a pixel along the array shows the same speckle a pixel over
    // (with each line's own scatterers only, it decorrelated to 0.02).
    void beamLinesApartKeepTheImage_data() {
        QTest::addColumn<double>("depthMm");
        QTest::addColumn<int>("pixelsPerLine");
        QTest::newRow("the preset's 40 mm: 2 px") << 40.0 << 2;
        QTest::newRow("30 mm: 3 px") << 30.0 << 3;
        QTest::newRow("50 mm: 2 px of 0.104 mm") << 50.0 << 2;
    }
    void beamLinesApartKeepTheImage() {
        QFETCH(double, depthMm);
        QFETCH(int, pixelsPerLine);
        ProbeSpec apart;
        apart.depthMm = depthMm;
        ProbeSpec everyColumn = apart;
        everyColumn.lineSpacingMm = 0.0;
        QCOMPARE(everyColumn.pixelsPerLine(), 1);
        QCOMPARE(apart.pixelsPerLine(), pixelsPerLine);
        BModeRenderer fine(everyColumn);
        BModeRenderer coarse(apart);
        Subject s;
        const auto deep = probeOverCca(s, 25.0, 0.0);  // homogeneous deep tissue, as for the speckle check
        auto slid = deep;
        slid.patientFromProbe.translate(Eigen::Vector3d(apart.pixelMm(), 0.0, 0.0));
        const cv::Rect area = fine.render(s, deep, 0.0).imageArea;
        const cv::Range rows(static_cast<int>(16.0 / apart.pixelMm()),
                             static_cast<int>(26.0 / apart.pixelMm()));
        const cv::Range cols(area.x + 30, area.x + area.width - 30);
        const cv::Mat fineTissue = fine.render(s, deep, 0.0).envelope(rows, cols).clone();
        const cv::Mat coarseTissue = coarse.render(s, deep, 0.0).envelope(rows, cols).clone();
        const double level = cv::mean(coarseTissue)[0] / cv::mean(fineTissue)[0];
        const Speckle fineSpeckle = speckleIn(fineTissue);
        const Speckle coarseSpeckle = speckleIn(coarseTissue);
        // The slid probe's image a pixel over (the tissue moved the other way in the image).
        const cv::Mat slidTissue =
            coarse.render(s, slid, 0.0).envelope(rows, cv::Range(cols.start - 1, cols.end - 1)).clone();
        cv::Mat moved;
        cv::matchTemplate(slidTissue, coarseTissue, moved, cv::TM_CCOEFF_NORMED);
        const auto brightestRow = [&](BModeRenderer& renderer) {
            cv::Mat rowMeans;
            cv::reduce(renderer.render(s, probeOverCca(s, 0.0, 0.0), 0.0).envelope(cv::Range::all(), cols),
                       rowMeans, 1, cv::REDUCE_AVG);
            double most = 0.0;
            cv::minMaxLoc(rowMeans, nullptr, &most);
            return most;
        };
        const double coherent = brightestRow(coarse) / brightestRow(fine);
        qInfo(
            "lines %d px apart: tissue x%.3f, speckle SNR %.2f (%.2f), grain %.2f px (%.2f), bone's echo "
            "x%.3f, slid a pixel %.3f",
            pixelsPerLine, level, coarseSpeckle.snr, fineSpeckle.snr, coarseSpeckle.halfLagPx,
            fineSpeckle.halfLagPx, coherent, moved.at<float>(0, 0));
        QVERIFY2(std::abs(level - 1.0) < 0.03, "speckle's level changed with the lines");
        QVERIFY2(std::abs(coarseSpeckle.snr - 1.91) < 0.191, "speckle no longer fully developed");
        QVERIFY2(std::abs(coarseSpeckle.halfLagPx / fineSpeckle.halfLagPx - 1.0) < 0.1,
                 "speckle's grain follows the lines, not the beam");
        QVERIFY2(std::abs(coherent - 1.0) < 0.03, "a coherent echo's level changed with the lines");
        QVERIFY2(moved.at<float>(0, 0) > 0.95, "speckle does not move with the tissue");
    }

    void renderingIsDeterministic() {
        Subject s;
        s.motion.breathingMm = 1.0;
        BModeRenderer one;
        BModeRenderer two;
        const auto pose = probeOverCca(s, 1.0, -1.0);
        const cv::Mat a = one.render(s, pose, 2.5).grey.clone();
        const cv::Mat b = two.render(s, pose, 2.5).grey.clone();
        QCOMPARE(cv::norm(a, b, cv::NORM_INF), 0.0);
        Subject other = s;
        other.seed = s.seed + 1;
        QVERIFY(cv::norm(a, two.render(other, pose, 2.5).grey, cv::NORM_L1) > 0.0);
    }

    // The speckle lies in the tissue: where the neck moves (a swallow slides it along itself) the image's
    // speckle moves with it, by as much as the vessels do, against a probe held still. Measured with the
    // analysis' own tissue-motion estimate; with the speckle laid out in the patient frame instead it stayed
    // where it was (0.0 mm) while the vessels moved.
    void theSpeckleMovesWithTheNeck_data() {
        QTest::addColumn<double>("alongNeckMm");  // the event's translation along the neck (the array)
        QTest::newRow("still") << 0.0;
        QTest::newRow("1 mm along the neck") << 1.0;
        QTest::newRow("1.5 mm back along it") << -1.5;
        QTest::newRow("3 mm along it") << 3.0;
    }
    void theSpeckleMovesWithTheNeck() {
        QFETCH(double, alongNeckMm);
        Subject s;
        s.motion.events.push_back({.tS = 1.0, .translationMm = {0.0, alongNeckMm, 0.0}, .rotationDeg = {}});
        const auto pose = probeOverCca(s, 1.0, -1.0);
        BModeRenderer renderer;
        ultrasound::TissueMotion motion;
        const auto& before = renderer.render(s, pose, 0.5);
        QVERIFY(!motion.update(before.grey, before.imageArea, spacing()));
        const auto& after = renderer.render(s, pose, 2.0);
        const auto shift = motion.update(after.grey, after.imageArea, spacing());
        QVERIFY(shift && shift->alongMm && shift->depthMm);
        QVERIFY2(std::abs(*shift->alongMm - alongNeckMm) < 0.1 + 0.1 * std::abs(alongNeckMm) &&
                     std::abs(*shift->depthMm) < 0.1,
                 qPrintable(QString("%1 mm along, %2 down").arg(*shift->alongMm).arg(*shift->depthMm)));
    }

    // Over a drawn cohort, a probe laid on the skin over the artery shows a CCA the detector finds, with its
    // diameter. Not every one: a yawed artery leaves the plane and an adjacent IJV can merge with it, which
    // is what the probe sequence is for.
    void theDetectorFindsTheCcaAcrossACohort() {
        const auto cohort = drawCohort(30, 1, false);
        BModeRenderer renderer;
        ultrasound::BModeAnalyzer analyzer;
        int found = 0;
        int measured = 0;
        for (const auto& s : cohort) {
            const auto& f = renderer.render(s, probeOverCca(s, 0.0, -0.5), 0.0);
            const auto& a = analyzer.analyze(f.grey, renderer.spec().pixelMm());
            found += a.cca.cca ? 1 : 0;
            measured += a.cca.cca && std::abs(*a.cca.diameterMm - s.ccaDiameterMm) < 1.0 ? 1 : 0;
        }
        qInfo("CCA found on %d of 30 subjects, diameter within 1 mm on %d", found, measured);
        QVERIFY(found >= 27);
        QVERIFY(measured >= 21);
    }

    void theVirtualPatientIsASourceLikeAnyOther() {
        SimUltrasoundSource source(Subject{}, 20.0);
        devices::UltrasoundSource& asDevice = source;  // what the engine holds
        QCOMPARE(asDevice.backend(), std::string_view("sim"));
        QVERIFY(asDevice.spacingMm().has_value());
        const auto a = asDevice.next();
        const auto b = asDevice.next();
        QCOMPARE(a.status, devices::ReadStatus::Ok);
        QCOMPARE(a.frame.grey.type(), CV_8UC1);
        QCOMPARE(b.frame.index, 1U);
        QCOMPARE(b.frame.tS, 0.05);
        QVERIFY(cv::norm(a.frame.grey, b.frame.grey, cv::NORM_L1) > 0.0);  // frames own their pixels
        QVERIFY(source.lastFrame().planeOffsetMm < 0.05);
        source.setProbePose(probeOverCca(Subject{}, 2.0, 0.0));
        (void)asDevice.next();
        // 2 mm more lateral, normal to the curved skin, turns the plane about the neck's axis by the
        // difference of the two positions' angles: it passes the CCA (R - depth from the axis) at (R - depth)
        // sin(that angle).
        const Subject d;
        const double turn =
            std::asin((d.ccaLateralMm + 2.0) / d.neckRadiusMm) - std::asin(d.ccaLateralMm / d.neckRadiusMm);
        const double expected = (d.neckRadiusMm - d.ccaDepthMm) * std::sin(turn);
        QVERIFY2(std::abs(source.lastFrame().planeOffsetMm - expected) < 0.1,
                 qPrintable(QString::number(source.lastFrame().planeOffsetMm)));
        const auto ok = SimUltrasoundSource::probe("");
        QCOMPARE(ok.state, devices::DeviceState::Ready);
        const auto bad = SimUltrasoundSource::probe("/nonexistent/subject.json");
        QCOMPARE(bad.state, devices::DeviceState::Unavailable);
        QVERIFY(bad.detail.find("/nonexistent/subject.json") != std::string::npos);
    }

    void theDetectorFindsTheVirtualCca() {
        Subject s;
        BModeRenderer renderer;
        const auto& f = renderer.render(s, probeOverCca(s, 0.0, -0.5), 0.0);
        QVERIFY(f.planeOffsetMm < 0.05);
        ultrasound::BModeAnalyzer analyzer;
        const auto& a = analyzer.analyze(f.grey, spacing());
        QVERIFY2(a.cca.cca && a.cca.clear, a.cca.reason);
        QVERIFY2(std::abs(*a.cca.diameterMm - s.ccaDiameterMm) < 1.0,
                 qPrintable(QString::number(*a.cca.diameterMm)));
    }
};

QTEST_GUILESS_MAIN(TestSimBmode)
#include "test_sim_bmode.moc"
