// The CANopen master against six simulated CiA 402 drives, over the in-process link carrying real struct
// can_frame bytes (the canopen-sim bus), on a virtual 5 ms clock: start-up, CSP motion, the quick stops
// (EMCY, heartbeat loss, operator), bus-off and restart, malformed frames, and SDO aborts and timeouts.
#include <cmath>

#include <QtTest>

#include <linux/can/error.h>

#include "sonopilot/core/config.hpp"
#include "sonopilot/core/errors.hpp"
#include "sonopilot/devices/simulated_can_bus.hpp"

using namespace sonopilot::devices;
using namespace sonopilot::devices::canopen;

namespace {

constexpr double kCycle = 0.005;

struct Bench {
    SimulatedCanBus bus;
    Cia402Simulator* sim;
    CanOpenMaster* master;
    double t = 0.0;
    JointArray setpoints{};

    explicit Bench(CanOpenSettings settings = {})
        : bus(SimulatedCanBus::make(settings)), sim(bus.drives.get()), master(bus.master.get()) {
        sim->setRecording(true);
    }

    RobotFeedback cycle() { return bus.cycle(t += kCycle, setpoints); }

    bool enable(double withinS = 1.0) {
        sim->pump(t);  // the drives boot
        master->enable(t);
        for (double end = t + withinS; t < end;) {
            if (cycle().state == RobotState::Enabled) {
                const RobotFeedback fb = cycle();
                for (std::size_t i = 0; i < 6; ++i) {
                    setpoints[i] = fb.joints[i];
                }
                return true;
            }
        }
        return false;
    }

    // Frames the drives received at or after the given index whose COB-ID is SYNC or an RPDO.
    [[nodiscard]] int cyclicFramesSince(std::size_t from) const {
        int n = 0;
        const auto& r = sim->received();
        for (std::size_t i = from; i < r.size(); ++i) {
            const canid_t id = r[i].id & CAN_SFF_MASK;
            n += id == kSyncId || (id >= kRpdo1Base + 1 && id <= kRpdo1Base + 0x7F);
        }
        return n;
    }
};

}  // namespace

class TestCanOpen : public QObject {
    Q_OBJECT

private slots:
    void frameCodings() {
        const can_frame w =
            sdoRequestFrame(3, {.write = true, .object = kControlword, .value = 0x0F, .size = 2});
        QCOMPARE(w.can_id, canid_t{0x603});
        QCOMPARE(int(w.data[0]), 0x2B);  // expedited download, 2 bytes
        const auto back = parseSdoRequest(w);
        QVERIFY(back && back->write && back->size == 2 && back->value == 0x0F &&
                back->object == kControlword);
        QCOMPARE(decodeStatusword(0x0237), Cia402State::OperationEnabled);
        QCOMPARE(decodeStatusword(0x0250), Cia402State::SwitchOnDisabled);
        QCOMPARE(decodeStatusword(0x0218), Cia402State::Fault);
        for (const auto s :
             {Cia402State::SwitchOnDisabled, Cia402State::ReadyToSwitchOn, Cia402State::SwitchedOn,
              Cia402State::OperationEnabled, Cia402State::QuickStopActive, Cia402State::Fault}) {
            QCOMPARE(decodeStatusword(encodeStatusword(s)), s);
        }
        QVERIFY(abortText(kAbortNoObject).find("does not exist") != std::string::npos);
        QVERIFY(emcyText(0x8130).find("heartbeat") != std::string::npos);
        const auto emcy = parseEmcy(emcyFrame(2, {.code = 0x2310, .errorRegister = 0x03}));
        QVERIFY(emcy && emcy->code == 0x2310 && emcy->errorRegister == 0x03);
    }

    void settingsComeFromTheConfiguration() {
        sonopilot::config::Config c;
        c.set("devices.robot.first_node=11");
        c.set("devices.robot.counts_per_unit=2000");
        c.set("devices.robot.heartbeat_timeout_ms=150");
        c.set("devices.robot.drive_heartbeat_ms=25");
        c.set("devices.robot.sdo_timeout_ms=30");
        c.set("devices.robot.bus_off_restart_ms=500");
        const CanOpenSettings s = canOpenSettingsFromConfig(c);
        QCOMPARE(int(s.firstNode), 11);
        QCOMPARE(s.countsPerUnit, 2000.0);
        QCOMPARE(s.heartbeatTimeoutS, 0.15);
        QCOMPARE(int(s.driveHeartbeatMs), 25);
        QCOMPARE(s.sdoTimeoutS, 0.03);
        QCOMPARE(s.busOffRestartS, 0.5);
        // The self-check's simulated bus runs with them: drives 11..16 enable.
        QCOMPARE(SimulatedCanBus::probe(s).state, DeviceState::Ready);
        CanOpenSettings deaf = s;
        deaf.heartbeatTimeoutS = 0.01;  // shorter than the drives' 25 ms heartbeat period
        QCOMPARE(SimulatedCanBus::probe(deaf).state, DeviceState::Unavailable);
    }

    void theConfigurationChoosesTheRobot() {
        sonopilot::config::Config c;
        const auto simulated = makeRobotDrives(c);  // the default
        QCOMPARE(simulated->backend(), std::string("canopen-sim"));
        simulated->enable(0.0);
        RobotFeedback fb;
        for (double t = 0.005; t < 1.0 && fb.state != RobotState::Enabled; t += 0.005) {
            fb = simulated->read(t);
            (void)simulated->write(fb.joints, t);
        }
        QCOMPARE(fb.state, RobotState::Enabled);
        c.set("devices.robot.backend=socketcan");
        c.set("devices.robot.can_interface=sonopilot-no1");
        try {
            (void)makeRobotDrives(c);
            QFAIL("opening a missing CAN interface must fail");
        } catch (const sonopilot::DeviceError& e) {
            QVERIFY2(std::string(e.what()).find("sonopilot-no1") != std::string::npos, e.what());
            QVERIFY2(std::string(e.what()).find("errno") != std::string::npos, e.what());
        }
    }

    void startsUpToOperationEnabled() {
        Bench b;
        QVERIFY(b.enable());
        for (int d = 0; d < 6; ++d) {
            QCOMPARE(b.sim->state(d), Cia402State::OperationEnabled);
            QCOMPARE(b.sim->nmt(d), NmtState::Operational);
        }
        // The drives were configured by SDO: read the mode back.
        const auto ticket = b.master->submitSdo(2, {.object = kModesDisplay}, b.t);
        for (int i = 0; i < 3; ++i) {
            b.cycle();
        }
        const auto r = b.master->sdoResult(ticket);
        QCOMPARE(r.status, CanOpenMaster::SdoResult::Status::Done);
        QCOMPARE(r.value, std::uint32_t{kModeCyclicSyncPosition});
    }

    void sdoAbortAndTimeout() {
        Bench b;
        QVERIFY(b.enable());
        const auto missing = b.master->submitSdo(0, {.object = {0x2000, 0}}, b.t);
        const auto readOnly =
            b.master->submitSdo(1, {.write = true, .object = kPositionActual, .value = 1}, b.t);
        b.cycle();
        b.cycle();
        QCOMPARE(b.master->sdoResult(missing).status, CanOpenMaster::SdoResult::Status::Aborted);
        QCOMPARE(b.master->sdoResult(missing).abortCode, kAbortNoObject);
        QCOMPARE(b.master->sdoResult(readOnly).abortCode, kAbortReadOnly);
        b.sim->setSdoMuted(true);
        const auto silent = b.master->submitSdo(4, {.object = kStatusword}, b.t);
        for (int i = 0; i < 15; ++i) {
            b.cycle();
        }
        QCOMPARE(b.master->sdoResult(silent).status, CanOpenMaster::SdoResult::Status::TimedOut);
        QCOMPARE(b.master->state(), RobotState::Enabled);  // a user SDO's timeout is not a fault
    }

    void cspFollowsATrajectory() {
        Bench b;
        QVERIFY(b.enable());
        const JointArray start = b.setpoints;
        double worst = 0.0;
        for (int k = 0; k < 400; ++k) {
            for (std::size_t i = 0; i < 6; ++i) {
                b.setpoints[i] = start[i] + 2.0 * std::sin(2.0 * M_PI * 0.5 * b.t + static_cast<double>(i));
            }
            const RobotFeedback fb = b.cycle();
            QCOMPARE(fb.state, RobotState::Enabled);
            if (k > 50) {
                for (std::size_t i = 0; i < 6; ++i) {
                    worst = std::max(worst, std::abs(fb.joints[i] - b.setpoints[i]));
                }
            }
        }
        // 6.3 mm/s peak through a 10 ms lag plus a cycle of transport: about 0.1 mm behind, never more.
        QVERIFY2(worst < 0.15, qPrintable(QString::number(worst)));
        QVERIFY(worst > 0.01);  // and it is a lag, not a copy
        // Positions arrive in whole encoder counts, while the drive's own position is continuous.
        const RobotFeedback fb = b.cycle();
        const double counts = fb.joints[0] * CanOpenSettings{}.countsPerUnit;
        QVERIFY(std::abs(counts - std::round(counts)) < 1e-6);
        QVERIFY(std::abs(b.sim->positionCounts(0) - std::round(b.sim->positionCounts(0))) > 1e-9);
    }

    void emcyQuickStopsAllAxesWithinTwoCycles() {
        Bench b;
        QVERIFY(b.enable());
        for (int k = 0; k < 20; ++k) {
            b.setpoints[0] += 0.01;
            b.cycle();
        }
        const std::uint64_t faultSync = b.sim->syncCount();
        b.sim->injectFault(2, 0x2310);  // continuous over-current
        for (int k = 0; k < 5; ++k) {
            b.cycle();
        }
        QCOMPARE(b.master->state(), RobotState::Fault);
        QVERIFY(b.master->fault().find("EMCY 0x2310") != std::string::npos);
        for (int d = 0; d < 6; ++d) {
            QVERIFY(b.sim->stoppedAtSync(d) >= 0);
            QVERIFY2(static_cast<std::uint64_t>(b.sim->stoppedAtSync(d)) <= faultSync + 2,
                     qPrintable(QString("drive %1 stopped at SYNC %2, fault at %3")
                                    .arg(d)
                                    .arg(b.sim->stoppedAtSync(d))
                                    .arg(faultSync)));
            QVERIFY(b.sim->state(d) == Cia402State::QuickStopActive || b.sim->state(d) == Cia402State::Fault);
        }
    }

    void heartbeatLossQuickStopsWithinConsumerTimePlusOneCycle() {
        CanOpenSettings s;
        Bench b(s);
        QVERIFY(b.enable());
        b.sim->silenceHeartbeat(4, true);
        for (int k = 0; k < 60 && b.master->state() == RobotState::Enabled; ++k) {
            b.cycle();
        }
        QCOMPARE(b.master->state(), RobotState::Fault);
        QVERIFY(b.master->fault().find("drive 5: heartbeat lost") != std::string::npos);
        const double late = b.master->stoppedAtS() - b.master->lastHeartbeatS(4);
        QVERIFY2(late <= s.heartbeatTimeoutS + kCycle + 1e-9, qPrintable(QString::number(late)));
        for (int d = 0; d < 6; ++d) {
            QCOMPARE(b.sim->state(d), Cia402State::QuickStopActive);
        }
    }

    void noFirstHeartbeatBlocksEnablingWithin200ms() {
        Bench b;
        b.sim->silenceHeartbeat(3, true);  // never speaks, not even its boot-up message
        const double start = b.t;
        QVERIFY(!b.enable(0.5));
        QCOMPARE(b.master->state(), RobotState::Fault);
        QVERIFY(b.master->fault().find("drive 4: no first heartbeat") != std::string::npos);
        QVERIFY(b.master->stoppedAtS() - start <= 0.2);
    }

    void nothingCyclicLeavesAfterAStop_data() {
        QTest::addColumn<int>("cause");
        QTest::newRow("operator quick stop") << 0;
        QTest::newRow("EMCY") << 1;
        QTest::newRow("heartbeat loss") << 2;
    }
    void nothingCyclicLeavesAfterAStop() {
        QFETCH(int, cause);
        Bench b;
        QVERIFY(b.enable());
        if (cause == 0) {
            b.master->quickStop("operator pressed Stop", b.t);
        } else if (cause == 1) {
            b.sim->injectFault(0, 0x4310);
        } else {
            b.sim->silenceHeartbeat(1, true);
        }
        for (int k = 0; k < 40 && b.master->state() == RobotState::Enabled; ++k) {
            b.cycle();
        }
        QVERIFY(b.master->state() != RobotState::Enabled);
        const std::size_t mark = b.sim->received().size();
        for (int k = 0; k < 50; ++k) {
            b.setpoints[2] += 0.05;  // whatever the loop asks for
            b.cycle();
        }
        QCOMPARE(b.cyclicFramesSince(mark), 0);
        QVERIFY(b.sim->received().size() > mark);  // the master's heartbeat still goes out
    }

    void busOffIsSafeAndNeedsAnEnableAfterRestart_data() {
        QTest::addColumn<int>("restartMs");
        QTest::newRow("operator restart") << 0;
        QTest::newRow("restart by config after 100 ms") << 100;
    }
    void busOffIsSafeAndNeedsAnEnableAfterRestart() {
        QFETCH(int, restartMs);
        CanOpenSettings s;
        s.busOffRestartS = restartMs / 1000.0;
        Bench b(s);
        QVERIFY(b.enable());
        b.sim->raiseBusOff();
        b.cycle();
        QCOMPARE(b.master->state(), RobotState::BusOff);
        const auto out = b.master->counters().framesOut;
        for (int k = 0; k < 10; ++k) {
            b.cycle();
        }
        if (restartMs == 0) {
            QCOMPARE(b.master->counters().framesOut, out);  // a bus-off controller sends nothing
            for (int k = 0; k < 30; ++k) {
                b.cycle();
            }
            QCOMPARE(b.master->state(), RobotState::BusOff);  // and nothing restarts it but the operator
            QVERIFY(b.master->restartBus(b.t));
        } else {
            for (int k = 0; k < 20; ++k) {
                b.cycle();
            }
        }
        QCOMPARE(b.master->state(), RobotState::Disabled);
        // The drives lost the master's heartbeat meanwhile and stopped themselves.
        for (int d = 0; d < 6; ++d) {
            QCOMPARE(b.sim->state(d), Cia402State::Fault);
        }
        const std::size_t mark = b.sim->received().size();
        for (int k = 0; k < 40; ++k) {
            b.setpoints[0] += 0.1;
            b.cycle();
        }
        QCOMPARE(b.cyclicFramesSince(mark), 0);  // no motion until the operator enables
        QCOMPARE(b.master->state(), RobotState::Disabled);
        QVERIFY(b.enable());  // fault reset, then back to operation enabled
        for (int d = 0; d < 6; ++d) {
            QCOMPARE(b.sim->state(d), Cia402State::OperationEnabled);
        }
    }

    void malformedFramesAreCountedAndIgnored() {
        Bench b;
        QVERIFY(b.enable());
        const RobotCounters before = b.master->counters();
        const auto sendRaw = [&](const void* data, std::size_t size) {
            QCOMPARE(b.bus.drivesEnd->sendRaw({static_cast<const unsigned char*>(data), size}),
                     CanIoStatus::Ok);
        };
        can_frame shortTpdo = frame(kTpdo1Base + 1, {0x27, 0x02, 0x00});  // TPDO with 3 bytes
        can_frame unknown = frame(0x3FF, {1, 2});                         // nobody's COB-ID
        can_frame longHeartbeat = frame(kHeartbeatBase + 2, {0x05, 0x00});
        can_frame shortEmcy = frame(kEmcyBase + 3, {0x10});
        sendRaw(&shortTpdo, sizeof shortTpdo);
        sendRaw(&unknown, sizeof unknown);
        sendRaw(&longHeartbeat, sizeof longHeartbeat);
        sendRaw(&shortEmcy, sizeof shortEmcy);
        const std::array<char, 5> garbage{1, 2, 3, 4, 5};  // not a can_frame at all
        sendRaw(garbage.data(), garbage.size());
        can_frame overflow{};
        overflow.can_id = CAN_ERR_FLAG | CAN_ERR_CRTL;
        overflow.len = CAN_ERR_DLC;
        overflow.data[1] = CAN_ERR_CRTL_RX_OVERFLOW;
        sendRaw(&overflow, sizeof overflow);
        for (int k = 0; k < 5; ++k) {
            b.cycle();
        }
        const RobotCounters& after = b.master->counters();
        QCOMPARE(after.malformed - before.malformed, std::uint64_t{4});
        QCOMPARE(after.unknownId - before.unknownId, std::uint64_t{1});
        QCOMPARE(after.rxOverflows - before.rxOverflows, std::uint64_t{1});
        QCOMPARE(b.master->state(), RobotState::Enabled);
    }
};

QTEST_APPLESS_MAIN(TestCanOpen)
#include "test_canopen.moc"
