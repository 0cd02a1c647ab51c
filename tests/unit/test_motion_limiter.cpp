// The safety limiter: a property test over 10^6 random, NaN, Inf, step and clock-fault inputs asserting that
// every setpoint it lets through respects every limit; the fail-closed cases one by one; and that ordinary
// motion is never rejected.
#include <random>

#include <QtTest>

#include "support/motion_rows.hpp"

#include "sonopilot/core/units.hpp"
#include "sonopilot/motion/safety_limiter.hpp"

using namespace sonopilot;
using namespace sonopilot::motion;

using sonopilot::testing::addMechanismRows;

namespace {

constexpr double kDt = 0.005;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();
// The limits the limiter's own clamping and rate limiting are meant to satisfy by construction.
constexpr std::uint32_t kOwnLimits =
    bit(Reason::Workspace) | bit(Reason::Orientation) | bit(Reason::Indentation) | bit(Reason::Speed) |
    bit(Reason::Acceleration) | bit(Reason::Jerk) | bit(Reason::JointRate) | bit(Reason::JointRange) |
    bit(Reason::Singular) | bit(Reason::Unreachable);

SafetyLimiter makeLimiter(Mechanism mechanism) {
    GeometryParams p;
    p.mechanism = mechanism;
    SafetyLimiter limiter(Kinematics(makeGeometry(p)), defaultLimits(mechanism));
    if (!limiter.reset(limiter.kinematics().home(), 0.0)) {
        qFatal("home is not a valid start");
    }
    return limiter;
}

Eigen::Isometry3d offset(const SafetyLimiter& l, double x, double y, double z, double rz = 0.0) {
    Twist t = Twist::Zero();
    t << x, y, z, 0.0, 0.0, rz;
    return applyTwist(l.kinematics().home(), t);
}

// An independent check of one setpoint against every limit: the position and rotation relative to home are
// computed here, not taken from the limiter; rates are finite differences of consecutive setpoints.
class Checker {
public:
    explicit Checker(const SafetyLimiter& l) : l_(l), home_(l.kinematics().home()), prev_(home_) {
        q_ = l.kinematics().inverse(home_).joints;
    }

    // Returns an empty string when the output is correct.
    QString check(const LimiterInput& in, const LimiterOutput& out) {
        const bool clockAdvances = std::isfinite(in.tS) && in.tS >= lastT_ + l_.limits().minCycleGapS;
        const double dt = clockAdvances ? in.tS - lastT_ : 0.0;
        if (clockAdvances) {
            lastT_ = in.tS;
        }
        const Eigen::Isometry3d& s = out.setpoint;
        if (!s.matrix().allFinite() || !out.joints.allFinite()) {
            return "non-finite setpoint";
        }
        const Eigen::Vector3d p = s.translation() - home_.translation();
        const Eigen::AngleAxisd r(s.linear() * home_.linear().transpose());
        const SafetyLimits& lim = l_.limits();
        if ((p.array().abs() > lim.workspaceHalfMm + 1e-9).any()) {
            return "outside the workspace";
        }
        if (r.angle() > lim.coneRad + 1e-9) {
            return "outside the cone";
        }
        const IkResult ik = l_.kinematics().inverse(s);
        if (ik.status != IkStatus::Ok || (ik.joints - out.joints).cwiseAbs().maxCoeff() > 1e-9) {
            return "joints do not match the pose";
        }
        if (!l_.kinematics().withinJointRange(out.joints)) {
            return "actuator range";
        }
        if (!(l_.kinematics().condition(s) <= l_.kinematics().geometry().maxCondition)) {
            return "singularity";
        }
        if (l_.skinContact() && l_.skinContact()->depthMm(s.translation()) > lim.maxIndentationMm + 1e-9) {
            return "indentation";
        }
        const bool moved = !s.isApprox(prev_, 1e-15);
        if (out.verdict == Verdict::Rejected || (out.reasons & bit(Reason::Hold)) != 0) {
            if (moved) {
                return "a rejected command moved";
            }
            toRest(s, out.joints);
            return {};
        }
        if (dt <= 0.0) {
            return "let through without a valid clock";
        }
        if (in.measured) {
            for (int i = 0; i < 6; ++i) {
                const double m = (*in.measured)[i];
                const auto& g = l_.kinematics().geometry();
                if ((m > g.jointMax[i] && !(out.joints[i] < m && out.joints[i] < q_[i])) ||
                    (m < g.jointMin[i] && !(out.joints[i] > m && out.joints[i] > q_[i]))) {
                    return "moved an out-of-range actuator further out";
                }
            }
        }
        if (in.forceN && *in.forceN > lim.maxForceN && moved) {
            const Eigen::Vector3d out3 =
                l_.skinContact() ? l_.skinContact()->outwardNormal : Eigen::Vector3d(-prev_.linear().col(2));
            if (!((s.translation() - prev_.translation()).dot(out3) > 0.0)) {
                return "pressed further in over the force limit";
            }
        }
        Twist x;
        x.head<3>() = p;
        x.tail<3>() = r.axis() * r.angle();
        const Twist v = (x - x_) / dt;
        const Twist a = (v - v_) / dt;
        const Twist j = (a - a_) / dt;
        const Joints qd = (out.joints - q_) / dt;
        const Joints qdd = (qd - qd_) / dt;
        const Joints qddd = (qdd - qdd_) / dt;
        for (const int g : {0, 3}) {
            const RateLimits& c = g == 0 ? lim.translation : lim.rotation;
            if (!within(v.segment<3>(g).norm(), c.speed) || !within(a.segment<3>(g).norm(), c.accel) ||
                !within(j.segment<3>(g).norm(), c.jerk)) {
                return QString("Cartesian rate, group %1: v %2 a %3 j %4")
                    .arg(g)
                    .arg(v.segment<3>(g).norm())
                    .arg(a.segment<3>(g).norm())
                    .arg(j.segment<3>(g).norm());
            }
        }
        for (int i = 0; i < 6; ++i) {
            if (!within(qd[i], lim.joint.speed) || !within(qdd[i], lim.joint.accel) ||
                !within(qddd[i], lim.joint.jerk)) {
                return QString("joint rate, joint %1").arg(i);
            }
        }
        x_ = x;
        v_ = v;
        a_ = a;
        q_ = out.joints;
        qd_ = qd;
        qdd_ = qdd;
        prev_ = s;
        return {};
    }

private:
    static bool within(double value, double limit) { return std::abs(value) <= limit * (1.0 + 1e-6) + 1e-6; }
    void toRest(const Eigen::Isometry3d& s, const Joints& q) {
        v_.setZero();
        a_.setZero();
        qd_.setZero();
        qdd_.setZero();
        q_ = q;
        prev_ = s;
        x_.head<3>() = s.translation() - home_.translation();
        const Eigen::AngleAxisd r(s.linear() * home_.linear().transpose());
        x_.tail<3>() = r.axis() * r.angle();
    }

    const SafetyLimiter& l_;
    Eigen::Isometry3d home_;
    Eigen::Isometry3d prev_;
    double lastT_ = 0.0;
    Twist x_ = Twist::Zero();
    Twist v_ = Twist::Zero();
    Twist a_ = Twist::Zero();
    Joints q_;
    Joints qd_ = Joints::Zero();
    Joints qdd_ = Joints::Zero();
};

// Draws inputs of every kind: targets near and far (up to twice the workspace), steps, slow ramps, NaN and
// Inf in any element, matrices that are not rotations, clocks that stall, run backwards, jump or turn NaN,
// measurements out of range or non-finite, forces over the limit, and skin contact planes appearing.
class InputGenerator {
public:
    InputGenerator(const SafetyLimiter& l, unsigned seed)
        : l_(l), rng_(seed), target_(l.kinematics().home()) {}

    LimiterInput next(SafetyLimiter& limiter) {
        LimiterInput in;
        const double dice = uniform(0.0, 1.0);
        // Clock.
        t_ += kDt * uniform(0.6, 1.4);
        in.tS = t_;
        if (dice < 0.01) {
            in.tS = t_ - kDt * uniform(0.0, 3.0);  // no advance, or backwards
        } else if (dice < 0.015) {
            in.tS = kNaN;
        } else if (dice < 0.02) {
            t_ += uniform(0.02, 0.2);  // a stall: the gap is stale
            in.tS = t_;
        }
        // Target: keep, step, or ramp.
        const double kind = uniform(0.0, 1.0);
        if (kind < 0.02) {
            target_ = randomPose(2.0);
        } else if (kind < 0.05) {
            target_ = randomPose(0.3);
        } else if (kind < 0.5) {
            Twist step;
            for (int i = 0; i < 6; ++i) {
                step[i] = (i < 3 ? 0.3 : 0.005) * uniform(-1.0, 1.0);
            }
            target_ = applyTwist(target_, step);
        }
        in.target = target_;
        const double poison = uniform(0.0, 1.0);
        if (poison < 0.01) {
            in.target.matrix()(pick(3), pick(4)) = poison < 0.005 ? kNaN : (poison < 0.0075 ? kInf : -kInf);
        } else if (poison < 0.015) {
            in.target.linear() *= 1.01;  // not a rotation
        }
        // Measurement: mostly near the setpoint, sometimes out of range or non-finite.
        if (uniform(0.0, 1.0) < 0.7) {
            Joints m = limiter.kinematics().inverse(limiter.setpoint()).joints;
            const auto& g = limiter.kinematics().geometry();
            const double r = uniform(0.0, 1.0);
            if (r < 0.03) {
                const int i = pick(6);
                m[i] = uniform(0.0, 1.0) < 0.5
                           ? g.jointMax[i] + uniform(0.0, 0.1) * (g.jointMax[i] - g.jointMin[i])
                           : g.jointMin[i] - uniform(0.0, 0.1) * (g.jointMax[i] - g.jointMin[i]);
            } else if (r < 0.035) {
                m[pick(6)] = kNaN;
            }
            in.measured = m;
        }
        // Force.
        const double f = uniform(0.0, 1.0);
        if (f < 0.3) {
            in.forceN = uniform(0.0, 2.0 * limiter.limits().maxForceN);
        } else if (f < 0.302) {
            in.forceN = kInf;
        }
        // Skin contact appears at the current setpoint (where the probe is when it first touches), or goes.
        const double c = uniform(0.0, 1.0);
        if (c < 0.002) {
            Eigen::Vector3d normal = -limiter.setpoint().linear().col(2);
            normal += 0.3 * Eigen::Vector3d(uniform(-1, 1), uniform(-1, 1), uniform(-1, 1));
            limiter.setSkinContact(SkinContact{limiter.setpoint().translation(), normal.normalized()});
        } else if (c < 0.003) {
            limiter.setSkinContact(std::nullopt);
        }
        return in;
    }

private:
    double uniform(double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(rng_); }
    int pick(int n) { return std::uniform_int_distribution<int>(0, n - 1)(rng_); }
    Eigen::Isometry3d randomPose(double scale) {
        Twist t;
        for (int i = 0; i < 3; ++i) {
            t[i] = scale * l_.limits().workspaceHalfMm * uniform(-1.0, 1.0);
        }
        Eigen::Vector3d w(uniform(-1, 1), uniform(-1, 1), uniform(-1, 1));
        t.tail<3>() = w.normalized() * scale * l_.limits().coneRad * uniform(0.0, 1.0);
        return applyTwist(l_.kinematics().home(), t);
    }

    const SafetyLimiter& l_;
    std::mt19937 rng_;
    double t_ = 0.0;
    Eigen::Isometry3d target_;
};

}  // namespace

class TestMotionLimiter : public QObject {
    Q_OBJECT

private slots:
    // 5 x 10^5 inputs per mechanism: 10^6 in all.
    void everySetpointRespectsEveryLimit_data() { addMechanismRows(); }
    void everySetpointRespectsEveryLimit() {
        QFETCH(Mechanism, mechanism);
        SafetyLimiter limiter = makeLimiter(mechanism);
        Checker checker(limiter);
        InputGenerator inputs(limiter, mechanism == Mechanism::Ups ? 1U : 2U);
        std::array<long, 3> verdicts{};
        long ownOutputRejected = 0;
        for (long n = 0; n < 500000; ++n) {
            const LimiterInput in = inputs.next(limiter);
            const LimiterOutput out = limiter.limit(in);
            const QString problem = checker.check(in, out);
            if (!problem.isEmpty()) {
                QFAIL(qPrintable(QString("input %1 (%2): %3")
                                     .arg(n)
                                     .arg(QString::fromStdString(reasonsText(out.reasons)), problem)));
            }
            ++verdicts[static_cast<std::size_t>(out.verdict)];
            QVERIFY((out.verdict == Verdict::Rejected) == (out.rejectedFor != 0));
            ownOutputRejected += (out.rejectedFor & kOwnLimits) != 0;
        }
        qInfo("passed %ld, limited %ld, rejected %ld", verdicts[0], verdicts[1], verdicts[2]);
        // Both paths were exercised, and the limiter never had to reject the output of its own clamping and
        // rate limiting: its rejections all came from the faults the inputs carried.
        QVERIFY(verdicts[1] > 0 && verdicts[2] > 0);
        QCOMPARE(ownOutputRejected, 0L);
    }

    // Ordinary motion (finite targets, a steady clock) is rate-limited but never rejected, and it settles.
    void stepsAreFollowedWithoutRejection_data() { addMechanismRows(); }
    void stepsAreFollowedWithoutRejection() {
        QFETCH(Mechanism, mechanism);
        SafetyLimiter limiter = makeLimiter(mechanism);
        std::mt19937 rng(3);
        std::uniform_real_distribution<double> u(-1.0, 1.0);
        double t = 0.0;
        for (int step = 0; step < 60; ++step) {
            Twist goal;
            for (int i = 0; i < 6; ++i) {
                goal[i] =
                    (i < 3 ? 30.0 : 0.3) * u(rng);  // partly outside the workspace: clamped, not rejected
            }
            const Eigen::Isometry3d target = applyTwist(limiter.kinematics().home(), goal);
            LimiterOutput out;
            for (int cycle = 0; cycle < 600; ++cycle) {
                t += kDt;
                out = limiter.limit({.tS = t, .target = target});
                QVERIFY2(out.verdict != Verdict::Rejected, reasonsText(out.reasons).c_str());
            }
            // Settled on the clamped target within 3 s, to well under the encoder's resolution.
            const Twist x = limiter.coordinates(out.setpoint);
            const Twist again =
                limiter.coordinates(limiter.limit({.tS = t += kDt, .target = target}).setpoint);
            QVERIFY((again - x).head<3>().cwiseAbs().maxCoeff() < 1e-4);
            QVERIFY(x.head<3>().cwiseAbs().maxCoeff() <= limiter.limits().workspaceHalfMm);
        }
    }

    void reachesAnInsideTargetExactly() {
        SafetyLimiter limiter = makeLimiter(Mechanism::Ups);
        const Eigen::Isometry3d target = offset(limiter, 5.0, -3.0, 2.0, 0.1);
        double t = 0.0;
        LimiterOutput out;
        for (int cycle = 0; cycle < 400; ++cycle) {
            out = limiter.limit({.tS = t += kDt, .target = target});
        }
        QCOMPARE(out.verdict, Verdict::Passed);
        QCOMPARE(out.reasons, 0U);
        QVERIFY(out.setpoint.isApprox(target, 1e-6));
    }

    void failsClosed_data() {
        QTest::addColumn<int>("fault");
        QTest::addColumn<std::uint32_t>("reason");
        QTest::newRow("NaN target") << 0 << bit(Reason::NonFinite);
        QTest::newRow("Inf target") << 1 << bit(Reason::NonFinite);
        QTest::newRow("not a rotation") << 2 << bit(Reason::InvalidPose);
        QTest::newRow("dt zero") << 3 << bit(Reason::BadClock);
        QTest::newRow("dt negative") << 4 << bit(Reason::BadClock);
        QTest::newRow("dt 50 us") << 9 << bit(Reason::BadClock);
        QTest::newRow("NaN clock") << 5 << bit(Reason::BadClock);
        QTest::newRow("stale clock") << 6 << bit(Reason::StaleClock);
        QTest::newRow("NaN measurement") << 7 << bit(Reason::NonFinite);
        QTest::newRow("NaN force") << 8 << bit(Reason::NonFinite);
    }
    void failsClosed() {
        QFETCH(int, fault);
        QFETCH(std::uint32_t, reason);
        SafetyLimiter limiter = makeLimiter(Mechanism::Ups);
        double t = 0.0;
        const Eigen::Isometry3d target = offset(limiter, 10.0, 0.0, 0.0);
        for (int cycle = 0; cycle < 20; ++cycle) {  // moving, so that "no motion" is a real change
            QVERIFY(limiter.limit({.tS = t += kDt, .target = target}).verdict != Verdict::Rejected);
        }
        const Eigen::Isometry3d before = limiter.setpoint();
        LimiterInput in{.tS = t + kDt, .target = target};
        switch (fault) {
            case 0:
                in.target.translation().y() = kNaN;
                break;
            case 1:
                in.target.linear()(1, 1) = kInf;
                break;
            case 2:
                in.target.linear() *= 2.0;
                break;
            case 3:
                in.tS = t;
                break;
            case 4:
                in.tS = t - kDt;
                break;
            case 5:
                in.tS = kNaN;
                break;
            case 6:
                in.tS = t + 0.5;
                break;
            case 7:
                in.measured = Joints::Constant(kNaN);
                break;
            case 8:
                in.forceN = kNaN;
                break;
            default:
                in.tS = t + 50e-6;
                break;
        }
        const LimiterOutput out = limiter.limit(in);
        QCOMPARE(out.verdict, Verdict::Rejected);
        QVERIFY2((out.reasons & reason) != 0, reasonsText(out.reasons).c_str());
        QVERIFY(out.setpoint.isApprox(before, 1e-15));
        // Afterwards it starts again from rest: the next step is a jerk-limited start, not a jump.
        const double last = std::isfinite(in.tS) && in.tS >= t + limiter.limits().minCycleGapS ? in.tS : t;
        const LimiterOutput next = limiter.limit({.tS = last + kDt, .target = target});
        QVERIFY(next.verdict != Verdict::Rejected);
        const double jerkStep = limiter.limits().translation.jerk * kDt * kDt * kDt;
        QVERIFY((next.setpoint.translation() - before.translation()).norm() <= jerkStep * 1.0001);
    }

    void notInitialisedMeansNoMotion() {
        GeometryParams p;
        SafetyLimiter limiter(Kinematics(makeGeometry(p)), defaultLimits(Mechanism::Ups));
        const LimiterOutput out = limiter.limit({.tS = 1.0, .target = limiter.kinematics().home()});
        QCOMPARE(out.verdict, Verdict::Rejected);
        QCOMPARE(out.reasons, bit(Reason::NotInitialised));
        QVERIFY(!limiter.reset(offset(limiter, 100.0, 0.0, 0.0), 0.0));  // outside the workspace: refused
        QVERIFY(!limiter.initialised());
    }

    void clampsIntoWorkspaceConeAndIndentation_data() {
        QTest::addColumn<int>("what");
        QTest::addColumn<std::uint32_t>("reason");
        QTest::newRow("workspace") << 0 << bit(Reason::Workspace);
        QTest::newRow("cone") << 1 << bit(Reason::Orientation);
        QTest::newRow("indentation") << 2 << bit(Reason::Indentation);
    }
    void clampsIntoWorkspaceConeAndIndentation() {
        QFETCH(int, what);
        QFETCH(std::uint32_t, reason);
        SafetyLimiter limiter = makeLimiter(Mechanism::Ups);
        Eigen::Isometry3d target = offset(limiter, 60.0, 0.0, 0.0);
        if (what == 1) {
            target = offset(limiter, 0.0, 0.0, 0.0, units::degToRad(45.0));
        } else if (what == 2) {
            // Skin 2 mm below the probe; the target 30 mm into the neck (probe z is base -z at home).
            const Eigen::Vector3d down = limiter.kinematics().home().linear().col(2);
            limiter.setSkinContact(SkinContact{limiter.setpoint().translation() + 2.0 * down, -down});
            target = offset(limiter, 0.0, 0.0, -30.0);
        }
        double t = 0.0;
        LimiterOutput out;
        for (int cycle = 0; cycle < 1000; ++cycle) {
            out = limiter.limit({.tS = t += kDt, .target = target});
            QVERIFY(out.verdict == Verdict::Limited);
            QVERIFY2((out.reasons & reason) != 0, reasonsText(out.reasons).c_str());
        }
        const Twist x = limiter.coordinates(out.setpoint);
        const SafetyLimits& lim = limiter.limits();
        if (what == 0) {
            QVERIFY(std::abs(x[0] - (lim.workspaceHalfMm - lim.marginMm)) < 1e-3);
        } else if (what == 1) {
            QVERIFY(std::abs(x.tail<3>().norm() - (lim.coneRad - lim.marginRad)) < 1e-5);
        } else {
            const double depth = limiter.skinContact()->depthMm(out.setpoint.translation());
            QVERIFY(std::abs(depth - (lim.maxIndentationMm - lim.marginMm)) < 1e-3);
        }
    }

    void actuatorBeyondRangeOnlyMovesBack() {
        SafetyLimiter limiter = makeLimiter(Mechanism::Ups);
        const auto& g = limiter.kinematics().geometry();
        Joints measured = limiter.kinematics().inverse(limiter.setpoint()).joints;
        measured[0] = g.jointMax[0] + 1.0;  // leg 1 measured 1 mm past its end
        // A target that lengthens leg 1 further is refused...
        const Joints home = limiter.kinematics().inverse(limiter.kinematics().home()).joints;
        Eigen::Isometry3d lengthen;
        Eigen::Isometry3d shorten;
        for (const double dz : {-5.0, 5.0}) {
            const Eigen::Isometry3d probe = offset(limiter, 0.0, 0.0, dz);
            const bool longer = limiter.kinematics().inverse(probe).joints[0] > home[0];
            (longer ? lengthen : shorten) = probe;
        }
        const LimiterOutput out = limiter.limit({.tS = kDt, .target = lengthen, .measured = measured});
        QCOMPARE(out.verdict, Verdict::Rejected);
        QVERIFY((out.reasons & bit(Reason::ActuatorOutOfRange)) != 0);
        // ...one that shortens it is let through, because the commanded leg is inside the measurement.
        const LimiterOutput back = limiter.limit({.tS = 2 * kDt, .target = shorten, .measured = measured});
        QVERIFY(back.verdict != Verdict::Rejected);
    }

    void overForceOnlyRelieves() {
        SafetyLimiter limiter = makeLimiter(Mechanism::Ups);
        const Eigen::Vector3d beam = limiter.kinematics().home().linear().col(2);
        limiter.setSkinContact(SkinContact{limiter.setpoint().translation(), -beam});
        const double overN = limiter.limits().maxForceN + 1.0;
        const Eigen::Isometry3d deeper = offset(limiter, 0.0, 0.0, -5.0);  // base -z: along the beam
        const LimiterOutput in = limiter.limit({.tS = kDt, .target = deeper, .forceN = overN});
        QCOMPARE(in.verdict, Verdict::Rejected);
        QVERIFY((in.reasons & bit(Reason::Force)) != 0);
        const LimiterOutput out =
            limiter.limit({.tS = 2 * kDt, .target = offset(limiter, 0.0, 0.0, 5.0), .forceN = overN});
        QVERIFY(out.verdict != Verdict::Rejected);
        // Under the limit, pressing in is allowed again.
        const LimiterOutput ok = limiter.limit({.tS = 3 * kDt, .target = deeper, .forceN = 1.0});
        QVERIFY(ok.verdict != Verdict::Rejected);
    }

    void holdStopsAtOnce() {
        SafetyLimiter limiter = makeLimiter(Mechanism::Rus);
        double t = 0.0;
        for (int cycle = 0; cycle < 100; ++cycle) {
            (void)limiter.limit({.tS = t += kDt, .target = offset(limiter, 20.0, 0.0, 0.0)});
        }
        const Eigen::Isometry3d moving = limiter.setpoint();
        const LimiterOutput held = limiter.hold(t += kDt);
        QVERIFY((held.reasons & bit(Reason::Hold)) != 0);
        QVERIFY(held.setpoint.isApprox(moving, 1e-15));
    }

    void reasonsAreNamed() {
        QCOMPARE(reasonsText(0), std::string("none"));
        QCOMPARE(reasonsText(bit(Reason::Workspace) | bit(Reason::Jerk)), std::string("workspace, jerk"));
    }
};

QTEST_APPLESS_MAIN(TestMotionLimiter)
#include "test_motion_limiter.moc"
