// The joystick through SDL's virtual joystick (no fake class): the deadband, the dead-man button, the game
// controller and plain joystick mappings, and in closed loop through the control loop, the limiter and the
// simulated CANopen drives: the probe moves at the mapped speed, stops within one cycle of the dead-man's
// release (or of the joystick going silent), and stays inside the limits when pushed against them.
#include <SDL.h>

#include <QtTest>

#include "sonopilot/core/config.hpp"
#include "sonopilot/devices/joystick.hpp"
#include "sonopilot/devices/sdl_joystick.hpp"
#include "sonopilot/devices/simulated_can_bus.hpp"
#include "sonopilot/runtime/control_loop.hpp"
#include "sonopilot/runtime/joints.hpp"

using namespace sonopilot;
using namespace sonopilot::devices;

namespace {

constexpr double kCycle = 0.005;

Sint16 raw(double fraction) {
    return static_cast<Sint16>(std::lround(fraction * 32767.0));
}

// A virtual device attached for the test's lifetime.
class VirtualStick {
public:
    VirtualStick(SDL_JoystickType type, int axes, int buttons) {
        index_ = SDL_JoystickAttachVirtual(type, axes, buttons, 0);
        if (index_ < 0) {
            qFatal("SDL_JoystickAttachVirtual: %s", SDL_GetError());
        }
        handle_ = SDL_JoystickOpen(index_);  // the handle the Set* calls need; SDL counts the opens
    }
    ~VirtualStick() {
        SDL_JoystickClose(handle_);
        SDL_JoystickDetachVirtual(index_);
    }
    VirtualStick(const VirtualStick&) = delete;
    VirtualStick& operator=(const VirtualStick&) = delete;
    VirtualStick(VirtualStick&&) = delete;
    VirtualStick& operator=(VirtualStick&&) = delete;

    void axis(int a, double fraction) { SDL_JoystickSetVirtualAxis(handle_, a, raw(fraction)); }
    void button(int b, bool down) { SDL_JoystickSetVirtualButton(handle_, b, down ? 1 : 0); }
    [[nodiscard]] int index() const { return index_; }

private:
    int index_ = -1;
    SDL_Joystick* handle_ = nullptr;
};

}  // namespace

class TestJoystick : public QObject {
    Q_OBJECT

private slots:
    void deadband_data() {
        QTest::addColumn<double>("axis");
        QTest::addColumn<double>("expected");
        QTest::newRow("rest") << 0.0 << 0.0;
        QTest::newRow("inside the deadband") << 0.09 << 0.0;
        QTest::newRow("inside, negative") << -0.1 << 0.0;
        QTest::newRow("halfway beyond it") << 0.55 << 0.5;
        QTest::newRow("full, negative") << -1.0 << -1.0;
        QTest::newRow("beyond full travel") << 1.5 << 1.0;
        QTest::newRow("not a number") << std::numeric_limits<double>::quiet_NaN() << 0.0;
    }
    void deadband() {
        QFETCH(double, axis);
        QFETCH(double, expected);
        QVERIFY(std::abs(applyDeadband(axis, 0.1) - expected) < 1e-12);
    }

    void plainJoystickMapping() {
        const SdlJoystickSystem sdl;
        VirtualStick stick(SDL_JOYSTICK_TYPE_UNKNOWN, 6, 4);
        SdlJoystick joystick(stick.index());
        QVERIFY(!joystick.isGameController());
        const JoystickMapping m;
        stick.axis(0, 0.05);   // inside the deadband
        stick.axis(1, -0.55);  // stick up half-way beyond the deadband: +y at half speed
        stick.axis(5, 1.0);
        JoystickSample s = joystick.read(m);
        QVERIFY(s.connected);
        QVERIFY(!s.deadman);
        QCOMPARE(velocityFrom(s, m), ProbeVelocity{});  // no dead-man: nothing moves whatever the sticks say
        stick.button(m.deadmanButton, true);
        s = joystick.read(m);
        QVERIFY(s.deadman);
        const ProbeVelocity v = velocityFrom(s, m);
        QCOMPARE(v[0], 0.0);
        QVERIFY(std::abs(v[1] - 0.5 * m.maxSpeedMmPerS) < 1e-3);
        QVERIFY(std::abs(v[5] - m.maxAngularRadPerS) < 1e-9);
    }

    void gameControllerMapping() {
        const SdlJoystickSystem sdl;
        VirtualStick stick(SDL_JOYSTICK_TYPE_GAMECONTROLLER, SDL_CONTROLLER_AXIS_MAX,
                           SDL_CONTROLLER_BUTTON_MAX);
        SdlJoystick joystick(stick.index());
        QVERIFY(joystick.isGameController());
        const JoystickMapping m;
        stick.axis(SDL_CONTROLLER_AXIS_TRIGGERRIGHT, 1.0);  // into the skin
        stick.button(SDL_CONTROLLER_BUTTON_LEFTSHOULDER, true);
        stick.button(SDL_CONTROLLER_BUTTON_A, true);
        const ProbeVelocity v = velocityFrom(joystick.read(m), m);
        QVERIFY(std::abs(v[2] - m.maxSpeedMmPerS) < 1e-3);
        QVERIFY(std::abs(v[5] + m.maxAngularRadPerS) < 1e-9);
        stick.button(SDL_CONTROLLER_BUTTON_A, false);
        QCOMPARE(velocityFrom(joystick.read(m), m), ProbeVelocity{});
    }

    void mappingFromConfig() {
        config::Config c;
        c.set("devices.joystick.deadband=0.2");
        c.set("devices.joystick.max_speed_mm_s=5");
        c.set("devices.joystick.max_angular_deg_s=20");
        c.set("devices.joystick.deadman_button=3");
        const JoystickMapping m = joystickMappingFromConfig(c);
        QCOMPARE(m.deadband, 0.2);
        QCOMPARE(m.maxSpeedMmPerS, 5.0);
        QVERIFY(std::abs(m.maxAngularRadPerS - units::degToRad(20.0)) < 1e-12);
        QCOMPARE(m.deadmanButton, 3);
    }

    // In closed loop: the joystick read each cycle and handed to the control loop, as the joystick thread
    // does.
    void closedLoopDeadmanAndLimits() {
        const SdlJoystickSystem sdl;
        VirtualStick stick(SDL_JOYSTICK_TYPE_UNKNOWN, 6, 4);
        SdlJoystick joystick(stick.index());
        const JoystickMapping mapping;

        SimulatedCanRobot robot;
        motion::SafetyLimiter limiter(motion::Kinematics(motion::makeGeometry({})),
                                      motion::defaultLimits(motion::Mechanism::Ups));
        robot.placeAt(runtime::toArray(limiter.kinematics().inverse(limiter.kinematics().home()).joints));
        SteadyClock unused;
        runtime::ControlLoop loop(robot, limiter, unused,
                                  runtime::ControlSettings{.realtimePriority = false});
        double t = 0.0;
        double deadline = kCycle;
        const auto cycle = [&](bool readStick) {
            t = deadline;
            if (readStick) {
                const JoystickSample s = joystick.read(mapping);
                loop.setJog({.velocity = velocityFrom(s, mapping), .deadman = s.deadman, .stampS = t});
            }
            deadline = loop.runCycle(deadline, t);
            return loop.lastOutput().setpoint;
        };
        robot.enable(t);
        for (int k = 0; k < 200 && !limiter.initialised(); ++k) {
            cycle(true);
        }
        QVERIFY(limiter.initialised());

        // Full travel on axis 0 with the dead-man held: the probe moves along its array (probe x) at 10 mm/s.
        stick.axis(0, 1.0);
        stick.button(mapping.deadmanButton, true);
        const Eigen::Isometry3d start = cycle(true);
        Eigen::Isometry3d p = start;
        for (int k = 0; k < 200; ++k) {  // 1 s
            p = cycle(true);
        }
        QVERIFY(loop.stats().manual);
        const Eigen::Vector3d moved = start.linear().transpose() * (p.translation() - start.translation());
        QVERIFY2(moved.x() > 8.0 && moved.x() < 10.0 + 1e-6, qPrintable(QString::number(moved.x())));
        QVERIFY(std::abs(moved.y()) < 1e-6 && std::abs(moved.z()) < 1e-6);

        // Release: the setpoint does not move again from the release cycle on.
        stick.button(mapping.deadmanButton, false);
        const Eigen::Isometry3d released = cycle(true);
        QVERIFY(!loop.stats().manual);
        QVERIFY((loop.lastOutput().reasons & motion::bit(motion::Reason::Hold)) != 0);
        for (int k = 0; k < 20; ++k) {
            QVERIFY(cycle(true).isApprox(released, 1e-12));
        }

        // A joystick that goes silent while the dead-man is held stops the probe once its command is stale.
        stick.button(mapping.deadmanButton, true);
        for (int k = 0; k < 20; ++k) {
            cycle(true);
        }
        const double silentAt = t;
        Eigen::Isometry3d last = cycle(false);
        while (loop.stats().manual && t - silentAt < 1.0) {
            last = cycle(false);
        }
        QVERIFY(!loop.stats().manual);
        QVERIFY(t - silentAt <= runtime::ControlSettings{}.jogTimeoutS + 2 * kCycle);
        QVERIFY(cycle(false).isApprox(last, 1e-12));

        // Held against the workspace edge for 5 s: clamped there, never beyond, never a rejection.
        for (int k = 0; k < 1000; ++k) {
            p = cycle(true);
            const Eigen::Vector3d offset = p.translation() - limiter.kinematics().home().translation();
            QVERIFY(offset.cwiseAbs().maxCoeff() <= limiter.limits().workspaceHalfMm);
        }
        const Eigen::Vector3d edge = p.translation() - limiter.kinematics().home().translation();
        QVERIFY(edge.cwiseAbs().maxCoeff() >
                limiter.limits().workspaceHalfMm - 1.0);  // it did reach the edge
        QCOMPARE(loop.stats().limiterRejections, 0U);
        // And leaving the edge responds at once: the jog target did not wind up beyond it.
        stick.axis(0, -1.0);
        for (int k = 0; k < 40; ++k) {
            cycle(true);
        }
        const Eigen::Vector3d back = cycle(true).translation() - limiter.kinematics().home().translation();
        QVERIFY2(back.cwiseAbs().maxCoeff() < edge.cwiseAbs().maxCoeff() - 0.5,
                 qPrintable(QString("from %1 mm to %2 mm").arg(edge.x()).arg(back.x())));
    }
};

QTEST_APPLESS_MAIN(TestJoystick)
#include "test_joystick.moc"
