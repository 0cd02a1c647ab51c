// The probe sequence without the virtual patient: the lumen-profile peak, the surface path, the parameters,
// and the state machine's guarded transitions driven by scripted image results and robot states.

#include <QtTest>

#include <functional>
#include <limits>

#include "sonopilot/core/config.hpp"
#include "sonopilot/core/errors.hpp"
#include "sonopilot/sequence/lumen_profile.hpp"
#include "sonopilot/sequence/probe_sequence.hpp"
#include "sonopilot/sequence/surface_path.hpp"

using namespace sonopilot;
using namespace sonopilot::sequence;

namespace {

constexpr double kCycleS = 0.005;
constexpr double kDegree = 3.14159265358979323846 / 180.0;

// How far `pose` is turned about the beam (probe z) from `from`, in radians.
double turnAboutBeam(const Eigen::Isometry3d& from, const Eigen::Isometry3d& pose) {
    const Eigen::Matrix3d r = from.linear().transpose() * pose.linear();
    return std::atan2(r(1, 0), r(0, 0));
}

// The probe's Start pose: 150 mm below the base, the beam along base -z.
Eigen::Isometry3d startPose() {
    Eigen::Isometry3d p = Eigen::Isometry3d::Identity();
    p.linear() = Eigen::AngleAxisd(3.14159265358979323846, Eigen::Vector3d::UnitX()).toRotationMatrix();
    p.translation() = Eigen::Vector3d(0.0, 0.0, 90.0);
    return p;
}

// Drives a sequence cycle by cycle on a scripted time line; the robot follows every target exactly.
struct Script {
    ProbeSequence seq;
    double t = 0.0;
    Eigen::Isometry3d setpoint = startPose();
    std::uint64_t frame = 0;
    SequenceOutput last;

    explicit Script(SequenceParams p = {}) : seq(p) {}

    /// The limiter between the sequence and the robot, where a test needs one: the setpoint for a target.
    std::function<Eigen::Isometry3d(const Eigen::Isometry3d&)> limiter;
    std::optional<double> forceN;  ///< the robot's measured contact force, where it measures one
    /// Or a spring: the force grows by `stiffnessNPerMm` per mm the setpoint lies below `skinZ` (base z).
    std::optional<double> skinZ;
    double stiffnessNPerMm = 1.0;

    SequenceOutput cycle(std::optional<ImageFeedback> image = std::nullopt, bool ready = true,
                         bool faulted = false, bool manual = false) {
        t += kCycleS;
        SequenceInput in{
            .tS = t, .setpoint = setpoint, .robotReady = ready, .robotFaulted = faulted, .manual = manual};
        in.image = image;
        in.forceN =
            skinZ
                ? std::optional<double>(stiffnessNPerMm * std::max(0.0, *skinZ - setpoint.translation().z()))
                : forceN;
        last = seq.cycle(in);
        if (last.target) {
            setpoint = limiter ? limiter(*last.target) : *last.target;
        }
        return last;
    }
    // A fresh analysed frame taken now.
    ImageFeedback image(bool tissue, bool contactEvent = false) {
        ImageFeedback f;
        f.frameIndex = ++frame;
        f.frameS = t;
        f.analysedS = t;
        f.ok = true;
        f.tissueVisible = tissue;
        f.contactEvent = contactEvent;
        return f;
    }
    // Cycles `seconds` with a frame every 50 ms.
    void run(double seconds, bool tissue) {
        for (int k = 0; k < static_cast<int>(seconds / kCycleS); ++k) {
            (void)cycle(k % 10 == 0 ? std::optional<ImageFeedback>(image(tissue)) : std::nullopt);
        }
    }
    // A frame showing a clear longitudinal section `depthMm` below the face; `followed`: the band at the
    // followed depth is this vessel (when the sequence follows one).
    ImageFeedback vesselFrame(double depthMm = 15.0, bool followed = true) {
        ImageFeedback f = image(true);
        f.vessel = true;
        f.clear = true;
        f.diameterMm = 7.0;
        f.depthMm = depthMm;
        f.intimaScore = 500;
        f.chordCurvature = 0.0;
        f.scanEpoch = seq.scanEpoch();
        if (followed) {
            f.followedDiameterMm = 7.0;
            f.followedDepthMm = depthMm;
            f.followedIsVessel = true;
        }
        return f;
    }
    // A frame of a 7 mm artery whose axis lies `offsetMm` across the image plane: the chord is the lumen's
    // there, and the score 450 over the wall's plain echo plus up to 250 of specular intima, `intima` (0-1)
    // of it.
    ImageFeedback arteryFrame(double offsetMm, double intima) {
        constexpr double kRadiusMm = 3.5;
        ImageFeedback f = vesselFrame();
        f.diameterMm = 2.0 * std::sqrt(std::max(0.01, kRadiusMm * kRadiusMm - offsetMm * offsetMm));
        f.followedDiameterMm = f.diameterMm;
        f.intimaScore = 450 + static_cast<int>(250.0 * intima);
        return f;
    }
    // How far the setpoint has moved along the probe's y (the elevation: across the artery) from `from`.
    [[nodiscard]] double acrossFromMm(const Eigen::Isometry3d& from) const {
        return (setpoint.translation() - from.translation()).dot(from.linear().col(1));
    }
    // Cycles until `state` (or `seconds` pass), a frame every 50 ms from `next()`.
    template <typename Frame>
    void runUntil(State state, double seconds, Frame next) {
        for (int k = 0; k < static_cast<int>(seconds / kCycleS) && seq.state() != state; ++k) {
            (void)cycle(k % 10 == 0 ? std::optional<ImageFeedback>(next()) : std::nullopt);
        }
    }
    // From the search to the end of the IJV test on a 7 mm vessel `depthMm` deep, which the 7 mm press
    // collapses to 2 mm where `vein` (the artery keeps its 7 mm); returns the state the test ended in.
    State pressVesselAt(double depthMm, bool vein) { return pressVesselTo(depthMm, vein ? 2.0 : 7.0); }
    // The same, the vessel `pressedMm` wide under the press.
    // `passes`: the vessel passes the analysis' checks on every frame of the test; where not, on one frame
    // in four, the others showing only its band at the followed depth (`band`: there at all).
    State pressVesselTo(double depthMm, double pressedMm, bool passes = true, bool band = true) {
        runUntil(State::IjvTest, 120.0, [&] { return vesselFrame(depthMm); });
        if (seq.state() != State::IjvTest) {
            return seq.state();
        }
        const Eigen::Isometry3d entry = setpoint;
        for (int k = 0; k < static_cast<int>(20.0 / kCycleS) && seq.state() == State::IjvTest; ++k) {
            std::optional<ImageFeedback> f;
            if (k % 10 == 0) {
                f = vesselFrame(depthMm);
                // Pressed: along the beam (probe +z), which the path's turns tilt away from the base's -z.
                if ((entry.inverse() * setpoint).translation().z() > 3.0) {
                    f->diameterMm = pressedMm;
                    f->followedDiameterMm = pressedMm;
                }
                if (!passes && k % 40 != 0) {
                    f->vessel = false;
                    f->clear = false;
                    f->followedIsVessel = false;
                    if (!band) {
                        f->followedDiameterMm.reset();
                    }
                }
            }
            (void)cycle(f);
        }
        for (int k = 0; k < static_cast<int>(10.0 / kCycleS) && seq.state() == State::Retracting; ++k) {
            (void)cycle();
        }
        return seq.state();
    }
    // Down to contact: starts, approaches off the skin, then the frame that shows tissue.
    void reachContact() {
        seq.start(t);
        run(0.5, false);
        (void)cycle(image(true, true));
        run(1.0, true);
    }
    // On through the surface path: each step up and forward sees nothing, then a frame shows the skin again.
    void reachCcaSearch() {
        reachContact();
        for (int step = 0; step < 10 && seq.state() == State::SurfacePath; ++step) {
            run(1.5, false);
            (void)cycle(image(true, true));
            run(0.5, false);
        }
    }
    // On through the CCA search to the IJV test, the search's frames from `scene(seconds into the search)`.
    template <typename Scene>
    void searchAlong(Scene scene) {
        reachCcaSearch();
        const double searchS = t;
        runUntil(State::IjvTest, 120.0, [&] { return scene(t - searchS); });
    }
    // A vessel `radiusMm` in radius whose axis lies `fromAxisMm` across the plane: its chord where the plane
    // cuts it well inside its wall (`scale`: the chord's share left, under a press), tissue elsewhere.
    ImageFeedback chordFrame(double fromAxisMm, double radiusMm, double scale = 1.0) {
        if (std::abs(fromAxisMm) >= 0.9 * radiusMm) {
            return image(true);
        }
        ImageFeedback f = vesselFrame();
        f.diameterMm = scale * 2.0 * std::sqrt(radiusMm * radiusMm - fromAxisMm * fromAxisMm);
        f.followedDiameterMm = f.diameterMm;
        return f;
    }
    // A straight path: where it starts, its direction and its length.
    struct Line {
        Eigen::Vector3d origin;
        Eigen::Vector3d along;
        double lengthMm = 0.0;
    };
    // On flat skin, found by force, to the CCA search: the path is straight.
    Line reachCcaSearchOnFlatSkin() {
        skinZ = 80.0;
        seq.start(t);
        runUntil(State::CcaSearch, 60.0, [&] { return image(false); });
        const SurfacePath& path = seq.surfacePath();
        const Eigen::Vector3d origin = path.at(0.0).translation();
        const Eigen::Vector3d chord = path.at(path.end()).translation() - origin;
        return {origin, chord.normalized(), chord.norm()};
    }
    // On to the intima search on a clear 7 mm artery 15 mm deep, which shows wherever the probe scans.
    void reachIntimaSearch() {
        reachCcaSearch();
        runUntil(State::IntimaSearch, 120.0, [&] { return vesselFrame(); });
    }
    // On to a hold on a clear 7 mm artery 15 mm deep, which shows wherever the probe scans.
    void reachHolding() {
        reachCcaSearch();
        runUntil(State::Holding, 120.0, [&] { return vesselFrame(); });
    }
};

}  // namespace

class TestSequence : public QObject {
    Q_OBJECT

private slots:
    void lumenProfileFindsTheAxis_data() {
        QTest::addColumn<double>("axisMm");
        QTest::addColumn<double>("noiseMm");
        QTest::addColumn<double>("tolerance");
        QTest::addColumn<double>("mediaMm");
        QTest::newRow("centred, clean") << 0.0 << 0.0 << 0.02 << 0.0;
        QTest::newRow("left, clean") << -0.7 << 0.0 << 0.02 << 0.0;
        QTest::newRow("right, noisy") << 1.1 << 0.3 << 0.2 << 0.0;
        QTest::newRow("left, noisy") << -0.4 << 0.3 << 0.2 << 0.0;
        // Off the axis the dark media adds to the lumen; on it (within 0.4 mm) the specular intima ends it,
        // so the chord dips there: by 23% of its square with 0.45 mm of media, by 15% with 0.3. Left in the
        // fit, the dip pulls its top 0.05 mm off the axis here (a cut at 20% below the first fit kept both).
        QTest::newRow("a deep dip on the axis") << 0.3 << 0.0 << 0.03 << 0.45;
        QTest::newRow("a shallow dip on the axis") << 0.8 << 0.0 << 0.03 << 0.3;
    }
    void lumenProfileFindsTheAxis() {
        QFETCH(double, axisMm);
        QFETCH(double, noiseMm);
        QFETCH(double, tolerance);
        QFETCH(double, mediaMm);
        constexpr double kRadius = 3.2;
        LumenProfile profile;
        std::uint64_t state = 12345;
        for (double p = -2.5; p <= 2.5; p += 0.05) {
            state = state * 6364136223846793005ULL + 1442695040888963407ULL;
            const double u = static_cast<double>(state >> 11U) / 9007199254740992.0 - 0.5;  // [-0.5, 0.5)
            const double y = p - axisMm;
            profile.add({.pos = p,
                         .diameterMm = 2.0 * std::sqrt(kRadius * kRadius - y * y) + 2.0 * noiseMm * u +
                                       (std::abs(y) > 0.4 ? 2.0 * mediaMm : 0.0),
                         .depthMm = 14.0,
                         .score = 400});
        }
        const auto peak = profile.peak(0.0);
        QVERIFY(peak.has_value());
        QVERIFY2(std::abs(*peak - axisMm) < tolerance,
                 qPrintable(QString("%1 vs %2").arg(*peak).arg(axisMm)));
    }

    void lumenProfileFollowsTheAnchoredVessel() {
        // The artery about -1 mm, a gap, then a wider vein about +3.5 mm (its near half in the scan).
        LumenProfile profile;
        for (double p = -2.5; p <= 4.0; p += 0.05) {
            double d = 0.0;
            if (std::abs(p + 1.0) < 1.4) {
                d = 2.0 * std::sqrt(3.0 * 3.0 - (p + 1.0) * (p + 1.0));
            } else if (p > 1.2) {
                d = 2.0 * std::sqrt(std::max(0.0, 5.0 * 5.0 - (p - 3.5) * (p - 3.5)));
            }
            profile.add(
                {.pos = p, .diameterMm = d, .depthMm = p < 1.2 ? 14.0 : 10.0, .score = p < 0.0 ? 800 : 300});
        }
        const auto artery = profile.peak(0.0);
        QVERIFY(artery && std::abs(*artery + 1.0) < 0.05);
        const auto vein = profile.peak(3.0);
        QVERIFY(vein && *vein > 2.0);
        QCOMPARE(profile.bestScoreNear(-1.0, 0.5), 800);
        QCOMPARE(LumenProfile{}.peak(0.0), std::optional<double>());
    }

    void lumenProfileSeparatesStackedVessels() {
        // The artery (6 mm, 14 mm deep) for p < 1, then without a gap a vein of a like diameter 7 mm
        // shallower: the depth's jump ends the artery's run.
        LumenProfile profile;
        for (double p = -3.0; p <= 4.0; p += 0.05) {
            const bool artery = p < 1.0;
            const double y = artery ? p + 1.0 : p - 3.0;
            const double r = artery ? 3.0 : 3.2;
            profile.add({.pos = p,
                         .diameterMm = 2.0 * std::sqrt(std::max(0.25, r * r - y * y)),
                         .depthMm = artery ? 14.0 : 7.0});
        }
        const auto artery = profile.peak(-1.0);
        QVERIFY(artery && std::abs(*artery + 1.0) < 0.05);
        const auto extent = profile.extent(-1.0);
        QVERIFY(extent && extent->from <= -2.95 && extent->to < 1.0 && extent->to > 0.9);
        QVERIFY(std::abs(extent->widestMm - 6.0) < 0.01);
        const auto vein = profile.peak(3.0);
        QVERIFY(vein && std::abs(*vein - 3.0) < 0.05);
    }

    void lumenProfileScorePeak() {
        // The intima score peaks at -3 deg (in radians below) over noise; the diameter stays flat.
        LumenProfile profile;
        constexpr double kDeg = 3.14159265358979323846 / 180.0;
        std::uint64_t state = 99;
        for (double a = -6.0; a <= 6.0; a += 0.2) {
            state = state * 6364136223846793005ULL + 1442695040888963407ULL;
            const double u = static_cast<double>(state >> 11U) / 9007199254740992.0 - 0.5;
            const double score = 300.0 + 500.0 * std::exp(-0.5 * (a + 3.0) * (a + 3.0)) + 200.0 * u;
            // The double line alone peaks elsewhere, at +2 deg, over a floor of nothing.
            const double line = 400.0 * std::exp(-2.0 * (a - 2.0) * (a - 2.0)) + 20.0 * u;
            profile.add({.pos = a * kDeg,
                         .diameterMm = 6.0,
                         .depthMm = 14.0,
                         .score = static_cast<int>(score),
                         .lineScore = static_cast<int>(std::max(0.0, line))});
        }
        const auto linePeak =
            profile.scorePeak(0.0, 0.25 * kDeg, 0.0, 6.0 * kDeg, &LumenProfile::Sample::lineScore);
        QVERIFY(linePeak);
        QVERIFY2(std::abs(linePeak->pos / kDeg - 2.0) < 0.3,
                 qPrintable(QString::number(linePeak->pos / kDeg)));
        QVERIFY(linePeak->mean > 10.0 * std::max(1.0, linePeak->typical));
        const auto peak = profile.scorePeak(0.0, 0.75 * kDeg, 0.0, 6.0 * kDeg);
        QVERIFY(peak);
        QVERIFY2(std::abs(peak->pos / kDeg + 3.0) < 0.5, qPrintable(QString::number(peak->pos / kDeg)));
        QVERIFY(peak->mean > 1.5 * peak->typical);
        QVERIFY(!LumenProfile{}.scorePeak(0.0, kDeg, 0.0, kDeg));
        // Restricted to positions that leave the peak out: the best of them, on the peak's side.
        const auto elsewhere = profile.scorePeak(0.0, 0.75 * kDeg, -1.0 * kDeg, 1.0 * kDeg);
        QVERIFY(elsewhere);
        QVERIFY2(elsewhere->pos <= -1.7 * kDeg && elsewhere->pos >= -2.05 * kDeg,
                 qPrintable(QString::number(elsewhere->pos / kDeg)));
    }

    void lumenProfileAlignment_data() {
        QTest::addColumn<double>("alignedDeg");
        QTest::addColumn<double>("expectedDeg");  // what the fit gives, looking within 12 degrees
        QTest::addColumn<double>("offset");       // the aligned chord's own curvature
        QTest::newRow("inside the turn") << 2.5 << 2.5 << 0.0;
        QTest::newRow("at its centre") << 0.0 << 0.0 << 0.0;
        QTest::newRow("beyond its range") << -9.0 << -9.0 << 0.0;
        // Beyond the window (hard0020's artery, 14 degrees off): its edge on the artery's side, so that the
        // next turn goes that way (a cap on the squared residuals made every far p0 tie, and the first, 12
        // degrees the wrong way, won).
        QTest::newRow("beyond the window") << 16.0 << 12.0 << 0.0;
        QTest::newRow("beyond the window, the other way") << -16.0 << -12.0 << 0.0;
        // An aligned chord that is not flat (hard0041: -0.05, a 7-degree turn's worth): the fit without an
        // offset put the alignment 7 degrees either side of it, and the turns swung between the two.
        QTest::newRow("a bent chord, inside the turn") << 2.5 << 2.5 << -0.04;
        QTest::newRow("a bent chord, beyond its range") << -9.0 << -9.0 << 0.03;
    }
    void lumenProfileAlignment() {
        // The chord curvature of a tube seen at an angle, as measured (flattened by 0.75), with noise and a
        // leaked contour every tenth frame; a turn of +-6 degrees.
        QFETCH(double, alignedDeg);
        QFETCH(double, expectedDeg);
        QFETCH(double, offset);
        constexpr double kDeg = 3.14159265358979323846 / 180.0;
        LumenProfile profile;
        std::uint64_t state = 7;
        int i = 0;
        for (double a = -6.0; a <= 6.0; a += 0.2, ++i) {
            state = state * 6364136223846793005ULL + 1442695040888963407ULL;
            const double u = static_cast<double>(state >> 11U) / 9007199254740992.0 - 0.5;
            const double t = (a - alignedDeg) * kDeg;
            const double c = i % 10 == 3 ? 0.18 : offset - 4.0 * 0.75 * std::sin(t) * std::sin(t) + 0.01 * u;
            profile.add({.pos = a * kDeg, .diameterMm = 6.0, .depthMm = 14.0, .chordCurvature = c});
        }
        const auto aligned = profile.alignment(0.0, 12.0 * kDeg);
        QVERIFY(aligned);
        QVERIFY2(std::abs(*aligned / kDeg - expectedDeg) < 1.0, qPrintable(QString::number(*aligned / kDeg)));
        LumenProfile unmeasured;
        unmeasured.add({.pos = 0.0, .diameterMm = 6.0, .depthMm = 14.0});
        QVERIFY(!unmeasured.alignment(0.0, kDeg));
    }

    void surfacePathPassesThroughItsPoints() {
        // Four points 7.5 mm apart on a 58 mm neck, each normal to the skin.
        SurfacePath path;
        constexpr double kR = 58.0;
        for (int k = 0; k < 4; ++k) {
            const double a = k * 7.5 / kR;
            Eigen::Isometry3d p = Eigen::Isometry3d::Identity();
            p.linear() = Eigen::AngleAxisd(a, Eigen::Vector3d::UnitX()).toRotationMatrix();
            p.translation() = Eigen::Vector3d(0.0, kR * std::sin(a), kR * std::cos(a));
            QVERIFY(path.add(p));
        }
        QCOMPARE(path.size(), 4);
        for (int k = 0; k < 4; ++k) {
            const double a = k * 7.5 / kR;
            QVERIFY(
                (path.at(k).translation() - Eigen::Vector3d(0.0, kR * std::sin(a), kR * std::cos(a))).norm() <
                1e-9);
        }
        // Between points the spline stays on the circle within 0.05 mm, and the probe turns halfway.
        const Eigen::Isometry3d mid = path.at(1.5);
        QVERIFY2(std::abs(mid.translation().norm() - kR) < 0.05,
                 qPrintable(QString::number(mid.translation().norm())));
        const double angle = Eigen::AngleAxisd(mid.linear()).angle();
        QVERIFY(std::abs(angle - 1.5 * 7.5 / kR) < 1e-6);
        QVERIFY(std::abs(path.mmPerUnit(1.5) - 7.5) < 0.1);
        QCOMPARE(path.at(-1.0).translation(), path.at(0.0).translation());  // clamped to the path
        // Continued: within the path as at(); beyond its ends along their tangents, turning on as the last
        // stretch turned, and on this convex neck above the skin.
        QVERIFY(path.continued(1.5).isApprox(mid, 1e-12));
        for (const auto& [s, end, inward] : {std::tuple{4.0, 3, 2}, std::tuple{-1.0, 0, 1}}) {
            const Eigen::Isometry3d beyond = path.continued(s);
            const Eigen::Vector3d expected = 2.0 * path.at(end).translation() - path.at(inward).translation();
            QVERIFY((beyond.translation() - expected).norm() < 1e-9);
            QVERIFY(beyond.translation().norm() > kR);
            const double turned = Eigen::AngleAxisd(beyond.linear()).angle();
            QVERIFY2(std::abs(turned - std::abs(s) * 7.5 / kR) < 1e-6, qPrintable(QString::number(turned)));
        }
    }

    void paramsHaveThePapersDefaults() {
        const SequenceParams p = sequenceParamsFromConfig(config::Config{});
        QCOMPARE(p.surfaceUpMm, 10.0);
        QCOMPARE(p.surfaceForwardMm, 7.5);
        QCOMPARE(p.surfaceSteps, 3);
        QCOMPARE(p.ijvPressMm, 7.0);
        QCOMPARE(p.intimaStopFraction, 0.8);
        QCOMPARE(p.holdFraction, 0.5);
        QCOMPARE(p.timeBudgetS, 120.0);
        QCOMPARE(p.forwardSign, -1.0);
        config::Config c;
        c.set("sequence.hold_fraction=0.9");
        QVERIFY_THROWS_EXCEPTION(ConfigError, (void)sequenceParamsFromConfig(c));
        config::Config press;
        press.set("safety.max_force_n=8");  // below the IJV press's force cap
        QVERIFY_THROWS_EXCEPTION(ConfigError, (void)sequenceParamsFromConfig(press));
        config::Config touch;
        touch.set("sequence.contact_force_n=9.5");  // above the press's cap: contact would never be found
        QVERIFY_THROWS_EXCEPTION(ConfigError, (void)sequenceParamsFromConfig(touch));
        config::Config light;
        light.set("sequence.ijv_light_force_n=9.0");  // at the press's cap: the IJV press would have no room
        QVERIFY_THROWS_EXCEPTION(ConfigError, (void)sequenceParamsFromConfig(light));
        QCOMPARE(p.holdLowFrames, 30);
        QCOMPARE(p.maxCcaDiameterMm,
                 SequenceParams{}.maxCcaDiameterMm);  // the config's default is the struct's
    }

    // The analysis finds the intima only where the sequence reads it: not in the searches before the
    // intima search, in every other state (the operator's, and the ends of a run, report it). It measures
    // the tissue's slide along the array only while holding, where the probe stands still.
    void theAnalysisMeasuresWhatTheStateReads_data() {
        QTest::addColumn<int>("state");
        QTest::addColumn<bool>("intima");
        QTest::addColumn<bool>("slide");
        struct Reads {
            State state;
            bool intima;
            bool slide;
        };
        const std::array<Reads, 12> states{{{State::Idle, true, false},
                                            {State::Contact, false, false},
                                            {State::SurfacePath, false, false},
                                            {State::CcaSearch, false, false},
                                            {State::IjvTest, false, false},
                                            {State::IntimaSearch, true, false},
                                            {State::Holding, true, true},
                                            {State::Paused, true, false},
                                            {State::Manual, true, false},
                                            {State::Retracting, true, false},
                                            {State::Stopped, true, false},
                                            {State::Faulted, true, false}}};
        for (const auto& r : states) {
            QTest::newRow(stateName(r.state)) << static_cast<int>(r.state) << r.intima << r.slide;
        }
    }
    void theAnalysisMeasuresWhatTheStateReads() {
        QFETCH(int, state);
        QFETCH(bool, intima);
        QFETCH(bool, slide);
        QCOMPARE(readsIntima(static_cast<State>(state)), intima);
        QCOMPARE(readsTissueSlide(static_cast<State>(state)), slide);
    }

    // An angle's scan without the CCA: the next scan says whether a partial CCA was seen, and the scanner is
    // asked to image deeper (where configured), in case the artery lies at the bottom of the image or below;
    // with the deeper image the same angle is scanned once more before the next.
    void theNextSearchAngleSaysWhyAndImagesDeeper_data() {
        QTest::addColumn<bool>("partial");
        QTest::addColumn<double>("deepMm");  // sequence.deep_search_depth_mm
        QTest::newRow("a partial CCA along the path") << true << SequenceParams{}.deepSearchDepthMm;
        QTest::newRow("nothing along the path") << false << 50.0;
        QTest::newRow("nothing, the preset's depth kept") << false << 0.0;
    }
    void theNextSearchAngleSaysWhyAndImagesDeeper() {
        QFETCH(bool, partial);
        QFETCH(double, deepMm);
        SequenceParams p;
        p.deepSearchDepthMm = deepMm;
        Script s(p);
        s.reachCcaSearch();
        QCOMPARE(s.seq.state(), State::CcaSearch);
        QVERIFY(!s.seq.imagingDepthMm());
        // A scan along the path: tissue, no vessel, and (or not) the analysis' partial-CCA locus.
        // Returns the scan that follows (an epoch), in the search; nullopt otherwise.
        const auto scanWithoutTheCca = [&]() -> std::optional<std::uint32_t> {
            const std::uint32_t scan = s.seq.scanEpoch();
            for (int k = 0; k < 60 * 200 && s.seq.scanEpoch() == scan; ++k) {
                std::optional<ImageFeedback> f;
                if (k % 10 == 0) {
                    f = s.image(true);
                    f->partialCca = partial;
                    f->scanEpoch = s.seq.scanEpoch();
                }
                (void)s.cycle(f);
            }
            if (s.seq.state() != State::CcaSearch || s.seq.scanEpoch() == scan) {
                return std::nullopt;
            }
            return s.seq.scanEpoch();
        };
        QVERIFY(scanWithoutTheCca());
        std::string reason = s.seq.lastReason();
        QCOMPARE(s.seq.imagingDepthMm().value_or(0.0), deepMm);
        if (deepMm > 0.0) {
            QVERIFY2(reason.find("again at -0 deg with the image 50 mm deep") != std::string::npos,
                     reason.c_str());
            QCOMPARE(reason.find("partial CCA") != std::string::npos, partial);
            QVERIFY(scanWithoutTheCca());
            reason = s.seq.lastReason();
        }
        QVERIFY2(reason.find("+10 deg (angle 2 of") != std::string::npos, reason.c_str());
        QCOMPARE(reason.find("partial CCA") != std::string::npos, partial);
        QCOMPARE(s.seq.imagingDepthMm().value_or(0.0), deepMm);
        // A new run starts at the preset's depth.
        s.seq.stop(s.t);
        s.run(5.0, true);
        s.seq.start(s.t);
        (void)s.cycle();
        QVERIFY(!s.seq.imagingDepthMm());
    }

    // Held, only the identified vessel counts: another lumen under the probe at another depth (the IJV a head
    // turn brings in) is the artery lost, and the CCA search runs again; the artery itself keeps the hold.
    // After a head turn another lumen can come under the probe; the artery may still show on a frame now
    // and then (a sliver of it at its depth), which does not keep the hold.
    void aHoldCountsOnlyTheIdentifiedVessel_data() {
        QTest::addColumn<int>("arteryEvery");  // frames: one in this many shows the artery (0: none)
        QTest::addColumn<State>("expected");
        QTest::newRow("the identified artery") << 1 << State::Holding;
        QTest::newRow("the artery on one frame in two") << 2 << State::Holding;
        QTest::newRow("another lumen, 5 mm shallower") << 0 << State::CcaSearch;
        QTest::newRow("another lumen, the artery on one frame in five") << 5 << State::CcaSearch;
    }
    void aHoldCountsOnlyTheIdentifiedVessel() {
        QFETCH(int, arteryEvery);
        QFETCH(State, expected);
        Script s;
        s.reachCcaSearch();
        QCOMPARE(s.seq.state(), State::CcaSearch);
        s.runUntil(State::Holding, 120.0, [&] { return s.vesselFrame(); });
        QCOMPARE(s.seq.state(), State::Holding);
        QVERIFY(s.seq.followDepthMm());
        int frames = 0;
        s.runUntil(State::CcaSearch, 3.0, [&] {
            const bool artery = arteryEvery > 0 && frames++ % arteryEvery == 0;
            return s.vesselFrame(artery ? 15.0 : 10.0, artery);
        });
        QCOMPARE(s.seq.state(), expected);
    }

    // Held, the followed depth tracks the artery (the press, the breath), and only the artery: with it out
    // of the plane a moment, the band nearest its depth is another (a dark layer below it), which must not
    // pull the depth off it (it did, millimetres, and the artery back in the plane was lost).
    void theHoldFollowsOnlyTheArterysDepth_data() {
        QTest::addColumn<double>("bandMm");  // the band nearest the followed depth, from the artery's 15 mm
        QTest::addColumn<bool>("isVessel");  // it is the vessel the frame shows
        QTest::addColumn<double>("minMovedMm");  // the followed depth moves this far towards it...
        QTest::addColumn<double>("maxMovedMm");  // ...and no further
        QTest::newRow("the artery, 1 mm deeper") << 1.0 << true << 0.5 << 1.0;
        QTest::newRow("another band, 3 mm deeper") << 3.0 << false << 0.0 << 0.0;
    }
    void theHoldFollowsOnlyTheArterysDepth() {
        QFETCH(double, bandMm);
        QFETCH(bool, isVessel);
        QFETCH(double, minMovedMm);
        QFETCH(double, maxMovedMm);
        Script s;
        s.reachHolding();
        QCOMPARE(s.seq.state(), State::Holding);
        QVERIFY(s.seq.followDepthMm());
        const double before = *s.seq.followDepthMm();
        s.runUntil(State::CcaSearch, 0.4, [&] {  // 8 frames, fewer than lose the artery
            ImageFeedback f = s.vesselFrame(before + bandMm);
            f.followedIsVessel = isVessel;
            return f;
        });
        QCOMPARE(s.seq.state(), State::Holding);
        const double moved = *s.seq.followDepthMm() - before;
        QVERIFY2(moved >= minMovedMm - 1e-9 && moved <= maxMovedMm + 1e-9,
                 qPrintable(QString::number(moved)));
    }

    // The artery lost from the hold moved (a head turn carries it round the neck by millimetres), either way
    // along the path: the held angle's path is scanned both ways before the next angle (and, where the image
    // is still the preset's, once more with the deeper one). Here the artery lies behind the hold, where the
    // search that follows the loss does not go first.
    void aLostHoldScansThePathBothWays_data() {
        QTest::addColumn<bool>("behind");  // the artery shows 3 mm behind the hold; else nowhere
        QTest::addColumn<State>("expected");
        QTest::addColumn<QString>("after");  // the reason of the transition after the way back
        QTest::newRow("the artery behind the hold") << true << State::IjvTest << "clear longitudinal section";
        QTest::newRow("no artery either way")
            << false << State::CcaSearch << "again at -0 deg with the image 50 mm deep";
    }
    void aLostHoldScansThePathBothWays() {
        QFETCH(bool, behind);
        QFETCH(State, expected);
        QFETCH(QString, after);
        Script s;
        s.reachHolding();
        QCOMPARE(s.seq.state(), State::Holding);
        const Eigen::Isometry3d held = s.setpoint;
        s.runUntil(State::CcaSearch, 3.0, [&] { return s.image(true); });  // the artery is lost
        QCOMPARE(s.seq.state(), State::CcaSearch);
        const auto scanningBack = [&] { return std::string(s.seq.lastReason()).find("scanning back"); };
        double wentMm = 0.0;
        for (int k = 0; k < static_cast<int>(30.0 / kCycleS) && scanningBack() == std::string::npos; ++k) {
            (void)s.cycle(k % 10 == 0 ? std::optional<ImageFeedback>(s.image(true)) : std::nullopt);
            wentMm = std::abs(s.acrossFromMm(held)) > std::abs(wentMm) ? s.acrossFromMm(held) : wentMm;
        }
        QVERIFY2(scanningBack() != std::string::npos, s.seq.lastReason());
        QVERIFY2(std::string(s.seq.lastReason()).find("angle 1 of") != std::string::npos, s.seq.lastReason());
        const double arteryMm = wentMm > 0.0 ? -3.0 : 3.0;
        const std::size_t back = s.seq.transitions().size();
        for (int k = 0; k < static_cast<int>(30.0 / kCycleS) && s.seq.transitions().size() == back; ++k) {
            const bool there = behind && std::abs(s.acrossFromMm(held) - arteryMm) < 1.5;
            (void)s.cycle(k % 10 == 0 ? std::optional<ImageFeedback>(there ? s.vesselFrame() : s.image(true))
                                      : std::nullopt);
        }
        QCOMPARE(s.seq.state(), expected);
        QVERIFY2(std::string(s.seq.lastReason()).find(after.toStdString()) != std::string::npos,
                 s.seq.lastReason());
    }

    // The artery lost from the hold, the neck may have carried it past the path's ends (a head turn moves it
    // round the neck by millimetres): the search reaches lost_search_reach_mm either side of where it was
    // (where the IJV test pressed it), past an end along its tangent where that end is nearer.
    void aLostArteryIsSearchedRoundWhereItWas_data() {
        QTest::addColumn<double>("reachMm");
        QTest::newRow("10 mm either side") << 10.0;
        QTest::newRow("the path and its overscan alone") << 0.0;
    }
    void aLostArteryIsSearchedRoundWhereItWas() {
        QFETCH(double, reachMm);
        SequenceParams p;
        p.lostSearchReachMm = reachMm;
        Script s(p);
        const auto [origin, along, lengthMm] = s.reachCcaSearchOnFlatSkin();
        QCOMPARE(s.seq.state(), State::CcaSearch);
        QCOMPARE(s.seq.surfacePath().size(), 4);
        s.runUntil(State::IjvTest, 120.0, [&] { return s.vesselFrame(); });
        QCOMPARE(s.seq.state(), State::IjvTest);
        const double arteryMm = (s.setpoint.translation() - origin).dot(along);
        s.runUntil(State::Holding, 120.0, [&] { return s.vesselFrame(); });
        QCOMPARE(s.seq.state(), State::Holding);
        s.runUntil(State::CcaSearch, 3.0, [&] { return s.image(true); });  // the artery is lost
        QCOMPARE(s.seq.state(), State::CcaSearch);
        // One way to the search's end, then back to the other, where the deeper image's scan begins.
        std::array<double, 2> turnsMm{};
        for (int leg = 0; leg < 2; ++leg) {
            const std::size_t before = s.seq.transitions().size();
            for (int k = 0; k < static_cast<int>(60.0 / kCycleS) && s.seq.transitions().size() == before;
                 ++k) {
                (void)s.cycle(k % 10 == 0 ? std::optional<ImageFeedback>(s.image(true)) : std::nullopt);
            }
            QVERIFY2(std::string(s.seq.lastReason()).find(leg == 0 ? "scanning back" : "50 mm deep") !=
                         std::string::npos,
                     s.seq.lastReason());
            turnsMm[static_cast<std::size_t>(leg)] = (s.setpoint.translation() - origin).dot(along);
        }
        const double lowMm = std::min(turnsMm[0], turnsMm[1]);
        const double highMm = std::max(turnsMm[0], turnsMm[1]);
        // Here the artery lies nearer one end than the reach, and further from the other.
        QVERIFY2((arteryMm + reachMm > lengthMm) != (arteryMm - reachMm < 0.0) || reachMm == 0.0,
                 qPrintable(QString("%1 of %2 mm").arg(arteryMm).arg(lengthMm)));
        // Every search scans path_overscan_mm past the end, the lost artery's at least its reach round it.
        QVERIFY2(std::abs(lowMm - std::min(0.0, arteryMm - reachMm)) < 0.5,
                 qPrintable(QString::number(lowMm)));
        QVERIFY2(std::abs(highMm - std::max(lengthMm + p.pathOverscanMm, arteryMm + reachMm)) < 0.5,
                 qPrintable(QString("%1, the path %2 mm").arg(highMm).arg(lengthMm)));
    }

    // The surface path's four points span 22.5 mm from where the probe started, and an artery may lie just
    // beyond the last (hard0108 of the hard 120: its axis 1.8 mm past the end). Every search scans
    // path_overscan_mm past the end: a 5 mm artery whose axis lies 3 mm past the end is crossed, and
    // pressed within half a millimetre of its axis; on the path alone it never shows.
    void anArteryJustPastThePathsEndIsCrossed_data() {
        QTest::addColumn<double>("overscanMm");
        QTest::addColumn<bool>("crossed");
        QTest::newRow("the default overscan") << SequenceParams{}.pathOverscanMm << true;
        QTest::newRow("the path alone") << 0.0 << false;
    }
    void anArteryJustPastThePathsEndIsCrossed() {
        QFETCH(double, overscanMm);
        QFETCH(bool, crossed);
        constexpr double kRadiusMm = 2.5;
        SequenceParams p;
        p.pathOverscanMm = overscanMm;
        Script s(p);
        const auto [origin, along, lengthMm] = s.reachCcaSearchOnFlatSkin();
        QCOMPARE(s.seq.state(), State::CcaSearch);
        const double arteryMm = lengthMm + 3.0;
        const auto fromAxisMm = [&] { return (s.setpoint.translation() - origin).dot(along) - arteryMm; };
        s.runUntil(State::IjvTest, 40.0, [&] { return s.chordFrame(fromAxisMm(), kRadiusMm); });
        QCOMPARE(s.seq.state() == State::IjvTest, crossed);
        if (crossed) {
            QVERIFY2(std::abs(fromAxisMm()) < 0.5, qPrintable(QString::number(fromAxisMm())));
        }
    }

    // The only vessel along the path narrows by 25% under the press (an artery pressed off its axis narrows
    // so by the skin's slide; the IJV collapses): rejected at the 20% threshold, and excluded, so that no
    // search angle finds a CCA. With the angles used up, the sequence goes back to it and searches its intima
    // as the CCA's, where it changed by less than ijv_fallback_max_change; otherwise it retracts.
    // A time budget that runs out before the angles do sends it back there sooner, with 40 s left.
    // A vessel that shows too seldom in the IJV test, measured on its band, is not taken for the CCA where
    // the band keeps its width (5% here), nor excluded: tested again at every angle, it is the least
    // compressed one to go back to as well.
    void theLeastCompressedVesselIsTakenOnceTheAnglesAreUsedUp_data() {
        QTest::addColumn<bool>("byBand");
        QTest::addColumn<double>("fallbackMaxChange");
        QTest::addColumn<double>("budgetS");
        QTest::addColumn<State>("ends");
        QTest::addColumn<QString>("why");  // in the reason of the search's last transition
        const double max = SequenceParams{}.ijvFallbackMaxChange;
        QTest::newRow("the default") << false << max << 120.0 << State::IntimaSearch << "search angles";
        QTest::newRow("the budget nearly spent")
            << false << max << 75.0 << State::IntimaSearch << "time budget left";
        QTest::newRow("below the vessel's change")
            << false << 0.24 << 120.0 << State::Retracting << "search angles";
        QTest::newRow("never") << false << 0.0 << 120.0 << State::Retracting << "search angles";
        // Tested at every angle, the band runs the search into the time budget before the angles run out.
        QTest::newRow("a band that kept its width")
            << true << max << 120.0 << State::IntimaSearch << "time budget left";
        QTest::newRow("a band, never") << true << 0.0 << 120.0 << State::Retracting << "time budget";
    }
    void theLeastCompressedVesselIsTakenOnceTheAnglesAreUsedUp() {
        QFETCH(bool, byBand);
        QFETCH(double, fallbackMaxChange);
        QFETCH(double, budgetS);
        QFETCH(State, ends);
        QFETCH(QString, why);
        constexpr double kRadiusMm = 3.5;
        SequenceParams p;
        p.ijvFallbackMaxChange = fallbackMaxChange;
        p.timeBudgetS = budgetS;
        Script s(p);
        const auto [origin, along, lengthMm] = s.reachCcaSearchOnFlatSkin();
        QCOMPARE(s.seq.state(), State::CcaSearch);
        const auto fromMiddleMm = [&] {
            return (s.setpoint.translation() - origin).dot(along) - 0.5 * lengthMm;  // the vessel's axis
        };
        std::optional<Eigen::Isometry3d> testFrom;  // where the IJV test began
        std::vector<double> testedAtMm;             // where each IJV test began, from the axis
        s.runUntil(ends, 130.0, [&] {
            const bool testing = s.seq.state() == State::IjvTest;
            if (testing && !testFrom) {
                testedAtMm.push_back(fromMiddleMm());
            }
            testFrom = !testing ? std::nullopt : testFrom ? testFrom : std::optional(s.setpoint);
            const bool pressed = testFrom && (testFrom->inverse() * s.setpoint).translation().z() > 3.0;
            ImageFeedback f = s.chordFrame(fromMiddleMm(), kRadiusMm, !pressed ? 1.0 : byBand ? 0.95 : 0.75);
            if (testing && byBand && f.vessel) {
                f.vessel = f.clear = false;  // its band alone, at the followed depth
            }
            return f;
        });
        QCOMPARE(s.seq.state(), ends);
        QCOMPARE(s.seq.ijvRejections(), byBand ? 0 : 1);
        if (byBand) {
            // Not excluded: tested again and again.
            QVERIFY2(testedAtMm.size() > 1, qPrintable(QString::number(testedAtMm.size())));
        }
        const auto& all = s.seq.transitions();
        const auto last =
            std::find_if(all.rbegin(), all.rend(), [&](const Transition& x) { return x.to == ends; });
        QVERIFY(last != all.rend());
        // Going back is a transition into the search, before the one into the intima search.
        const auto said =
            ends == State::IntimaSearch
                ? std::find_if(last, all.rend(), [](const Transition& x) { return x.to == State::CcaSearch; })
                : last;
        QVERIFY(said != all.rend());
        QVERIFY2(std::string(said->reason.data()).find(why.toStdString()) != std::string::npos,
                 said->reason.data());
        if (ends == State::IntimaSearch) {
            // Back where it was pressed (a band may have been pressed off the axis), and following it.
            const double at = fromMiddleMm();
            QVERIFY2(std::any_of(testedAtMm.begin(), testedAtMm.end(),
                                 [&](double mm) { return std::abs(mm - at) < 0.5; }),
                     qPrintable(QString::number(at)));
            QVERIFY(s.seq.followDepthMm());
        }
    }

    // A breath lifts the neck along the patient's anterior, here 25 degrees from the beam towards the probe's
    // elevation: holding still, the image plane moves 2 x sin(25) = 0.85 mm across the artery; riding the
    // contact force, the probe moves with the neck, and the plane stays on the artery.
    void aHoldRidesTheBreath_data() {
        QTest::addColumn<double>("gain");
        QTest::addColumn<double>("minAcrossMm");
        QTest::addColumn<double>("maxAcrossMm");
        QTest::newRow("riding the breath") << SequenceParams{}.breathFollowGainMmSPerN << 0.0 << 0.15;
        QTest::newRow("holding still") << 0.0 << 0.8 << 0.9;
    }
    void aHoldRidesTheBreath() {
        QFETCH(double, gain);
        QFETCH(double, minAcrossMm);
        QFETCH(double, maxAcrossMm);
        constexpr double kPi = 3.14159265358979323846;
        constexpr double kBreathMm = 2.0;
        constexpr double kBreathS = 4.0;
        SequenceParams p;
        p.breathFollowGainMmSPerN = gain;
        Script s(p);
        s.reachHolding();
        QCOMPARE(s.seq.state(), State::Holding);
        const Eigen::Isometry3d held = s.setpoint;
        const double tilt = 25.0 * kPi / 180.0;
        const Eigen::Vector3d anterior =
            -std::cos(tilt) * held.linear().col(2) + std::sin(tilt) * held.linear().col(1);
        s.seq.setPatientAnterior(anterior);
        const double skinZ = held.translation().z() + 2.0;  // 2 N at 1 N/mm
        const double t0 = s.t;
        double maxAcross = 0.0;
        for (int k = 0; k < static_cast<int>(3.0 * kBreathS / kCycleS); ++k) {
            const double lift = 0.5 * kBreathMm * (1.0 - std::cos(2.0 * kPi * (s.t - t0) / kBreathS));
            s.skinZ = skinZ + lift * anterior.z();
            (void)s.cycle(k % 10 == 0 ? std::optional<ImageFeedback>(s.vesselFrame()) : std::nullopt);
            // Across the artery, which moved with the neck: the setpoint's elevation from the held pose's.
            const Eigen::Vector3d fromNeck = s.setpoint.translation() - held.translation() - lift * anterior;
            maxAcross = std::max(maxAcross, std::abs(fromNeck.dot(held.linear().col(1))));
        }
        QCOMPARE(s.seq.state(), State::Holding);
        QVERIFY2(maxAcross >= minAcrossMm && maxAcross <= maxAcrossMm,
                 qPrintable(QString::number(maxAcross)));
        // Paused mid-breath, the pose holds: neither the follow nor its give-back moves it.
        s.skinZ = skinZ + 0.5 * kBreathMm * anterior.z();
        s.seq.pause(s.t);
        const Eigen::Vector3d paused = s.setpoint.translation();
        s.run(1.0, true);
        QCOMPARE(s.seq.state(), State::Paused);
        QVERIFY((s.setpoint.translation() - paused).norm() < 1e-9);
    }

    // Held, the plane leaves the artery's axis (a head turn, a shift along the neck over an artery at an
    // angle to it), where the score need not fall (an artery pitched across the image shows no specular
    // intima), and the search across the artery runs again: where the lumen narrows below 85% of the hold's
    // first diameter, over a heartbeat (the pulse's swing does not), or where its depth in the image moves
    // by more than sequence.hold_moved_depth_mm (1 mm) within a second beyond what the contact force's change
    // explains (the breath's swing of the indentation, a slow drift and the estimate's own wobble do not).
    void theHoldSearchesAgainWhenThePlaneLeavesTheAxis_data() {
        QTest::addColumn<double>("offsetMm");  // the artery's axis from the plane after the move, 7 mm lumen
        QTest::addColumn<bool>("pulsing");     // the diameter swings 10% at 1 Hz
        QTest::addColumn<double>("depthMm");   // the lumen's depth in the image moves this far...
        QTest::addColumn<double>("overS");     // ...over this time (smoothly)
        QTest::addColumn<double>(
            "nPerMm");  // the contact force (2 N) falls this much per mm deeper; NaN: none
        QTest::addColumn<double>("movedMm");  // sequence.hold_moved_depth_mm
        QTest::addColumn<State>("expected");
        QTest::addColumn<QString>("why");
        const double moved = SequenceParams{}.holdMovedDepthMm;
        const double none = std::numeric_limits<double>::quiet_NaN();
        QTest::newRow("on the axis, pulsing")
            << 0.0 << true << 0.0 << 1.0 << none << moved << State::Holding << "";
        QTest::newRow("1 mm off (96%)")
            << 1.0 << false << 0.0 << 1.0 << none << moved << State::Holding << "";
        QTest::newRow("2.1 mm off (80%)")
            << 2.1 << false << 0.0 << 1.0 << none << moved << State::IntimaSearch << "narrowed";
        QTest::newRow("2.1 mm off, pulsing")
            << 2.1 << true << 0.0 << 1.0 << none << moved << State::IntimaSearch << "narrowed";
        QTest::newRow("1.5 mm shallower in 0.5 s")
            << 0.0 << true << -1.5 << 0.5 << none << moved << State::IntimaSearch << "moved";
        QTest::newRow("1.2 mm deeper in 0.5 s")
            << 0.0 << false << 1.2 << 0.5 << none << moved << State::IntimaSearch << "moved";
        QTest::newRow("0.6 mm deeper in 0.5 s")
            << 0.0 << true << 0.6 << 0.5 << none << moved << State::Holding << "";
        QTest::newRow("2 mm drifting over 5 s")
            << 0.0 << false << 2.0 << 5.0 << none << moved << State::Holding << "";
        QTest::newRow("2 mm in 0.5 s, the check off")
            << 0.0 << false << 2.0 << 0.5 << none << 0.0 << State::Holding << "";
        // The breath swings the indentation, which the contact force follows: the depth the force explains is
        // not the patient moving (hard0115's breath: 0.9 mm of depth with 0.6-0.8 N). At a steady force, the
        // same move is.
        QTest::newRow("1.5 mm deeper in 1 s, the force falling with it")
            << 0.0 << true << 1.5 << 1.0 << 0.8 << moved << State::Holding << "";
        QTest::newRow("1.5 mm shallower in 1 s, the force rising with it")
            << 0.0 << false << -1.5 << 1.0 << 1.5 << moved << State::Holding << "";
        QTest::newRow("1.5 mm deeper in 1 s at a steady force")
            << 0.0 << true << 1.5 << 1.0 << 0.0 << moved << State::IntimaSearch << "moved";
        // More force pressing the lumen away from the probe is not indentation: no slope is learnt from it.
        QTest::newRow("1.5 mm deeper in 1 s, the force rising")
            << 0.0 << false << 1.5 << 1.0 << -0.8 << moved << State::IntimaSearch << "moved";
    }
    void theHoldSearchesAgainWhenThePlaneLeavesTheAxis() {
        QFETCH(double, offsetMm);
        QFETCH(bool, pulsing);
        QFETCH(double, depthMm);
        QFETCH(double, overS);
        QFETCH(double, nPerMm);
        QFETCH(double, movedMm);
        QFETCH(State, expected);
        QFETCH(QString, why);
        constexpr double kPi = 3.14159265358979323846;
        constexpr double kForceN = 2.0;
        SequenceParams p;
        p.holdMovedDepthMm = movedMm;
        Script s(p);
        s.reachHolding();
        QCOMPARE(s.seq.state(), State::Holding);
        const double t0 = s.t;
        const auto frame = [&](double offset, double shiftFromS) {
            ImageFeedback f = s.arteryFrame(offset, 1.0);
            if (pulsing) {
                f.diameterMm *= 1.0 + 0.05 * std::sin(2.0 * kPi * (s.t - t0));
                f.followedDiameterMm = f.diameterMm;
            }
            const double k = std::clamp((s.t - shiftFromS) / overS, 0.0, 1.0);
            const double deeperMm = depthMm * k * k * (3.0 - 2.0 * k);
            f.depthMm += deeperMm;
            f.followedDepthMm = f.depthMm;
            s.forceN = std::isnan(nPerMm) ? std::nullopt : std::optional<double>(kForceN - nPerMm * deeperMm);
            return f;
        };
        s.runUntil(State::IntimaSearch, 2.0, [&] { return frame(0.0, 1e9); });
        QCOMPARE(s.seq.state(), State::Holding);
        const double from = s.t;
        s.runUntil(State::IntimaSearch, 4.0, [&] { return frame(offsetMm, from); });
        QCOMPARE(s.seq.state(), expected);
        if (expected == State::IntimaSearch) {
            QVERIFY2(std::string(s.seq.lastReason()).find(why.toStdString()) != std::string::npos,
                     s.seq.lastReason());
        }
    }

    // The hold's slope of the lumen's depth on the contact force: least squares, towards the probe only, and
    // nothing learnt from too few frames, a force that barely varies, or values that are not finite.
    void theDepthPerForceIsTheIndentations_data() {
        QTest::addColumn<double>("mmPerN");   // the depth's true slope on the force
        QTest::addColumn<double>("spreadN");  // the force swings this far either side of 2 N
        QTest::addColumn<int>("frames");
        QTest::addColumn<double>("expected");
        QTest::newRow("a breath's swing") << -1.2 << 0.4 << 40 << -1.2;
        QTest::newRow("soft past the softest") << -5.0 << 0.4 << 40 << -DepthPerForce::kMaxMmPerN;
        QTest::newRow("pressed away from the probe") << 1.0 << 0.4 << 40 << 0.0;
        QTest::newRow("a steady force") << -1.2 << 0.05 << 40 << 0.0;
        QTest::newRow("too few frames") << -1.2 << 0.4 << DepthPerForce::kMinFrames - 1 << 0.0;
    }
    void theDepthPerForceIsTheIndentations() {
        QFETCH(double, mmPerN);
        QFETCH(double, spreadN);
        QFETCH(int, frames);
        QFETCH(double, expected);
        constexpr double kPi = 3.14159265358979323846;
        DepthPerForce fit;
        for (int i = 0; i < frames; ++i) {
            const double forceN = 2.0 + spreadN * std::sin(2.0 * kPi * i / 20.0);
            const double noiseMm = i % 2 == 0 ? 0.05 : -0.05;
            fit.add(forceN, 30.0 + mmPerN * (forceN - 2.0) + noiseMm);
            fit.add(std::numeric_limits<double>::quiet_NaN(), 30.0);
            fit.add(forceN, std::numeric_limits<double>::infinity());
        }
        QVERIFY2(std::abs(fit.slopeMmPerN() - expected) < 0.05,
                 qPrintable(QString::number(fit.slopeMmPerN())));
        fit.reset();
        QCOMPARE(fit.slopeMmPerN(), 0.0);
    }

    // Held, the tissue slides along the array (the image's speckle against the frame before): a swallow moves
    // the neck along itself by 5-10 mm within a second, which carries an artery at an angle to the neck
    // across the image plane with the lumen's depth, width and score unchanged, and the search across the
    // artery runs again. A small slide, a slow drift, or the check turned off (sequence.hold_slid_mm = 0)
    // holds on.
    void theHoldSearchesAgainWhenTheTissueSlides_data() {
        QTest::addColumn<double>("slideMm");  // along the array, smoothly...
        QTest::addColumn<double>("overS");    // ...over this time
        QTest::addColumn<double>("slidMm");   // sequence.hold_slid_mm
        QTest::addColumn<State>("expected");
        const double slid = SequenceParams{}.holdSlidMm;
        QTest::newRow("a swallow: 6 mm in 0.5 s") << 6.0 << 0.5 << slid << State::IntimaSearch;
        QTest::newRow("6 mm back in 0.5 s") << -6.0 << 0.5 << slid << State::IntimaSearch;
        // A swallow whose slide the skin's drag hides in part (hard0117: 1.1 mm summed of 8.8 mm).
        QTest::newRow("1.5 mm in 0.5 s") << 1.5 << 0.5 << slid << State::IntimaSearch;
        QTest::newRow("0.6 mm in 0.5 s") << 0.6 << 0.5 << slid << State::Holding;
        QTest::newRow("6 mm drifting over 15 s") << 6.0 << 15.0 << slid << State::Holding;
        QTest::newRow("6 mm in 0.5 s, the check off") << 6.0 << 0.5 << 0.0 << State::Holding;
    }
    void theHoldSearchesAgainWhenTheTissueSlides() {
        QFETCH(double, slideMm);
        QFETCH(double, overS);
        QFETCH(double, slidMm);
        QFETCH(State, expected);
        SequenceParams p;
        p.holdSlidMm = slidMm;
        Script s(p);
        s.reachHolding();
        QCOMPARE(s.seq.state(), State::Holding);
        double fromS = 1e9;
        double eased = 0.0;  // the share of the slide done by the frame before
        const auto frame = [&] {
            ImageFeedback f = s.arteryFrame(0.0, 1.0);
            const double k = std::clamp((s.t - fromS) / overS, 0.0, 1.0);
            const double now = k * k * (3.0 - 2.0 * k);
            f.tissueAlongMm = slideMm * (now - eased);
            eased = now;
            return f;
        };
        s.runUntil(State::IntimaSearch, 2.0, frame);
        QCOMPARE(s.seq.state(), State::Holding);
        fromS = s.t;
        s.runUntil(State::IntimaSearch, overS + 2.0, frame);
        QCOMPARE(s.seq.state(), expected);
        if (expected == State::IntimaSearch) {
            QVERIFY2(
                std::string(s.seq.lastReason()).find("the tissue slid along the array") != std::string::npos,
                s.seq.lastReason());
        }
    }

    // A hold on a distinct double line (the specular intima-media pair, which shows only on the axis): the
    // line fading to under a third of its score at the hold's start says the plane has left the axis, where
    // the score and the chord need not show it (a swallow or a shift moves the plane a millimetre off), and
    // the intima search runs again. A hold placed otherwise does not watch the line.
    void aHoldOnTheDoubleLineSearchesAgainWhenItFades_data() {
        QTest::addColumn<double>("lineScore");  // the double line's score on the axis, as the search saw it
        QTest::addColumn<double>("lineAfter");  // the share of it the hold sees after two seconds
        QTest::addColumn<State>("expected");
        QTest::newRow("the line stays") << 300.0 << 1.0 << State::Holding;
        QTest::newRow("the line at half") << 300.0 << 0.5 << State::Holding;
        QTest::newRow("the line at a fifth") << 300.0 << 0.2 << State::IntimaSearch;
        QTest::newRow("held on the widest, no line") << 0.0 << 0.0 << State::Holding;
    }
    void aHoldOnTheDoubleLineSearchesAgainWhenItFades() {
        QFETCH(double, lineScore);
        QFETCH(double, lineAfter);
        QFETCH(State, expected);
        Script s;
        s.reachIntimaSearch();
        QCOMPARE(s.seq.state(), State::IntimaSearch);
        const Eigen::Isometry3d entry = s.setpoint;
        double share = 1.0;
        const auto frameHere = [&] {
            const double u = s.acrossFromMm(entry) - 0.4;  // the axis 0.4 mm across from the search's start
            const double peak = std::exp(-0.5 * (u / 0.25) * (u / 0.25));
            ImageFeedback f = s.arteryFrame(u, peak);
            f.doubleLineScore = static_cast<int>(share * lineScore * peak);
            return f;
        };
        s.runUntil(State::Holding, 120.0, frameHere);
        QCOMPARE(s.seq.state(), State::Holding);
        QCOMPARE(std::string(s.seq.lastReason()).find("distinct double line") != std::string::npos,
                 lineScore > 0.0);
        s.runUntil(State::IntimaSearch, 2.0, frameHere);
        QCOMPARE(s.seq.state(), State::Holding);
        share = lineAfter;
        s.runUntil(State::IntimaSearch, 3.0, frameHere);
        QCOMPARE(s.seq.state(), expected);
        if (expected == State::IntimaSearch) {
            QVERIFY2(std::string(s.seq.lastReason()).find("the double line faded") != std::string::npos,
                     s.seq.lastReason());
        }
    }

    // A state that runs out of time retracts, but for the intima search: the vessel under the probe showed no
    // intima to stop on, and the CCA search goes on (within the time budget). The hold has no timeout. On
    // these frames the intima search takes some 25 s, the states before it 12 s or less each.
    void aTimedOutIntimaSearchSearchesOn_data() {
        QTest::addColumn<double>("timeoutS");
        QTest::addColumn<State>("running");
        QTest::addColumn<State>("expected");
        QTest::newRow("intima search, 20 s") << 20.0 << State::IntimaSearch << State::CcaSearch;
        QTest::newRow("holding, 40 s") << 40.0 << State::Holding << State::Holding;
    }
    void aTimedOutIntimaSearchSearchesOn() {
        QFETCH(double, timeoutS);
        QFETCH(State, running);
        QFETCH(State, expected);
        SequenceParams p;
        p.stateTimeoutS = timeoutS;
        Script s(p);
        s.reachCcaSearch();
        s.runUntil(running, 120.0, [&] { return s.vesselFrame(); });
        QCOMPARE(s.seq.state(), running);
        const double from = s.t;
        s.runUntil(expected == running ? State::Retracting : expected, timeoutS + 1.0,
                   [&] { return s.vesselFrame(); });
        QCOMPARE(s.seq.state(), expected);
        if (expected == State::CcaSearch) {
            QVERIFY2(std::abs(s.t - from - timeoutS) < 0.1, qPrintable(QString::number(s.t - from)));
            QVERIFY2(std::string(s.seq.lastReason()).find("intima search timed out") != std::string::npos,
                     s.seq.lastReason());
        }
    }

    // Pressed harder than a light touch at the found vessel (the skin found late, by force, under a dim
    // image), the IJV test first lifts the probe along the beam until the force is light: a vein already
    // squashed would not collapse further before the press reaches its force limit. A light touch, or a robot
    // that measures no force, measures where the search stopped.
    void theIjvTestMeasuresTheVesselAtALightTouch_data() {
        // A spring of 1 N/mm under the face, set to the row's force where the search stops at the vessel.
        QTest::addColumn<double>("forceAtTestN");  // < 0: no force measured
        QTest::addColumn<double>("liftMm");
        const double light = SequenceParams{}.ijvLightForceN;
        QTest::newRow("pressed hard") << light + 1.0 << 1.0;
        QTest::newRow("a light touch") << 0.5 * light << 0.0;
        QTest::newRow("no force measured") << -1.0 << 0.0;
    }
    void theIjvTestMeasuresTheVesselAtALightTouch() {
        QFETCH(double, forceAtTestN);
        QFETCH(double, liftMm);
        Script s;
        s.reachCcaSearch();
        s.runUntil(State::IjvTest, 120.0, [&] { return s.vesselFrame(); });
        QCOMPARE(s.seq.state(), State::IjvTest);
        const double entryZ = s.setpoint.translation().z();  // the beam is base -z: up is +z
        if (forceAtTestN >= 0.0) {  // the spring, from where the search stopped at the vessel
            s.skinZ = entryZ + forceAtTestN / s.stiffnessNPerMm;
        }
        double highestZ = entryZ;
        Eigen::Vector3d lowest = s.setpoint.translation();
        std::optional<motion::SkinContact> skin;
        for (int k = 0; k < 20 * 200 && s.seq.state() == State::IjvTest; ++k) {
            const auto out =
                s.cycle(k % 10 == 0 ? std::optional<ImageFeedback>(s.vesselFrame()) : std::nullopt);
            if (out.skinContact) {
                skin = out.skinContact;  // the recorded skin the press counts from
            }
            highestZ = std::max(highestZ, s.setpoint.translation().z());
            if (s.setpoint.translation().z() < lowest.z()) {
                lowest = s.setpoint.translation();
            }
        }
        QCOMPARE(s.seq.state(), State::IntimaSearch);  // the same diameter under the press: the artery
        QVERIFY2(std::abs(highestZ - entryZ - liftMm) < 0.1, qPrintable(QString::number(highestZ - entryZ)));
        // The press goes to its depth below the recorded skin all the same (the lifted pose is below it).
        QVERIFY(skin);
        QVERIFY2(std::abs(skin->depthMm(lowest) - SequenceParams{}.ijvPressMm) < 0.1,
                 qPrintable(QString::number(skin->depthMm(lowest))));
    }

    // The search's last frames can miss the vessel it crossed (frames without it as the probe arrives back
    // at its widest): the IJV test follows the vessel at the depth the crossing saw it all the same, and the
    // analysis' followed lumen from there on, through the press and into the intima search.
    void theIjvTestFollowsTheVesselCrossed() {
        Script s;
        // The vessel shows only on the way out: back at its widest the frames miss it.
        s.searchAlong([&](double sinceS) {
            return sinceS > 3.0 && sinceS < 4.5 ? s.vesselFrame(15.0, false) : s.image(true);
        });
        QCOMPARE(s.seq.state(), State::IjvTest);
        QVERIFY(s.seq.followDepthMm());
        QVERIFY2(std::abs(*s.seq.followDepthMm() - 15.0) < 0.01,
                 qPrintable(QString::number(*s.seq.followDepthMm())));
        s.runUntil(State::IntimaSearch, 20.0, [&] { return s.vesselFrame(12.0); });  // it rose in the image
        QCOMPARE(s.seq.state(), State::IntimaSearch);
        QVERIFY(s.seq.followDepthMm());
        QVERIFY2(std::abs(*s.seq.followDepthMm() - 12.0) < 0.5,
                 qPrintable(QString::number(*s.seq.followDepthMm())));
    }

    // Far from aligned (the chord's curvature across the vessel says 8 degrees), the intima search turns
    // first: a y pass would find no widest, the lumen showing at every offset along part of the image.
    // Aligned, it scans across first, as the paper does.
    void aMisalignedArteryIsTurnedToFirst_data() {
        QTest::addColumn<double>("curvature");  // of the chord along the image, on every frame of the vessel
        QTest::addColumn<bool>("turnsFirst");
        const double s8 = std::sin(8.0 * kDegree);
        QTest::newRow("aligned") << 0.0 << false;
        QTest::newRow("8 degrees off") << -4.0 * 0.75 * s8 * s8 << true;
    }
    void aMisalignedArteryIsTurnedToFirst() {
        QFETCH(double, curvature);
        QFETCH(bool, turnsFirst);
        Script s;
        s.reachCcaSearch();
        const auto frameHere = [&] {
            ImageFeedback f = s.vesselFrame();
            f.chordCurvature = curvature;
            return f;
        };
        s.runUntil(State::IntimaSearch, 120.0, frameHere);
        QCOMPARE(s.seq.state(), State::IntimaSearch);
        const Eigen::Isometry3d entry = s.setpoint;
        bool turned = false;
        bool moved = false;
        for (int k = 0; k < static_cast<int>(10.0 / kCycleS) && !turned && !moved; ++k) {
            (void)s.cycle(k % 10 == 0 ? std::optional<ImageFeedback>(frameHere()) : std::nullopt);
            turned = std::abs(turnAboutBeam(entry, s.setpoint)) > 1.0 * kDegree;
            moved = std::abs(s.acrossFromMm(entry)) > 0.5;
        }
        QCOMPARE(turned, turnsFirst);
        QCOMPARE(moved, !turnsFirst);
    }

    // The artery shows towards one end of the scan only, and on every other frame there (a turn that went
    // the wrong way, a contour that breaks up): too little of one run of it to place its peak. The scan runs
    // again about where it showed, not over the same range.
    void anArteryNotPlacedIsScannedAgainWhereItShowed() {
        Script s;
        s.reachIntimaSearch();
        QCOMPARE(s.seq.state(), State::IntimaSearch);
        const Eigen::Isometry3d entry = s.setpoint;
        const double rangeMm = SequenceParams{}.intimaRangeMm;
        int frames = 0;
        double furthestMm = 0.0;
        for (int k = 0; k < static_cast<int>(20.0 / kCycleS) && s.seq.state() == State::IntimaSearch; ++k) {
            std::optional<ImageFeedback> f;
            if (k % 10 == 0) {
                const bool there = s.acrossFromMm(entry) > 0.5 * rangeMm && frames++ % 2 == 0;
                f = there ? s.vesselFrame() : s.image(true);
            }
            (void)s.cycle(f);
            furthestMm = std::max(furthestMm, s.acrossFromMm(entry));
        }
        QVERIFY2(furthestMm > 1.5 * rangeMm, qPrintable(QString::number(furthestMm)));
    }

    // The artery leaves the image in the intima search (a head turn carries it off) and a vein above it
    // shows instead: after the scan, the search along the path takes over, rather than the scan's retries
    // on the vein or on nothing.
    void anArteryThatLeftTheImageIsSearchedAlongThePath() {
        Script s;
        s.reachIntimaSearch();
        QCOMPARE(s.seq.state(), State::IntimaSearch);
        const double fromS = s.t;
        s.runUntil(State::CcaSearch, 30.0, [&] { return s.vesselFrame(7.0, false); });
        QCOMPARE(s.seq.state(), State::CcaSearch);
        QVERIFY2(std::string(s.seq.lastReason()).find("the artery left the image") != std::string::npos,
                 s.seq.lastReason());
        QVERIFY2(s.t - fromS < 8.0, qPrintable(QString::number(s.t - fromS)));
    }

    // An IJV over the CCA: once the vein is rejected, the search crossing the artery under it sees the vein
    // on every other frame, and may begin on a few frames of a spurious wide band. The crossing places the
    // artery all the same, and the IJV test follows the artery, not the vein the newest frame shows.
    void theSearchPlacesTheArteryUnderARejectedVein_data() {
        QTest::addColumn<int>("spuriousFrames");  // of a 13 mm band 27 mm deep, where the crossing begins
        QTest::newRow("the vein on every other frame") << 0;
        QTest::newRow("and a spurious band first") << 3;
    }
    void theSearchPlacesTheArteryUnderARejectedVein() {
        QFETCH(int, spuriousFrames);
        constexpr double kVeinMm = 10.0;
        constexpr double kArteryMm = 22.0;
        Script s;
        s.reachCcaSearch();
        QCOMPARE(s.pressVesselAt(kVeinMm, true), State::CcaSearch);
        const double searchS = s.t;
        int shown = 0;
        s.runUntil(State::IjvTest, 30.0, [&] {
            const double sinceS = s.t - searchS;
            if (sinceS < 1.0 || sinceS > 4.0) {
                return s.image(true);
            }
            if (shown++ < spuriousFrames) {
                ImageFeedback band = s.vesselFrame(27.0, false);
                band.diameterMm = 13.0;
                return band;
            }
            return s.vesselFrame(shown % 2 == 0 ? kVeinMm : kArteryMm, false);
        });
        QCOMPARE(s.seq.state(), State::IjvTest);
        QVERIFY(s.seq.followDepthMm());
        QVERIFY2(std::abs(*s.seq.followDepthMm() - kArteryMm) < 0.5,
                 qPrintable(QString::number(*s.seq.followDepthMm())));
    }

    // The IJV test's threshold, 20% (ours; the paper gives none): a vein already squashed by the scan's
    // indentation, or pressed only to the force cap, narrows by a fifth to a quarter, where the artery under
    // the press changes by its pulse and a little more.
    void theIjvTestTellsASquashedVeinFromTheArtery_data() {
        QTest::addColumn<double>("pressedMm");  // of the 7 mm vessel, under the press
        QTest::addColumn<bool>("vein");
        QTest::newRow("a vein narrowing by 22%") << 5.46 << true;
        QTest::newRow("a vein collapsing") << 2.0 << true;
        QTest::newRow("an artery narrowing by 12%") << 6.16 << false;
        QTest::newRow("an artery widening by 10%") << 7.7 << false;
    }
    void theIjvTestTellsASquashedVeinFromTheArtery() {
        QFETCH(double, pressedMm);
        QFETCH(bool, vein);
        Script s;
        s.reachCcaSearch();
        QCOMPARE(s.pressVesselTo(15.0, pressedMm), vein ? State::CcaSearch : State::IntimaSearch);
    }

    // Off the skin on the recorded path (the neck moved away from it), the CCA search lowers the path along
    // the beam until the measured force says the skin pushes back, by 4 mm at most; pressing on the skin it
    // keeps the path, and without a force measured too, even where the image shows no tissue (the deep
    // search's image shows too little of it for the check). Against the same search with tissue in view and
    // no force measured: a search lowered without a force would show in the rows that measure one.
    void theCcaSearchLowersThePathOffTheSkin_data() {
        QTest::addColumn<double>(
            "skinBelowMm");                // the skin below the search's setpoint; NaN: no force measured
        QTest::addColumn<bool>("tissue");  // the frames show tissue
        QTest::addColumn<double>("minDropMm");  // how far the search then runs below the path
        QTest::addColumn<double>("maxDropMm");
        QTest::newRow("no force measured, no tissue in view") << std::nan("") << false << 0.0 << 0.05;
        QTest::newRow("pressing lightly on the skin") << -0.5 << true << 0.0 << 0.05;
        // Onto the skin, and less than a millimetre past it (the setpoint lags the lowered path).
        QTest::newRow("the skin 2 mm below") << 2.0 << true << 2.0 << 3.0;
        QTest::newRow("no skin within reach") << 50.0 << true << 3.95 << 4.05;
    }
    void theCcaSearchLowersThePathOffTheSkin() {
        QFETCH(double, skinBelowMm);
        QFETCH(bool, tissue);
        QFETCH(double, minDropMm);
        QFETCH(double, maxDropMm);
        const auto searched = [](double skinBelow, bool tissueInView) {
            Script s;
            s.reachCcaSearch();
            s.run(4.0, true);  // onto the path, scanning
            if (!std::isnan(skinBelow)) {
                s.skinZ = s.setpoint.translation().z() - skinBelow;
            }
            s.run(3.0, tissueInView);
            return s;
        };
        const Script reference = searched(std::nan(""), true);
        const Script s = searched(skinBelowMm, tissue);
        QCOMPARE(s.seq.state(), State::CcaSearch);
        const Eigen::Vector3d moved = s.setpoint.translation() - reference.setpoint.translation();
        const Eigen::Vector3d beam = s.setpoint.linear().col(2);  // probe +z, into the neck
        const double drop = moved.dot(beam);
        QVERIFY2(drop >= minDropMm && drop <= maxDropMm && (moved - drop * beam).norm() < 0.15,
                 qPrintable(QString("moved %1 %2 %3 mm").arg(moved.x()).arg(moved.y()).arg(moved.z())));
    }

    // The vessel the crossing found, at its depth but failing the analysis' checks on most frames of the
    // test (a dim image's walls): its band is compared before and under the press. A band that collapses
    // rejects the vein; one that keeps its width does not confirm the artery, nor does a band out of view,
    // and the search goes on.
    void theIjvTestMeasuresTheBandOfAVesselFailingTheChecks_data() {
        QTest::addColumn<double>("pressedMm");
        QTest::addColumn<bool>("band");
        QTest::addColumn<int>("rejections");
        QTest::addColumn<QString>("reason");
        QTest::newRow("a vein collapsing") << 2.0 << true << 1 << "IJV: diameter 7.0 -> 2.0 mm";
        QTest::newRow("a band keeping its width") << 7.0 << true << 0 << "band kept its width";
        QTest::newRow("no band: out of view") << 7.0 << false << 0 << "did not stay in view";
    }
    void theIjvTestMeasuresTheBandOfAVesselFailingTheChecks() {
        QFETCH(double, pressedMm);
        QFETCH(bool, band);
        QFETCH(int, rejections);
        QFETCH(QString, reason);
        Script s;
        s.reachCcaSearch();
        QCOMPARE(s.pressVesselTo(15.0, pressedMm, false, band), State::CcaSearch);
        QCOMPARE(s.seq.ijvRejections(), rejections);
        QVERIFY2(QString::fromUtf8(s.seq.lastReason()).contains(reason), s.seq.lastReason());
    }

    // The cap on IJV attempts (the paper's robot got trapped pressing veins) counts per search: veins
    // rejected before a hold do not count against the search that follows a lost hold. Three in one search
    // end that angle's search: the next angle crosses the neck elsewhere (the search angles cap the whole).
    void theIjvCapCountsPerSearch_data() {
        QTest::addColumn<int>("veinsBefore");  // rejected before the artery is found and held
        QTest::addColumn<int>("veinsAfter");   // rejected after the hold is lost (-1: not held)
        QTest::addColumn<State>("expected");
        const int cap = SequenceParams{}.maxIjvAttempts;
        QTest::newRow("the cap in one search") << cap << -1 << State::CcaSearch;
        QTest::newRow("under the cap before and after a lost hold") << cap - 1 << cap - 1 << State::Holding;
    }
    void theIjvCapCountsPerSearch() {
        QFETCH(int, veinsBefore);
        QFETCH(int, veinsAfter);
        QFETCH(State, expected);
        Script s;
        s.reachCcaSearch();
        QCOMPARE(s.seq.state(), State::CcaSearch);
        double depthMm = 6.0;  // each vein at its own depth: a rejected one stays excluded where it was
        for (int i = 0; i < veinsBefore; ++i) {
            QCOMPARE(s.pressVesselAt(depthMm += 7.0, true), State::CcaSearch);
            const bool capped = i + 1 == SequenceParams{}.maxIjvAttempts;
            const std::string why = s.seq.lastReason();
            // The search goes on: at the next angle, or this one again with the deeper image first.
            QVERIFY2(!capped || why.find("compressible vessels (IJV) and no CCA; scanning the path") !=
                                    std::string::npos,
                     why.c_str());
        }
        if (veinsAfter >= 0) {
            const double ccaMm = 40.0;
            QCOMPARE(s.pressVesselAt(ccaMm, false), State::IntimaSearch);
            s.runUntil(State::Holding, 60.0, [&] { return s.vesselFrame(ccaMm); });
            QCOMPARE(s.seq.state(), State::Holding);
            s.runUntil(State::CcaSearch, 3.0, [&] { return s.image(true); });  // the artery is lost
            QCOMPARE(s.seq.state(), State::CcaSearch);
            for (int i = 0; i < veinsAfter; ++i) {
                QCOMPARE(s.pressVesselAt(depthMm += 7.0, true), State::CcaSearch);
            }
            QCOMPARE(s.pressVesselAt(ccaMm, false), State::IntimaSearch);
            s.runUntil(State::Holding, 60.0, [&] { return s.vesselFrame(ccaMm); });
        }
        QCOMPARE(s.seq.state(), expected);
        QCOMPARE(s.seq.ijvRejections(), veinsBefore + std::max(0, veinsAfter));
    }

    // The last pass across the artery stops on the lumen's widest, where a clear score peak near it or none
    // at all (a peak further off is another vessel's wall, or speckle). A distinct double line (the
    // intima-media pair, specular on the axis alone) places the axis anywhere across the artery: the widest
    // can lie further from it than the window (hard0023: 1.8 mm).
    void theLastPassStopsOnTheWidestOrADistinctLine_data() {
        QTest::addColumn<double>("scorePeakMm");  // from the lumen's widest, along the scan
        QTest::addColumn<double>("lineScore");    // the double line's score at the score's peak
        QTest::addColumn<double>("stopMm");       // where the hold should be, from the widest
        QTest::newRow("the intima at the widest") << 0.0 << 0.0 << 0.0;
        // A clear score peak 1 mm beside the widest says the intima shows, but the stop stays on the widest:
        // short of a distinct double line, that peak stood further from the axis (on the hard 120, above).
        QTest::newRow("a clear score peak 1 mm beside it") << 1.0 << 0.0 << 0.0;
        QTest::newRow("a bright echo 2.5 mm beside it") << 2.5 << 0.0 << 0.0;
        QTest::newRow("a distinct double line 2 mm beside it") << 2.0 << 300.0 << 2.0;
        // Too faint against the score (under a quarter of it) to stand for the intima.
        QTest::newRow("a faint double line 2.5 mm beside it") << 2.5 << 60.0 << 0.0;
    }
    void theLastPassStopsOnTheWidestOrADistinctLine() {
        QFETCH(double, scorePeakMm);
        QFETCH(double, lineScore);
        QFETCH(double, stopMm);
        Script s;
        s.reachIntimaSearch();
        QCOMPARE(s.seq.state(), State::IntimaSearch);
        // The artery's axis lies 0.4 mm across from where the search began.
        const Eigen::Isometry3d entry = s.setpoint;
        const auto offsetMm = [&] { return s.acrossFromMm(entry) - 0.4; };
        const auto frameHere = [&] {
            const double u = offsetMm();
            const double fromPeak = (u - scorePeakMm) / 0.25;
            const double peak = std::exp(-0.5 * fromPeak * fromPeak);
            ImageFeedback f = s.arteryFrame(u, peak);
            f.doubleLineScore = static_cast<int>(lineScore * peak);
            return f;
        };
        s.runUntil(State::Holding, 120.0, frameHere);
        QCOMPARE(s.seq.state(), State::Holding);
        // Within the arrival's 0.05 mm: the scores' median over three frames, placed at the newest frame's
        // place, stopped a frame (0.09 mm at the scan's speed) past the peak.
        QVERIFY2(std::abs(offsetMm() - stopMm) < 0.05, qPrintable(QString::number(offsetMm())));
    }

    // The skin sticks to the probe until its shear reaches the friction limit (the seed paper's positional
    // hysteresis): where the probe turns back, the image follows it by only part of its travel. Here the
    // image sees the probe displaced over the artery by the probe's travel less half the skin's shear, which
    // stays within `shearMm` either way (the virtual patient's play); the intima shows nowhere, so the last
    // pass stops on the lumen's widest. Where each last pass began at its range's edge, the turn back
    // stretched the chord's profile on the near side and the stop fell short of the axis (0.46 mm here with
    // 1.3 mm of shear); the run-up before the range keeps it on the axis.
    void theLastPassStopsOnTheAxisUnderTheSkinsDrag_data() {
        QTest::addColumn<double>("shearMm");
        QTest::addColumn<double>("runUpMm");
        QTest::addColumn<bool>("onTheAxis");  // within 0.1 mm; otherwise more than 0.3 mm off
        QTest::newRow("no drag") << 0.0 << 2.0 << true;
        QTest::newRow("the virtual patient's drag") << 1.3 << 2.0 << true;
        QTest::newRow("no drag, no run-up") << 0.0 << 0.0 << true;
        // The drag modelled here is what the run-up is for: without it the stop falls short.
        QTest::newRow("the drag without the run-up") << 1.3 << 0.0 << false;
    }
    void theLastPassStopsOnTheAxisUnderTheSkinsDrag() {
        QFETCH(double, shearMm);
        QFETCH(double, runUpMm);
        QFETCH(bool, onTheAxis);
        SequenceParams p;
        p.intimaRunUpMm = runUpMm;
        Script s(p);
        s.reachIntimaSearch();
        QCOMPARE(s.seq.state(), State::IntimaSearch);
        // The artery's axis lies 0.4 mm across from where the search began.
        const Eigen::Isometry3d entry = s.setpoint;
        double lastAcrossMm = s.acrossFromMm(entry);
        double shear = 0.0;
        const auto imagedOffsetMm = [&] {
            const double across = s.acrossFromMm(entry);
            shear = std::clamp(shear + across - lastAcrossMm, -shearMm, shearMm);
            lastAcrossMm = across;
            return across - 0.5 * shear - 0.4;
        };
        s.runUntil(State::Holding, 120.0, [&] { return s.arteryFrame(imagedOffsetMm(), 0.0); });
        QCOMPARE(s.seq.state(), State::Holding);
        const double heldMm = imagedOffsetMm();
        QVERIFY2(onTheAxis ? std::abs(heldMm) < 0.1 : std::abs(heldMm) > 0.3,
                 qPrintable(QString::number(heldMm)));
    }

    // A deep artery's walls fail the analysis' checks on some frames, and another lumen shows instead on
    // others (a deeper band the analysis takes where the artery's fails): those frames are left out of the
    // scans' profiles, which cut into runs too short to place the axis otherwise and scanned again and
    // again, to the same end (hard0043, hard0107). Every `period`-th frame here is one of them.
    void theSearchPlacesTheAxisThroughFramesOfOtherLumens_data() {
        QTest::addColumn<int>("period");
        QTest::addColumn<bool>("otherLumen");  // the frame shows another lumen; otherwise none
        QTest::newRow("the artery on every frame") << 0 << false;
        QTest::newRow("a frame in two without a vessel") << 2 << false;
        QTest::newRow("a frame in three showing a deeper lumen") << 3 << true;
        QTest::newRow("a frame in two showing a deeper lumen") << 2 << true;
    }
    void theSearchPlacesTheAxisThroughFramesOfOtherLumens() {
        QFETCH(int, period);
        QFETCH(bool, otherLumen);
        Script s;
        s.reachIntimaSearch();
        QCOMPARE(s.seq.state(), State::IntimaSearch);
        const double searchS = s.t;
        // The artery's axis lies 0.4 mm across from where the search began; the intima shows on it.
        const Eigen::Isometry3d entry = s.setpoint;
        const auto offsetMm = [&] { return s.acrossFromMm(entry) - 0.4; };
        int frames = 0;
        const auto frameHere = [&] {
            const double across = offsetMm() / 0.25;
            ImageFeedback f = s.arteryFrame(offsetMm(), std::exp(-0.5 * across * across));
            if (period > 0 && ++frames % period == 0) {
                f.followedIsVessel = false;  // the artery's band still at the followed depth
                f.vessel = otherLumen;
                f.clear = otherLumen;
                f.diameterMm = otherLumen ? 9.0 : 0.0;
                f.depthMm = otherLumen ? 22.0 : 0.0;
                f.intimaScore = otherLumen ? 700 : 0;
            }
            return f;
        };
        s.runUntil(State::Holding, 90.0, frameHere);
        QCOMPARE(s.seq.state(), State::Holding);
        QVERIFY2(std::abs(offsetMm()) < 0.15, qPrintable(QString::number(offsetMm())));
        // Three passes and their returns take some 25 s: not one of them run again.
        QVERIFY2(s.t - searchS < 30.0, qPrintable(QString::number(s.t - searchS)));
    }

    // Where the last pass across the artery shows no clear intima, the array is not aligned with it (the z
    // pass misled by breathing, or the neck turned since): the z pass runs again, then the last pass, and the
    // hold is aligned and on the axis. Here the artery turns 3 degrees as the last pass begins.
    void aLastPassWithoutTheIntimaAlignsAgain() {
        Script s;
        s.reachIntimaSearch();
        QCOMPARE(s.seq.state(), State::IntimaSearch);
        const Eigen::Isometry3d entry = s.setpoint;
        const auto yawDeg = [&] { return turnAboutBeam(entry, s.setpoint) / kDegree; };
        // The artery's axis lies 0.4 mm across from where the search began.
        const auto offsetMm = [&] { return s.acrossFromMm(entry) - 0.4; };
        double arteryYawDeg = 0.0;
        bool rotated = false;
        double lastYawDeg = 0.0;
        double offsetAtLastTurnMm = offsetMm();
        const auto frameHere = [&] {
            const double yaw = yawDeg();
            const double u = offsetMm();
            if (std::abs(yaw - lastYawDeg) > 0.01) {
                lastYawDeg = yaw;
                offsetAtLastTurnMm = u;
                rotated = rotated || std::abs(yaw) > 1.0;
            } else if (rotated && arteryYawDeg == 0.0 && std::abs(u - offsetAtLastTurnMm) > 0.5) {
                arteryYawDeg = 3.0;  // the z pass is done and the last pass under way: the neck turns
            }
            // The specular intima shows only on the axis and aligned with it.
            const double across = u / 0.25;
            const double turn = (yaw - arteryYawDeg) / 0.5;
            return s.arteryFrame(u, std::exp(-0.5 * (across * across + turn * turn)));
        };
        s.runUntil(State::Holding, 120.0, frameHere);
        QCOMPARE(s.seq.state(), State::Holding);
        QCOMPARE(arteryYawDeg, 3.0);
        QVERIFY2(std::abs(yawDeg() - arteryYawDeg) < 0.5, qPrintable(QString::number(yawDeg())));
        QVERIFY2(std::abs(offsetMm()) < 0.2, qPrintable(QString::number(offsetMm())));
    }

    // A lumen wider than any CCA (the IJV, or the IJV and the artery in one band) is passed over without the
    // IJV test; the search goes on to the next vessel. Narrower ones are tested.
    void aLumenWiderThanACcaIsPassedOver_data() {
        QTest::addColumn<double>("firstMm");  // the first vessel's diameter, 15 mm deep
        QTest::addColumn<double>("testedDepthMm");
        const double widest = SequenceParams{}.maxCcaDiameterMm;
        QTest::newRow("wider than a CCA") << widest + 1.0 << 25.0;
        QTest::newRow("as wide as a wide CCA") << widest - 1.0 << 15.0;
    }
    void aLumenWiderThanACcaIsPassedOver() {
        QFETCH(double, firstMm);
        QFETCH(double, testedDepthMm);
        Script s;
        // Along the path: tissue, the first vessel for 2 s, tissue, then a 7 mm vessel 25 mm deep.
        s.searchAlong([&](double sinceS) {
            if (sinceS > 1.0 && sinceS < 3.0) {
                ImageFeedback f = s.vesselFrame(15.0, false);
                f.diameterMm = firstMm;
                return f;
            }
            return sinceS > 4.0 && sinceS < 6.0 ? s.vesselFrame(25.0, false) : s.image(true);
        });
        QCOMPARE(s.seq.state(), State::IjvTest);
        QVERIFY(s.seq.followDepthMm());
        QCOMPARE(*s.seq.followDepthMm(), testedDepthMm);
    }

    // The limiter can hold the setpoint short of a commanded peak (the command outside the orientation cone
    // or the workspace): the approach stops where it holds, instead of waiting there until the state's
    // timeout. Here the setpoint turns only 70% of the way past 0.5 degrees, and the artery lies at 2
    // degrees.
    void theApproachStopsWhereTheLimiterHoldsTheProbe() {
        Script s;
        s.reachIntimaSearch();
        QCOMPARE(s.seq.state(), State::IntimaSearch);
        const Eigen::Isometry3d entry = s.setpoint;
        const auto yawOf = [&](const Eigen::Isometry3d& pose) { return turnAboutBeam(entry, pose); };
        s.limiter = [&](const Eigen::Isometry3d& target) {
            const double yaw = yawOf(target);
            const double free = 0.5 * kDegree;
            const double held =
                std::abs(yaw) <= free ? yaw : std::copysign(free + 0.7 * (std::abs(yaw) - free), yaw);
            Eigen::Isometry3d p = target;
            p.linear() =
                target.linear() * Eigen::AngleAxisd(held - yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
            return p;
        };
        const double arteryYawDeg = 2.0;
        const auto frameHere = [&] {
            const double u = s.acrossFromMm(entry);
            const double across = u / 0.25;
            const double turn = (yawOf(s.setpoint) / kDegree - arteryYawDeg) / 0.5;
            return s.arteryFrame(u, std::exp(-0.5 * (across * across + turn * turn)));
        };
        const double fromS = s.t;
        s.runUntil(State::Holding, 60.0, frameHere);
        QCOMPARE(s.seq.state(), State::Holding);
        // 20 s (17 s before the last pass's run-up); waiting at the peak instead ends at the state's timeout.
        QVERIFY2(s.t - fromS < 0.75 * SequenceParams{}.stateTimeoutS,
                 qPrintable(QString::number(s.t - fromS)));
        QVERIFY2(std::abs(yawOf(s.setpoint) / kDegree - arteryYawDeg) < 0.5,
                 qPrintable(QString::number(yawOf(s.setpoint) / kDegree)));
    }

    void aStopWhereTheVesselDoesNotShowIsScannedAgain() {
        // The artery shows while the probe moves across it, and not where it stops (a breath or the skin's
        // drag takes it out of the plane there): the last pass scans again, and the search goes on, rather
        // than waiting at the stop for a frame of the vessel until the state's timeout. A frame is taken over
        // a cycle: it shows the vessel where the probe moved during it (the frame taken as the probe arrives
        // at the stop does not).
        SequenceParams p;
        p.maxIntimaAttempts = 1;
        p.stateTimeoutS = 60.0;
        Script s(p);
        s.reachIntimaSearch();
        QCOMPARE(s.seq.state(), State::IntimaSearch);
        const Eigen::Isometry3d entry = s.setpoint;
        std::optional<std::pair<double, Eigen::Matrix4d>>
            taking;  // where a frame began: across, and the pose
        const double fromS = s.t;
        for (int k = 0;
             k < static_cast<int>(p.stateTimeoutS / kCycleS) && s.seq.state() == State::IntimaSearch; ++k) {
            std::optional<ImageFeedback> f;
            if (taking) {
                const double u = taking->first;
                f = s.setpoint.matrix().isApprox(taking->second, 1e-12)
                        ? s.image(true)
                        : s.arteryFrame(u, std::exp(-0.5 * (u / 0.25) * (u / 0.25)));
                taking.reset();
            }
            if (k % 10 == 0) {
                taking = {s.acrossFromMm(entry), s.setpoint.matrix()};
            }
            (void)s.cycle(f);
        }
        QCOMPARE(s.seq.state(), State::CcaSearch);
        QVERIFY2(s.t - fromS < 0.75 * p.stateTimeoutS, qPrintable(QString::number(s.t - fromS)));
        QVERIFY2(std::string(s.seq.lastReason()).find("timed out") == std::string::npos, s.seq.lastReason());
    }

    void startIsRefusedWhileTheRobotIsNotReady() {
        Script s;
        s.seq.start(s.t);
        const auto out = s.cycle(std::nullopt, false);
        QCOMPARE(s.seq.state(), State::Faulted);
        QVERIFY(!out.target);
        QVERIFY(std::string(s.seq.lastReason()).find("not enabled") != std::string::npos);
    }

    void contactMovesDownUntilTheImageSaysContact() {
        Script s;
        s.seq.start(s.t);
        s.run(1.0, false);
        QCOMPARE(s.seq.state(), State::Contact);
        // Moved along the beam (base -z) at the approach speed, nowhere else.
        const Eigen::Vector3d moved = s.setpoint.translation() - startPose().translation();
        QVERIFY2(std::abs(moved.z() + SequenceParams{}.approachSpeedMmS * 1.0) < 0.1,
                 qPrintable(QString::number(moved.z())));
        QVERIFY(moved.head<2>().norm() < 1e-9);
        // A stale frame says nothing; a fresh one with contact sets the skin plane.
        ImageFeedback stale = s.image(true, true);
        stale.frameS = s.t - 1.0;
        QVERIFY(!s.cycle(stale).skinContact);
        QCOMPARE(s.seq.state(), State::Contact);
        const auto out = s.cycle(s.image(true, true));
        QVERIFY(out.skinContact.has_value());
        s.run(1.0, true);
        QCOMPARE(s.seq.state(), State::SurfacePath);
        QCOMPARE(s.seq.transitions().back().to, State::SurfacePath);
    }

    void aContactForceSaysContactWhereTheImageDoesNot_data() {
        QTest::addColumn<double>("forceN");
        QTest::addColumn<bool>("contact");
        QTest::newRow("no force measured") << -1.0 << false;
        QTest::newRow("a light touch") << 0.5 * SequenceParams{}.contactForceN << false;
        QTest::newRow("the contact force") << SequenceParams{}.contactForceN << true;
    }
    void aContactForceSaysContactWhereTheImageDoesNot() {
        // A dim image that never shows tissue: only the force can say contact.
        QFETCH(double, forceN);
        QFETCH(bool, contact);
        Script s;
        s.seq.start(s.t);
        s.run(0.5, false);
        if (forceN >= 0.0) {
            s.forceN = forceN;
        }
        s.run(1.0, false);
        QCOMPARE(s.seq.state(), contact ? State::SurfacePath : State::Contact);
    }

    void stopRetractsToTheSafeHeight() {
        Script s;
        s.reachContact();
        const Eigen::Vector3d skin = s.setpoint.translation();
        s.seq.stop(s.t);
        QCOMPARE(s.seq.state(), State::Retracting);
        s.run(5.0, true);
        QCOMPARE(s.seq.state(), State::Stopped);
        const double heightMm = s.setpoint.translation().z() - skin.z();  // base z is up, away from the skin
        QVERIFY2(heightMm > SequenceParams{}.retractHeightMm - 5.0, qPrintable(QString::number(heightMm)));
        QVERIFY(!s.cycle(s.image(false)).target);  // nothing commanded once stopped
        QVERIFY(std::string(s.seq.transitions()[s.seq.transitions().size() - 2].reason.data()) ==
                "operator pressed Stop");
    }

    void pauseHoldsAndResumeGoesOn() {
        Script s;
        s.reachContact();
        s.run(0.3, true);
        s.seq.pause(s.t);
        QCOMPARE(s.seq.state(), State::Paused);
        const Eigen::Vector3d held = s.setpoint.translation();
        s.run(2.0, true);
        QVERIFY((s.setpoint.translation() - held).norm() < 1e-9);
        s.seq.resume(s.t);
        QCOMPARE(s.seq.state(), State::SurfacePath);
        s.run(0.5, true);
        QVERIFY((s.setpoint.translation() - held).norm() > 1.0);
    }

    void aLostStreamRetracts() {
        Script s;
        s.reachContact();
        for (int k = 0; k < 200; ++k) {  // 1 s with no frame
            (void)s.cycle();
        }
        QCOMPARE(s.seq.state(), State::Retracting);
        QVERIFY(std::string(s.seq.lastReason()).find("no usable B-mode frame") != std::string::npos);
        s.run(5.0, false);
        QCOMPARE(s.seq.state(), State::Faulted);
    }

    void aDriveFaultStopsAtOnce() {
        Script s;
        s.reachContact();
        const auto out = s.cycle(s.image(true), true, true);
        QVERIFY(out.quickStop);
        QVERIFY(!out.target);
        QCOMPARE(s.seq.state(), State::Faulted);
    }

    void theJoystickTakesOverAndHandsBack() {
        Script s;
        s.reachContact();
        auto out = s.cycle(s.image(true), true, false, true);
        QCOMPARE(s.seq.state(), State::Manual);
        QVERIFY(!out.target);
        // The operator lifts the probe off and lets go: the sequence starts over with the approach.
        s.setpoint.translation().z() += 15.0;
        const Eigen::Vector3d lifted = s.setpoint.translation();
        (void)s.cycle(s.image(false), true, false, false);
        QCOMPARE(s.seq.state(), State::Contact);
        out = s.cycle();
        QVERIFY(out.target && (out.target->translation() - lifted).norm() < 0.1);  // from where it was left
    }
};

QTEST_GUILESS_MAIN(TestSequence)
#include "test_sequence.moc"
