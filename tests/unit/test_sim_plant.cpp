// The virtual patient's robot plant: the bus-less simulated drives (first-order lag, speed limit, whole
// encoder counts, lifecycle), and the coupling of either robot backend to the patient: forward kinematics to
// the probe on the neck, the tissue model's force in the feedback (which the limiter's force limit acts on),
// and the B-mode source imaging from where the drives put the probe.

#include <QtTest>

#include <opencv2/core.hpp>

#include "sonopilot/core/clock.hpp"
#include "sonopilot/devices/simulated_can_bus.hpp"
#include "sonopilot/devices/simulated_drives.hpp"
#include "sonopilot/runtime/control_loop.hpp"
#include "sonopilot/sim/anatomy.hpp"
#include "sonopilot/sim/ultrasound_source.hpp"
#include "sonopilot/sim/virtual_patient.hpp"

using namespace sonopilot;
using devices::JointArray;
using devices::RobotState;

namespace {

constexpr double kCycleS = 0.005;
constexpr double kCountsPerMm = 10000.0;

JointArray uniform(double v) {
    JointArray a{};
    a.fill(v);
    return a;
}

std::unique_ptr<devices::RobotDrives> makeDrives(const QString& backend, const JointArray& at) {
    if (backend == "sim") {
        auto d = std::make_unique<devices::SimulatedDrives>(kCountsPerMm);
        d->placeAt(at);
        return d;
    }
    auto d = std::make_unique<devices::SimulatedCanRobot>();
    d->placeAt(at);
    return d;
}

JointArray jointsFor(const sim::VirtualPatient& patient, const sim::ProbePose& pose) {
    const auto ik = patient.kinematics().inverse(patient.inBase(pose));
    JointArray a{};
    Eigen::Map<motion::Joints>(a.data()) = ik.joints;
    return a;
}

// Cycles the robot on virtual time, writing `setpoints`, until it settles or the time is up.
devices::RobotFeedback hold(devices::RobotDrives& robot, double& t, const JointArray& setpoints,
                            double forS) {
    devices::RobotFeedback fb;
    for (const double end = t + forS; t < end; t += kCycleS) {
        fb = robot.read(t);
        (void)robot.write(fb.state == RobotState::Enabled ? setpoints : fb.joints, t);
    }
    return fb;
}

}  // namespace

class TestSimPlant : public QObject {
    Q_OBJECT

private slots:
    void drivesFollowWithLagAndQuantisation() {
        devices::SimulatedDrives drives(kCountsPerMm);
        drives.placeAt(uniform(150.0));
        drives.enable(0.0);
        QCOMPARE(drives.read(0.005).state, RobotState::Enabling);
        QCOMPARE(drives.read(0.015).state, RobotState::Enabled);
        // A 1 mm step: after one time constant (10 ms), 63% of the way, in whole counts.
        JointArray target = uniform(151.0);
        QCOMPARE(drives.write(target, 0.015), devices::WriteStatus::Sent);
        const auto fb = drives.read(0.025);
        const double moved = fb.joints[0] - 150.0;
        QVERIFY2(std::abs(moved - (1.0 - std::exp(-1.0))) < 2e-3, qPrintable(QString::number(moved)));
        QCOMPARE(std::round(fb.joints[0] * kCountsPerMm), fb.joints[0] * kCountsPerMm);
    }

    void drivesKeepTheirSpeedLimit() {
        const devices::DriveModel model;
        devices::SimulatedDrives drives(kCountsPerMm, model);
        drives.placeAt(uniform(150.0));
        drives.enable(0.0);
        (void)drives.read(0.02);
        (void)drives.write(uniform(180.0), 0.02);  // 30 mm: the lag alone would take it at 3000 mm/s
        double last = drives.read(0.02).joints[2];
        const double maxStepMm = model.maxSpeedCountsPerS / kCountsPerMm * kCycleS;
        for (double t = 0.025; t < 0.2; t += kCycleS) {
            const double now = drives.read(t).joints[2];
            QVERIFY2(now - last <= maxStepMm + 1.0 / kCountsPerMm, qPrintable(QString::number(now - last)));
            last = now;
        }
        QVERIFY(last > 170.0);  // and it gets there
    }

    void drivesStopAndFault() {
        devices::SimulatedDrives drives(kCountsPerMm);
        drives.placeAt(uniform(150.0));
        drives.enable(0.0);
        (void)drives.read(0.02);
        (void)drives.write(uniform(160.0), 0.02);
        drives.quickStop("test stop", 0.03);
        const double at = drives.read(0.03).joints[0];
        QCOMPARE(drives.write(uniform(170.0), 0.035), devices::WriteStatus::NotEnabled);
        const auto stopped = drives.read(0.2);
        QCOMPARE(stopped.state, RobotState::QuickStopped);
        QCOMPARE(stopped.joints[0], at);  // it holds where it stopped
        QCOMPARE(stopped.fault, std::string("test stop"));
        drives.enable(0.2);
        (void)drives.read(0.25);
        drives.injectFault(3, "following error", 0.25);
        const auto fault = drives.read(0.3);
        QCOMPARE(fault.state, RobotState::Fault);
        QVERIFY(fault.fault.find("drive 4") != std::string::npos);
        QCOMPARE(fault.counters.emcy, 1U);
        // A non-finite setpoint is refused with a fault, never followed.
        drives.enable(0.3);
        (void)drives.read(0.35);
        JointArray bad = uniform(150.0);
        bad[1] = std::nan("");
        QCOMPARE(drives.write(bad, 0.35), devices::WriteStatus::BusError);
        QCOMPARE(drives.read(0.4).state, RobotState::Fault);
    }

    void startIsAboveTheSkinWherePlaced() {
        const sim::Subject subject;
        sim::VirtualPatient patient(
            subject, motion::makeGeometry({}),
            {.homeLateralMm = 4.0, .homeHeightMm = 0.0, .startLateralMm = 15.0, .startHeightMm = 12.0});
        const auto& c = patient.update(patient.startJoints(), 0.0);
        QVERIFY2(std::abs(c.indentationMm + 12.0) < 0.05, qPrintable(QString::number(c.indentationMm)));
        QCOMPARE(c.forceN, 0.0);
        QCOMPARE(c.contactFraction, 0.0);
        const auto expected = sim::probeOverCca(subject, 15.0, 12.0).patientFromProbe;
        QVERIFY((c.probe.patientFromProbe.translation() - expected.translation()).norm() < 1e-6);
        // Home, the workspace's centre, stands on the skin 4 mm lateral of the artery.
        const auto& h = patient.update(patient.homeJoints(), 0.01);
        QVERIFY2(std::abs(h.indentationMm) < 0.05, qPrintable(QString::number(h.indentationMm)));
    }

    void couplingPressesTheNeck_data() {
        QTest::addColumn<QString>("backend");
        QTest::newRow("sim") << "sim";
        QTest::newRow("canopen-sim") << "canopen-sim";
    }
    void couplingPressesTheNeck() {
        QFETCH(QString, backend);
        const sim::Subject subject;
        auto patient = std::make_shared<sim::VirtualPatient>(subject, motion::makeGeometry({}));
        sim::CoupledRobot robot(makeDrives(backend, patient->startJoints()), patient);
        QCOMPARE(QString::fromStdString(robot.backend()), backend);  // the engine sees the drives' name
        sim::SimUltrasoundSource ultrasound(subject);
        ultrasound.followRobot(patient);

        double t = 0.0;
        robot.enable(t);
        auto fb = hold(robot, t, patient->startJoints(), 0.3);
        QCOMPARE(fb.state, RobotState::Enabled);
        QVERIFY(fb.contactForceN.has_value());
        QCOMPARE(*fb.contactForceN, 0.0);
        auto frame = ultrasound.next();
        QCOMPARE(frame.status, devices::ReadStatus::Ok);
        QVERIFY2(cv::mean(frame.frame.grey)[0] < 5.0, "lifted off: air, a black image");

        // Press 5 mm into the skin at the same place.
        fb = hold(robot, t, jointsFor(*patient, sim::probeOverCca(subject, 15.0, -5.0)), 0.5);
        QCOMPARE(fb.state, RobotState::Enabled);
        const auto& c = patient->contact();
        QVERIFY2(std::abs(c.probe.patientFromProbe.translation().z() -
                          sim::probeOverCca(subject, 15.0, -5.0).patientFromProbe.translation().z()) < 0.01,
                 "the drives settle where they were sent");
        QCOMPARE(c.contactFraction, 1.0);
        const sim::TissueContact model;
        // The array lies along the (straight) neck, so the whole face is 5 mm in; settled, no damping is
        // left.
        QVERIFY2(std::abs(*fb.contactForceN - model.staticForceN(5.0)) < 0.05,
                 qPrintable(QString::number(*fb.contactForceN)));
        frame = ultrasound.next();
        QVERIFY2(ultrasound.lastFrame().contactFraction > 0.95, "in contact: tissue fills the image");
        QVERIFY(cv::mean(frame.frame.grey(ultrasound.lastFrame().imageArea))[0] > 20.0);
    }

    void theSkinDragsTheImageAlong() {
        // Pressed in, a scan 4 mm along the neck and back: the skin sticks, so over the tissue the probe
        // moved less than the drives did, and on return it images a little beside where it started.
        const sim::Subject subject;
        sim::VirtualPatient patient(subject, motion::makeGeometry({}));
        const auto at = [&](double alongMm, double heightMm) {
            sim::ProbePose p = sim::probeOverCca(subject, 15.0, heightMm);
            p.patientFromProbe.pretranslate(Eigen::Vector3d(0.0, alongMm, 0.0));
            return jointsFor(patient, p);
        };
        double t = 0.0;
        const auto move = [&](double fromMm, double toMm, double heightMm) {
            for (int k = 0; k <= 100; ++k, t += kCycleS) {
                (void)patient.update(at(fromMm + (toMm - fromMm) * k / 100.0, heightMm), t);
            }
        };
        move(0.0, 0.0, -5.0);
        const double startY = patient.contact().imaging.patientFromProbe.translation().y();
        move(0.0, 4.0, -5.0);
        const double outY = patient.contact().imaging.patientFromProbe.translation().y() - startY;
        move(4.0, 0.0, -5.0);
        const double backY = patient.contact().imaging.patientFromProbe.translation().y() - startY;
        qInfo("imaged travel %.2f mm out of 4 mm; %.2f mm off the start after the return", outY, backY);
        QVERIFY2(outY < 3.8 && outY > 2.0, qPrintable(QString::number(outY)));
        QVERIFY2(std::abs(backY) > 0.3 && std::abs(backY) < 2.0, qPrintable(QString::number(backY)));
        // Lifted off, the skin springs back: the image is where the drives are.
        move(0.0, 0.0, 3.0);
        QVERIFY((patient.contact().imaging.patientFromProbe.translation() -
                 patient.contact().probe.patientFromProbe.translation())
                    .norm() < 1e-9);
    }

    void theLimiterActsOnThePlantsForce() {
        const sim::Subject subject;
        const motion::Geometry geometry = motion::makeGeometry({});
        auto patient = std::make_shared<sim::VirtualPatient>(subject, geometry);
        sim::CoupledRobot robot(makeDrives("sim", patient->homeJoints()), patient);
        motion::SafetyLimiter limiter{motion::Kinematics(geometry),
                                      motion::defaultLimits(motion::Mechanism::Ups)};
        VirtualClock clock;
        runtime::ControlLoop loop(robot, limiter, clock, runtime::ControlSettings{.realtimePriority = false});
        robot.enable(0.0);
        double deadline = kCycleS;
        const auto cycle = [&] {
            clock.t = deadline;
            deadline = loop.runCycle(deadline, clock.t);
        };
        for (int k = 0; k < 40; ++k) {
            cycle();
        }
        QVERIFY(limiter.initialised());
        // Ask for 24 mm down from home: 12 mm into the skin, some 20 N by the tissue model; the limit is 12
        // N.
        Eigen::Isometry3d target = patient->kinematics().home();
        target.translation() += target.linear().col(2) * 24.0;
        double maxForce = 0.0;
        for (int k = 0; k < 1600; ++k) {
            loop.setTarget({.probe = target, .stampS = clock.t});
            cycle();
            maxForce = std::max(maxForce, patient->contact().forceN);
        }
        const double limitN = motion::defaultLimits(motion::Mechanism::Ups).maxForceN;
        qInfo("deepest press %.2f mm, max force %.2f N (limit %.1f N)", patient->contact().indentationMm,
              maxForce, limitN);
        QVERIFY2(maxForce > 0.8 * limitN, "the probe pressed as far as the force limit allows");
        QVERIFY2(maxForce < limitN * 1.1, qPrintable(QString::number(maxForce)));
        QCOMPARE(loop.stats().robot, RobotState::Enabled);
    }
};

QTEST_GUILESS_MAIN(TestSimPlant)
#include "test_sim_plant.moc"
