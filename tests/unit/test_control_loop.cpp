// The control loop on an injected clock against the whole simulated CANopen path: it enables, follows a
// target through the limiter, quick-stops after too many missed deadlines (and not before), and the
// latest-value slot hands over the newest target without loss of order. Also one short run on its own thread.
#include <thread>

#include <QtTest>

#include "sonopilot/core/clock.hpp"
#include "sonopilot/core/config.hpp"
#include "sonopilot/core/latest.hpp"
#include "sonopilot/devices/simulated_can_bus.hpp"
#include "sonopilot/runtime/control_loop.hpp"
#include "sonopilot/runtime/joints.hpp"

using namespace sonopilot;
using namespace sonopilot::runtime;

namespace {

struct Rig {
    devices::SimulatedCanRobot robot;
    motion::SafetyLimiter limiter{motion::Kinematics(motion::makeGeometry({})),
                                  motion::defaultLimits(motion::Mechanism::Ups)};
    VirtualClock clock;
    ControlLoop loop;
    double deadline = 0.005;

    Rig() : loop(robot, limiter, clock, ControlSettings{.realtimePriority = false}) {
        // The drives start where the mechanism's home pose puts them.
        robot.placeAt(runtime::toArray(limiter.kinematics().inverse(limiter.kinematics().home()).joints));
    }

    // One on-time cycle (woken `lateS` after its deadline).
    void cycle(double lateS = 0.0) {
        clock.t = deadline + lateS;
        deadline = loop.runCycle(deadline, clock.t);
    }
    bool enable() {
        robot.enable(clock.t);
        for (int k = 0; k < 200; ++k) {
            cycle();
            if (loop.stats().robot == devices::RobotState::Enabled && limiter.initialised()) {
                return true;
            }
        }
        return false;
    }
};

}  // namespace

class TestControlLoop : public QObject {
    Q_OBJECT

private slots:
    void settingsComeFromTheConfiguration() {
        config::Config c;
        c.set("control.rate_hz=250");
        c.set("control.max_missed_cycles=7");
        c.set("control.realtime_priority=false");
        const ControlSettings s = controlSettingsFromConfig(c);
        QCOMPARE(s.periodS, 0.004);
        QCOMPARE(s.maxConsecutiveMisses, 7);
        QVERIFY(!s.realtimePriority);
        QCOMPARE(controlSettingsFromConfig(config::Config{}).periodS, 0.005);
    }

    void followsATargetThroughTheLimiter() {
        Rig rig;
        QVERIFY(rig.enable());
        Eigen::Isometry3d target = rig.limiter.kinematics().home();
        target.translation().x() += 10.0;
        rig.loop.setTarget({.probe = target, .stampS = rig.clock.t});
        for (int k = 0; k < 400; ++k) {
            rig.cycle();
        }
        QVERIFY2(rig.loop.stats().limiterRejections == 0,
                 motion::reasonsText(rig.loop.stats().lastRejection).c_str());
        QVERIFY(rig.loop.lastOutput().setpoint.isApprox(target, 1e-6));
        // The drives followed: forward kinematics of what they report is the target, to within the lag.
        const auto fb = rig.robot.read(rig.clock.t);
        const auto fk = rig.limiter.kinematics().forward(toJoints(fb.joints), target);
        QCOMPARE(fk.status, motion::FkStatus::Ok);
        QVERIFY((fk.probe.translation() - target.translation()).norm() < 0.01);
    }

    void missedDeadlinesQuickStop_data() {
        QTest::addColumn<int>("missedInARow");
        QTest::addColumn<bool>("stops");
        QTest::newRow("4 missed: tolerated") << 4 << false;
        QTest::newRow("5 missed: quick stop") << 5 << true;
    }
    void missedDeadlinesQuickStop() {
        QFETCH(int, missedInARow);
        QFETCH(bool, stops);
        Rig rig;
        QVERIFY(rig.enable());
        // Each wake-up a period and a bit late: that deadline passed without its cycle.
        for (int k = 0; k < missedInARow; ++k) {
            rig.cycle(0.0051);
        }
        for (int k = 0; k < 3; ++k) {
            rig.cycle();
        }
        QCOMPARE(rig.loop.stats().stoppedByOverrun, stops);
        QCOMPARE(rig.robot.bus().master->state(),
                 stops ? devices::RobotState::QuickStopped : devices::RobotState::Enabled);
        QVERIFY(rig.loop.stats().missed >= static_cast<std::uint64_t>(missedInARow));
        if (stops) {
            QVERIFY(rig.robot.bus().master->fault().find("missed") != std::string::npos);
        }
    }

    void latestValueHandsOverTheNewest() {
        LatestValue<std::array<long, 8>> slot;
        constexpr long kCount = 200000;
        std::jthread producer([&] {
            for (long i = 1; i <= kCount; ++i) {
                std::array<long, 8> v;
                v.fill(i);  // every element the same: a torn read would show
                slot.publish(v);
            }
        });
        long last = 0;
        while (last < kCount) {
            if (const auto v = slot.take()) {
                QVERIFY((*v)[0] > last);
                QVERIFY(std::all_of(v->begin(), v->end(), [&](long x) { return x == (*v)[0]; }));
                last = (*v)[0];
            }
        }
        QCOMPARE(last, kCount);
        QVERIFY(!slot.take().has_value());
    }

    void runsOnItsOwnThreadAtTheRate() {
        devices::SimulatedCanRobot robot;
        motion::SafetyLimiter limiter(motion::Kinematics(motion::makeGeometry({})),
                                      motion::defaultLimits(motion::Mechanism::Ups));
        SteadyClock clock;
        // Normal priority: a test shares the machine with the rest of the suite.
        ControlLoop loop(robot, limiter, clock, ControlSettings{.realtimePriority = false});
        const double start = clock.nowS();
        loop.start();
        std::this_thread::sleep_for(std::chrono::milliseconds(300));
        loop.stop();
        const double elapsed = clock.nowS() - start;
        const auto cycles = static_cast<double>(loop.stats().cycles);
        // 200 Hz on a shared 2-core machine: within a generous band, so that only a broken loop fails.
        QVERIFY2(cycles > 0.5 * elapsed * 200.0 && cycles < 1.05 * elapsed * 200.0 + 2,
                 qPrintable(QString("%1 cycles in %2 s").arg(cycles).arg(elapsed)));
        QVERIFY(loop.jitter().count() == loop.stats().cycles);
    }
};

QTEST_APPLESS_MAIN(TestControlLoop)
#include "test_control_loop.moc"
