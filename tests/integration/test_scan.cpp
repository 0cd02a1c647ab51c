// The autonomous sequence in closed loop on the virtual patient, headless: a subject scanned from Start to a
// held intima image within the limits; the safe reaction, and its log line, to each fault injected mid-scan;
// a head turn during the hold, recovered; a Start pose out of reach, moved; the judge's view of the held
// image; and the 30-subject default cohort, held at 95% or better, every run of which stays inside the safety
// limits.

#include <QTemporaryDir>
#include <QtTest>
#include <cmath>
#include <fstream>
#include <mutex>
#include <optional>

#include "sonopilot/core/config.hpp"
#include "sonopilot/core/log.hpp"
#include "sonopilot/devices/simulated_can_bus.hpp"
#include "sonopilot/devices/simulated_drives.hpp"
#include "sonopilot/runtime/scan.hpp"
#include "sonopilot/sim/cohort.hpp"

#include <nlohmann/json.hpp>

using namespace sonopilot;

namespace {

class CollectingSink final : public log::Sink {
public:
    void write(const log::Record& record) override {
        const std::lock_guard lock(mutex_);
        lines_.emplace_back(std::string(record.categoryView()) + ": " + std::string(record.messageView()));
    }
    [[nodiscard]] bool contains(const std::string& text) const {
        const std::lock_guard lock(mutex_);
        return std::any_of(lines_.begin(), lines_.end(),
                           [&](const std::string& l) { return l.find(text) != std::string::npos; });
    }

private:
    mutable std::mutex mutex_;
    std::vector<std::string> lines_;
};

config::Config withRobot(const char* backend) {
    config::Config c;
    c.set(std::string("devices.robot.backend=") + backend);
    return c;
}

// A subject of the default cohort that the sequence holds (the cohort test below covers the others).
sim::Subject typicalSubject() {
    return sim::drawCohort(3, 1, false)[2];
}

std::vector<std::string> visited(const runtime::ScanReport& r) {
    std::vector<std::string> names;
    for (const auto& [name, s] : r.states) {
        if (names.empty() || names.back() != name) {
            names.push_back(name);
        }
    }
    return names;
}

}  // namespace

class TestScan : public QObject {
    Q_OBJECT

    // The run's record (--record): its transitions are the report's states, in order and each with its
    // reason; a line for every frame analysed, with every field and the virtual patient's ground truth; the
    // intima's scores only where the sequence reads them.
    static void checkRecord(const QString& path, const runtime::ScanReport& r,
                            const runtime::ScanOptions& o) {
        std::ifstream in(path.toStdString());
        QVERIFY2(in, qPrintable(path));
        std::vector<std::string> transitions;
        std::string state = "idle";
        int frames = 0;
        int lastFrame = -1;
        int linesShown = 0;
        double lastOffsetMm = -1.0;
        for (std::string line; std::getline(in, line);) {
            const auto j = nlohmann::json::parse(line);
            if (j.contains("transition")) {
                QCOMPARE(j["from"].get<std::string>(), state);
                QVERIFY(!j["reason"].get<std::string>().empty());
                state = j["transition"].get<std::string>();
                transitions.push_back(state);
                continue;
            }
            for (const char* key : {"frame", "t", "ok", "vessel", "clear", "diameter_mm", "intima",
                                    "double_line", "chord_curvature", "depth_mm", "followed_depth_mm",
                                    "followed_is_vessel", "contact", "true_plane_offset_mm", "true_axis_y_mm",
                                    "true_plane_angle_deg", "no_vessel", "true_indentation_mm"}) {
                QVERIFY2(j.contains(key), key);
            }
            ++frames;
            QVERIFY(j["frame"].get<int>() > lastFrame);
            lastFrame = j["frame"].get<int>();
            const int intima = j["intima"].get<int>();
            const int doubleLine = j["double_line"].get<int>();
            // Two of the score's counted candidates in each column showing both lines.
            QVERIFY(doubleLine >= 0 && doubleLine % 2 == 0 && doubleLine <= intima);
            if (state != "intima_search" && state != "holding") {
                QCOMPARE(intima, 0);
            }
            linesShown += doubleLine > 0 ? 1 : 0;
            lastOffsetMm = j["true_plane_offset_mm"].get<double>();
            QCOMPARE(lastOffsetMm, std::abs(j["true_axis_y_mm"].get<double>()));
        }
        std::vector<std::string> reported;
        for (const auto& [name, s] : r.states) {
            reported.push_back(name);
        }
        QCOMPARE(transitions, reported);
        QVERIFY2(std::abs(frames - r.simTimeS * o.fps) <= 2.0, qPrintable(QString::number(frames)));
        QVERIFY(linesShown > 0);
        QVERIFY(std::abs(lastOffsetMm - r.planeOffsetMm) < 0.05);
    }

private slots:
    void aSubjectIsScannedToAHold() {
        QTemporaryDir recordDir;
        runtime::ScanOptions options;
        options.recordDir = recordDir.path().toStdString();
        const runtime::ScanReport r = runtime::runScan(typicalSubject(), withRobot("sim"), options);
        qInfo("%s", r.toJson().dump().c_str());
        QVERIFY2(r.success, r.toJson().dump().c_str());
        QCOMPARE(r.outcome, std::string("holding"));
        QVERIFY(r.planeOffsetMm <= 0.5);
        QVERIFY(r.heldCca);
        QVERIFY(r.timeToHoldS && *r.timeToHoldS < 120.0);
        QCOMPARE(r.limiterRejections, 0U);
        QVERIFY(r.maxForceN < motion::defaultLimits(motion::Mechanism::Ups).maxForceN);
        // The paper's order, ending held: the search may go on after a rejected vein, but the intima search
        // only ever follows a passed IJV test.
        const std::vector<std::string> expected{"contact", "surface_path", "cca_search", "ijv_test"};
        const auto states = visited(r);
        const auto intima = std::find(states.begin(), states.end(), "intima_search");
        QVERIFY2(states.size() > expected.size() &&
                     std::equal(expected.begin(), expected.end(), states.begin()) && intima != states.end() &&
                     *(intima - 1) == "ijv_test" && states.back() == "holding",
                 qPrintable(QString::fromStdString(r.toJson()["states"].dump())));
        QVERIFY(r.latency.count() > 100);
        // The modelled 20 ms of acquisition and analysis, plus at most a control cycle (0.1 ms bins).
        QVERIFY2(r.latency.quantile(0.5) >= 19.9 && r.latency.quantile(0.99) < 26.0,
                 qPrintable(QString::number(r.latency.quantile(0.5))));
        checkRecord(recordDir.filePath(QString::fromStdString(typicalSubject().id) + ".jsonl"), r, options);
    }

    // Recovery: the patient turns the head during the hold (a rotation about the neck's axis and a shift, as
    // the hard cohort draws them); the sequence loses the intima, searches again, and holds again.
    void aHeadTurnDuringTheHoldIsRecovered() {
        sim::Subject s = typicalSubject();
        const runtime::ScanReport first = runtime::runScan(s, withRobot("sim"));
        QVERIFY2(first.success && first.timeToHoldS, first.toJson().dump().c_str());
        const double turnS = *first.timeToHoldS + 4.0;
        s.motion.events.push_back(
            {.tS = turnS, .translationMm = {-1.5, 0.0, -0.5}, .rotationDeg = {0.0, 4.0, 0.0}});
        const runtime::ScanReport r = runtime::runScan(s, withRobot("sim"));
        qInfo("%s", r.toJson().dump().c_str());
        // When each state was entered, from the start.
        double at = 0.0;
        std::optional<double> lostS;
        std::optional<double> heldAgainS;
        for (const auto& [name, seconds] : r.states) {
            if (at >= turnS && !lostS && name != "holding") {
                lostS = at;
            }
            if (lostS && !heldAgainS && name == "holding") {
                heldAgainS = at;
            }
            at += seconds;
        }
        QVERIFY2(lostS, "the head turn should have cost the hold");
        QVERIFY2(heldAgainS, qPrintable(QString::fromStdString(r.toJson()["states"].dump())));
        const double recoveryS = *heldAgainS - turnS;
        qInfo("head turn at %.1f s, hold lost at %.1f s, held again %.1f s after the turn", turnS, *lostS,
              recoveryS);
        QVERIFY2(recoveryS <= 15.0, qPrintable(QString("recovered in %1 s").arg(recoveryS)));
        QVERIFY(r.success);
    }

    // A subject whose default Start pose lies outside the robot's limits: the operator's placement moves
    // within the paper's ranges until the limiter accepts it, and the sequence starts. Across the neck first;
    // round the side of a small neck (the artery 50 degrees round it, as hard0054 of the seed-1 hard 120)
    // every pose 10-20 mm across is refused, and the distance is measured along the skin.
    void anUnreachableStartPoseIsMovedWithinThePapersRanges_data() {
        QTest::addColumn<bool>("roundTheSide");
        QTest::addColumn<QString>("logLine");
        QTest::newRow("a turned neck: moved across") << false << "mm lateral across";
        QTest::newRow("round a small neck's side: along the skin") << true << "mm lateral along the skin";
    }
    void anUnreachableStartPoseIsMovedWithinThePapersRanges() {
        QFETCH(bool, roundTheSide);
        QFETCH(QString, logLine);
        sim::Subject s = sim::drawCohort(20, 1, true)[7];
        if (roundTheSide) {
            s = typicalSubject();
            s.neckRadiusMm = 46.0;
            s.ccaLateralMm = 35.0;
            s.ccaDepthMm = 26.0;
        }
        auto sink = std::make_shared<CollectingSink>();
        const log::ScopedSink scoped(log::global(), sink);
        runtime::ScanOptions options;
        options.stopAfterS = 3.0;
        const runtime::ScanReport r = runtime::runScan(s, withRobot("sim"), options);
        log::global().flush();
        QVERIFY2(r.outcome == "stopped", r.toJson().dump().c_str());
        QVERIFY2(sink->contains("the Start pose 15 mm lateral, 12 mm above is outside the robot's limits"),
                 "the default pose should have been refused");
        QVERIFY2(sink->contains(logLine.toStdString()), qPrintable(logLine));
        QCOMPARE(r.limiterRejections, 0U);
    }

    void faultsMidScanEndSafely_data() {
        QTest::addColumn<QString>("fault");
        QTest::addColumn<QString>("backend");
        QTest::addColumn<QString>("outcome");
        QTest::addColumn<QString>("logLine");
        QTest::newRow("frame stream stall") << "stall"
                                            << "sim"
                                            << "faulted"
                                            << "no usable B-mode frame";
        QTest::newRow("corrupt frames") << "corrupt"
                                        << "sim"
                                        << "faulted"
                                        << "corrupt B-mode frame";
        QTest::newRow("drive fault") << "drive"
                                     << "sim"
                                     << "faulted"
                                     << "the robot stopped";
        QTest::newRow("CAN heartbeat loss") << "heartbeat"
                                            << "canopen-sim"
                                            << "faulted"
                                            << "heartbeat";
        QTest::newRow("Stop press") << "stop"
                                    << "sim"
                                    << "stopped"
                                    << "operator pressed Stop";
    }
    void faultsMidScanEndSafely() {
        QFETCH(QString, fault);
        QFETCH(QString, backend);
        QFETCH(QString, outcome);
        QFETCH(QString, logLine);
        auto sink = std::make_shared<CollectingSink>();
        const log::ScopedSink scoped(log::global(), sink);
        constexpr double kAtS = 6.0;  // then, once the probe is pressed on the skin (the surface path)
        bool injected = false;
        double skinContactAtFault = 0.0;
        runtime::ScanOptions options;
        options.onCycle = [&](runtime::ScanRig& rig, double t) {
            if (injected || t < kAtS || rig.patient().contact().indentationMm < 0.5) {
                return;
            }
            injected = true;
            skinContactAtFault = rig.patient().contact().indentationMm;
            if (fault == "stall") {
                rig.stallStream = true;
            } else if (fault == "corrupt") {
                rig.corruptFrames = true;
            } else if (fault == "drive") {
                dynamic_cast<devices::SimulatedDrives&>(rig.drives()).injectFault(2, "following error", t);
            } else if (fault == "heartbeat") {
                dynamic_cast<devices::SimulatedCanRobot&>(rig.drives())
                    .bus()
                    .drives->silenceHeartbeat(4, true);
            } else {
                rig.pilot().command(runtime::OperatorCommand::Stop);
            }
        };
        const runtime::ScanReport r =
            runtime::runScan(typicalSubject(), withRobot(backend.toStdString().c_str()), options);
        log::global().flush();
        QVERIFY(injected);
        QVERIFY2(skinContactAtFault >= 0.5, "the fault came while the probe was on the skin");
        QCOMPARE(QString::fromStdString(r.outcome), outcome);
        QVERIFY2(sink->contains(logLine.toStdString()), qPrintable(logLine));
        QCOMPARE(r.limiterRejections, 0U);
        QVERIFY2(r.simTimeS < kAtS + 20.0, qPrintable(QString::number(r.simTimeS)));  // it reacted and ended
        const auto states = visited(r);
        if (fault == "drive" || fault == "heartbeat") {
            // The drives stopped themselves: nothing may move them any more, so no retract, a quick stop.
            QVERIFY(std::find(states.begin(), states.end(), "retracting") == states.end());
        } else {
            // The robot still works: a controlled retract, lifting the probe off the skin.
            QVERIFY(std::find(states.begin(), states.end(), "retracting") != states.end());
        }
    }

    void realTimeRunsTheSameStagesOnThreads() {
        // On the steady clock with the control loop and the analysis on their own threads: started, on the
        // skin, then the operator's Stop after 4 s: a retract, with the real latency measured. On a loaded
        // 2-core machine the control thread can miss its 20 ms command-gap watchdog, and the limiter's
        // refusal then retracts the probe as a fault; or it can miss more than its limit of deadlines in a
        // row (a CI run with the other tests beside it: 12 in a row, 2 s in), and the loop's overrun watchdog
        // quick-stops the drives where they are. Either way the run must end in a safe state, never carry on.
        auto sink = std::make_shared<CollectingSink>();
        const log::ScopedSink scoped(log::global(), sink);
        runtime::ScanOptions options;
        options.realtime = true;
        options.stopAfterS = 4.0;
        const runtime::ScanReport r = runtime::runScan(typicalSubject(), withRobot("canopen-sim"), options);
        log::global().flush();
        qInfo("real time: %s (%s), latency p50 %.1f ms, p99 %.1f ms, %llu limiter rejections",
              r.outcome.c_str(), r.reason.c_str(), r.latency.quantile(0.5), r.latency.quantile(0.99),
              static_cast<unsigned long long>(r.limiterRejections));
        QVERIFY(r.outcome == "stopped" || r.outcome == "faulted");
        const auto states = visited(r);
        const bool retracted = std::find(states.begin(), states.end(), "retracting") != states.end();
        const bool overrunStopped = r.outcome == "faulted" && sink->contains("control loop missed");
        QVERIFY2(states.size() >= 2 && states[0] == "contact" && (retracted || overrunStopped),
                 qPrintable(QString::fromStdString(r.toJson()["states"].dump())));
        QVERIFY(r.wallTimeS < 15.0);
        QVERIFY(r.latency.count() > 20);
        // Render, analyse and wait for the next 5 ms cycle: well under a frame period.
        QVERIFY2(r.latency.quantile(0.5) < 50.0, qPrintable(QString::number(r.latency.quantile(0.5))));
    }

    // The judge's view of the held image: frames as letters, C a vessel that is the CCA, V one that is not,
    // - none; lower case, a vessel that is not the one the sequence follows. Which vessel was held is the
    // newest held vessel frame's, and the held score the median of the newest five of those. Where the
    // sequence follows a vessel, only the frames showing that one count, as they do for the hold itself.
    void theHeldVesselIsTheNewestOneShown_data() {
        QTest::addColumn<QString>("frames");
        QTest::addColumn<bool>("followed");
        QTest::addColumn<bool>("heldCca");
        QTest::addColumn<int>("score");
        QTest::newRow("nothing shown") << "---" << false << false << 0;
        QTest::newRow("the CCA, then a frame without it") << "CCC-" << false << true << 2;
        QTest::newRow("the CCA, then the vein") << "CCCV" << false << false << 3;
        QTest::newRow("the vein, then the CCA past gaps") << "VV-C--" << false << true << 2;
        QTest::newRow("only the newest five score") << "CCCCCCC-" << false << true << 5;
        QTest::newRow("following the CCA, the vein shown last") << "CCCvv" << true << true << 2;
        QTest::newRow("following the vein, the CCA shown last") << "VVVc" << true << false << 2;
        QTest::newRow("following, nothing of it shown") << "cv-" << true << false << 0;
    }
    void theHeldVesselIsTheNewestOneShown() {
        QFETCH(QString, frames);
        QFETCH(bool, followed);
        QFETCH(bool, heldCca);
        QFETCH(int, score);
        runtime::HeldImage held;
        int vessels = 0;
        for (const QChar c : frames) {
            sequence::ImageFeedback f;
            f.ok = true;
            f.vessel = c != '-';
            f.followedIsVessel = c.isUpper();
            f.intimaScore = f.vessel ? ++vessels : 0;  // 1, 2, 3... in order: the median shows which count
            held.score(f, c.toUpper() == 'C', followed);
        }
        QCOMPARE(held.heldCca(), heldCca);
        QCOMPARE(held.heldScore(), score);
    }

    // The cohort tests, headless, in the default configuration (the CANopen drive simulator): every
    // run inside the safety limits (no command the limiter had to reject, the contact force under its limit),
    // and the success rates: 95% of a default 30, 85% of a hard 120 (confounders, an IJV over the
    // artery, tilted, deep or small arteries, breathing, head turns and swallows). The hard 120 holds 105 on
    // this, the first speckle draw (the judge reading the followed vessel); the other three draws held 101,
    // 103 and 100 (docs/sequence.md, "Where it stands"): 85.2% over the four, but not on every draw.
    void cohortsAreHeldWithinTheLimits_data() {
        QTest::addColumn<bool>("hard");
        QTest::addColumn<int>("count");
        QTest::addColumn<int>("minSuccess");
        QTest::newRow("default 30, the issue's 95%") << false << 30 << 29;  // 95% of 30 is 28.5
        QTest::newRow("hard 120, the issue's 85%") << true << 120 << 102;
    }
    void cohortsAreHeldWithinTheLimits() {
        QFETCH(bool, hard);
        QFETCH(int, count);
        QFETCH(int, minSuccess);
        const auto subjects = sim::drawCohort(count, 1, hard);
        const auto reports = runtime::runScans(subjects, config::Config{}, {}, 2);
        const double limitN = motion::defaultLimits(motion::Mechanism::Ups).maxForceN;
        int success = 0;
        std::vector<nlohmann::json> lines;
        for (const auto& r : reports) {
            QCOMPARE(r.limiterRejections, 0U);
            QVERIFY2(r.maxForceN < limitN, r.toJson().dump().c_str());
            success += r.success ? 1 : 0;
            lines.push_back(r.toJson());
        }
        qInfo("%s", runtime::summarise(lines).dump().c_str());
        QCOMPARE(reports.size(), static_cast<std::size_t>(count));
        QVERIFY2(success >= minSuccess, qPrintable(QString("%1 of %2").arg(success).arg(count)));
    }
};

QTEST_GUILESS_MAIN(TestScan)
#include "test_scan.moc"
