// Kinematics of both parallel mechanisms: IK -> FK round trip over the workspace, the Jacobian against finite
// differences, singularity detection, and the geometry's configuration.
#include <random>

#include <QtTest>

#include "support/motion_rows.hpp"

#include "sonopilot/core/config.hpp"
#include "sonopilot/core/errors.hpp"
#include "sonopilot/core/units.hpp"
#include "sonopilot/motion/kinematics.hpp"
#include "sonopilot/motion/limits.hpp"

using namespace sonopilot;
using namespace sonopilot::motion;

using sonopilot::testing::addMechanismRows;

namespace {

Kinematics defaultKinematics(Mechanism mechanism) {
    GeometryParams p;
    p.mechanism = mechanism;
    return Kinematics(makeGeometry(p));
}

// A pose drawn over the whole default workspace: the box of +-25 mm and rotations up to 20 deg, with a
// quarter of the draws at the box's corners and the cone's edge.
Eigen::Isometry3d drawPose(const Kinematics& k, std::mt19937& rng, int n) {
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    Twist t;
    for (int i = 0; i < 3; ++i) {
        t[i] = n % 4 == 0 ? (u(rng) > 0 ? 25.0 : -25.0) : 25.0 * u(rng);
    }
    Eigen::Vector3d w(u(rng), u(rng), u(rng));
    w = w.normalized() * units::degToRad(20.0) * (n % 4 == 0 ? 1.0 : std::abs(u(rng)));
    t.tail<3>() = w;
    return applyTwist(k.home(), t);
}

}  // namespace

class TestMotionKinematics : public QObject {
    Q_OBJECT

private slots:
    void workspaceReachable_data() { addMechanismRows(); }
    void workspaceReachable() {
        QFETCH(Mechanism, mechanism);
        const Kinematics k = defaultKinematics(mechanism);
        std::mt19937 rng(7);
        for (int n = 0; n < 5000; ++n) {
            const Eigen::Isometry3d pose = drawPose(k, rng, n);
            const IkResult ik = k.inverse(pose);
            QCOMPARE(ik.status, IkStatus::Ok);
            QVERIFY2(k.withinJointRange(ik.joints), "the default workspace lies inside the actuator range");
            QVERIFY(k.condition(pose) < k.geometry().maxCondition);
        }
    }

    void roundTrip_data() { addMechanismRows(); }
    void roundTrip() {
        QFETCH(Mechanism, mechanism);
        const Kinematics k = defaultKinematics(mechanism);
        std::mt19937 rng(11);
        double worstMm = 0.0;
        double worstRad = 0.0;
        for (int n = 0; n < 1500; ++n) {
            const Eigen::Isometry3d pose = drawPose(k, rng, n);
            const IkResult ik = k.inverse(pose);
            QCOMPARE(ik.status, IkStatus::Ok);
            // Every third from home, the hardest start inside the workspace; the others from a guess a few mm
            // and degrees away, as the control loop has it (the previous cycle's pose).
            Twist nudge;
            for (int i = 0; i < 6; ++i) {
                nudge[i] = (i < 3 ? 3.0 : 0.05) * std::uniform_real_distribution<double>(-1.0, 1.0)(rng);
            }
            const FkResult fk =
                n % 3 == 0 ? k.forward(ik.joints) : k.forward(ik.joints, applyTwist(pose, nudge));
            QCOMPARE(fk.status, FkStatus::Ok);
            const Twist e = twistBetween(pose, fk.probe);
            worstMm = std::max(worstMm, e.head<3>().norm());
            worstRad = std::max(worstRad, e.tail<3>().norm());
        }
        QVERIFY2(worstMm < 1e-6, qPrintable(QString::number(worstMm)));
        QVERIFY2(worstRad < 1e-8, qPrintable(QString::number(worstRad)));
    }

    void jacobianMatchesFiniteDifferences_data() { addMechanismRows(); }
    void jacobianMatchesFiniteDifferences() {
        QFETCH(Mechanism, mechanism);
        const Kinematics k = defaultKinematics(mechanism);
        std::mt19937 rng(5);
        for (int n = 0; n < 200; ++n) {
            const Eigen::Isometry3d pose = drawPose(k, rng, n);
            const auto j = k.jacobian(pose);
            QVERIFY(j.has_value());
            constexpr double h = 1e-6;
            for (int c = 0; c < 6; ++c) {
                Twist step = Twist::Zero();
                step[c] = h;
                const Joints plus = k.inverse(applyTwist(pose, step)).joints;
                step[c] = -h;
                const Joints minus = k.inverse(applyTwist(pose, step)).joints;
                const Joints numeric = (plus - minus) / (2.0 * h);
                const double scale = std::max(1.0, j->col(c).cwiseAbs().maxCoeff());
                QVERIFY2((numeric - j->col(c)).cwiseAbs().maxCoeff() < 1e-5 * scale,
                         qPrintable(QString("column %1").arg(c)));
            }
        }
    }

    void detectsSingularity_data() { addMechanismRows(); }
    void detectsSingularity() {
        QFETCH(Mechanism, mechanism);
        const Kinematics k = defaultKinematics(mechanism);
        // Rotating the platform about z turns every leg towards the base plane (UPS) or the rods into line
        // with the cranks (RUS): the condition number grows without bound before the pose becomes
        // unreachable.
        double previous = k.condition(k.home());
        bool crossed = false;
        for (double deg = 0.0; deg <= 120.0; deg += 1.0) {
            Twist t = Twist::Zero();
            t[5] = units::degToRad(deg);
            const double c = k.condition(applyTwist(k.home(), t));
            if (c > k.geometry().maxCondition) {
                crossed = true;
                break;
            }
            QVERIFY(c >= previous * 0.98);
            previous = c;
        }
        QVERIFY2(crossed, "a large twist about z reaches the singularity limit");
        // A truly degenerate mechanism: every leg vertical and the platform the same size as the base. A
        // translation sideways is then not resisted, so the Jacobian is singular.
        if (mechanism == Mechanism::Ups) {
            GeometryParams p;
            p.platformRadiusMm = p.baseRadiusMm;
            p.basePairHalfDeg = 30.0;
            p.platformPairHalfDeg = 30.0;
            const Kinematics flat(makeGeometry(p));
            QVERIFY(flat.condition(flat.home()) > 1e6);
        }
    }

    void forwardReportsNonFiniteAndUnreachable() {
        const Kinematics k = defaultKinematics(Mechanism::Ups);
        Joints j = k.inverse(k.home()).joints;
        j[2] = std::numeric_limits<double>::quiet_NaN();
        QCOMPARE(k.forward(j).status, FkStatus::NonFinite);
        Eigen::Isometry3d far = k.home();
        far.translation().z() -= 1000.0;
        QCOMPARE(k.inverse(far).status, IkStatus::Ok);        // a UPS leg just gets long...
        QVERIFY(!k.withinJointRange(k.inverse(far).joints));  // ...beyond its stroke
        const Kinematics rus = defaultKinematics(Mechanism::Rus);
        const IkResult unreachable = rus.inverse(far);
        QCOMPARE(unreachable.status, IkStatus::Unreachable);
        QVERIFY(unreachable.failedLeg >= 0);
        Eigen::Isometry3d nan = k.home();
        nan.translation().x() = std::numeric_limits<double>::infinity();
        QCOMPARE(k.inverse(nan).status, IkStatus::NonFinite);
    }

    void configDefaultsAreTheBuiltInGeometry() {
        const Geometry fromConfig = motion::geometryFromConfig(config::Config{});
        const Geometry builtIn = makeGeometry(GeometryParams{});
        for (std::size_t i = 0; i < 6; ++i) {
            QVERIFY((fromConfig.baseAnchorsMm[i] - builtIn.baseAnchorsMm[i]).norm() < 1e-12);
            QVERIFY((fromConfig.platformAnchorsMm[i] - builtIn.platformAnchorsMm[i]).norm() < 1e-12);
        }
        QVERIFY(fromConfig.platformToProbe.isApprox(builtIn.platformToProbe, 1e-12));
        QCOMPARE(fromConfig.jointMax, builtIn.jointMax);
        QCOMPARE(fromConfig.maxCondition, builtIn.maxCondition);
        const SafetyLimits configured = limitsFromConfig(config::Config{}, Mechanism::Ups);
        const SafetyLimits defaults = defaultLimits(Mechanism::Ups);
        QCOMPARE(configured.translation.jerk, defaults.translation.jerk);
        QVERIFY(std::abs(configured.rotation.speed - defaults.rotation.speed) < 1e-12);
        QVERIFY(std::abs(configured.coneRad - defaults.coneRad) < 1e-12);
        QCOMPARE(configured.maxForceN, defaults.maxForceN);
    }

    void geometryFromConfig() {
        config::Config c;
        c.set("motion.mechanism=rus");
        c.set("motion.tool=0,0,-100,180,0,90");
        const Geometry g = motion::geometryFromConfig(c);
        QCOMPARE(g.mechanism, Mechanism::Rus);
        QVERIFY(std::abs(g.platformToProbe.translation().z() + 100.0) < 1e-12);
        QVERIFY((g.platformToProbe.linear().col(0) - Eigen::Vector3d(0, -1, 0)).norm() < 1e-12);
        config::Config bad;
        bad.set("motion.home_height_mm=10");
        bad.set("motion.ups.max_length_mm=20");
        QVERIFY_THROWS_EXCEPTION(ConfigError, (void)motion::geometryFromConfig(bad));
        config::Config fast;
        fast.set("safety.speed_mm_s=150");
        QVERIFY_THROWS_EXCEPTION(ConfigError, (void)limitsFromConfig(fast, Mechanism::Ups));
    }
};

QTEST_APPLESS_MAIN(TestMotionKinematics)
#include "test_motion_kinematics.moc"
