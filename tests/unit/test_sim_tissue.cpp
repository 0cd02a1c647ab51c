// The probe-on-neck contact model: the force-indentation curve, its hysteresis, and the skin's stick-slip
// friction that makes a scan-and-return miss its starting point.

#include <QtTest>

#include "sonopilot/sim/tissue_contact.hpp"

using sonopilot::sim::TissueContact;

class TestSimTissue : public QObject {
    Q_OBJECT

private slots:
    void forceGrowsAndStiffensWithIndentation() {
        const TissueContact contact;
        QCOMPARE(contact.staticForceN(0.0), 0.0);
        QCOMPARE(contact.staticForceN(-2.0), 0.0);  // lifted off
        double previous = 0.0;
        double previousSlope = 0.0;
        for (double d = 1.0; d <= 8.0; d += 1.0) {
            const double f = contact.staticForceN(d);
            QVERIFY(f > previous);
            QVERIFY(f - previous > previousSlope);  // stiffening
            previousSlope = f - previous;
            previous = f;
        }
        // The 7 mm IJV press needs a force a probe holder gives, under the usual 10 N limit.
        QVERIFY(contact.staticForceN(7.0) > 4.0 && contact.staticForceN(7.0) < 10.0);
    }

    void pressingAndReleasingTraceAHysteresisLoop() {
        TissueContact contact;
        constexpr double dt = 0.005;
        std::vector<double> loading;
        std::vector<double> unloading;
        for (int i = 0; i <= 200; ++i) {  // 0 to 6 mm over a second
            loading.push_back(contact.update(0.03 * i, {0.0, 0.0}, dt).normalForceN);
        }
        for (int i = 200; i >= 0; --i) {
            unloading.push_back(contact.update(0.03 * i, {0.0, 0.0}, dt).normalForceN);
        }
        std::reverse(unloading.begin(), unloading.end());
        double area = 0.0;
        for (std::size_t i = 1; i + 1 < loading.size(); ++i) {
            QVERIFY(loading[i] > unloading[i]);  // more force pressing in than letting go, at the same depth
            area += (loading[i] - unloading[i]) * 0.03;
        }
        QVERIFY2(area > 0.1, qPrintable(QString::number(area)));  // N mm of energy lost per cycle
        QCOMPARE(contact.update(-1.0, {0.0, 0.0}, dt).normalForceN, 0.0);
    }

    void skinSticksThenSlidesSoAScanAndReturnMissesItsStart() {
        TissueContact contact;
        constexpr double dt = 0.005;
        (void)contact.update(4.0, {0.0, 0.0}, dt);  // press, then hold the depth
        (void)contact.update(4.0, {0.0, 0.0}, dt);
        // A small move: the skin sticks and is dragged along, a spring-like shear force resists.
        auto s = contact.update(4.0, {0.3, 0.0}, dt);
        QVERIFY(!s.sliding);
        QCOMPARE(s.skinDragMm.x(), 0.3);
        QVERIFY(s.shearForceN.x() < 0.0);
        // Far: it slides, the shear capped at mu F.
        for (int i = 1; i <= 100; ++i) {
            s = contact.update(4.0, {0.1 * i, 0.0}, dt);
        }
        QVERIFY(s.sliding);
        QVERIFY(std::abs(s.shearForceN.norm() - 0.25 * s.normalForceN) < 1e-9);
        // Back to the start: the skin is now dragged the other way, so the probe is not over the same tissue.
        for (int i = 100; i >= 0; --i) {
            s = contact.update(4.0, {0.1 * i, 0.0}, dt);
        }
        QVERIFY2(s.skinDragMm.x() < -0.5, qPrintable(QString::number(s.skinDragMm.x())));
        // Lifting off releases the skin.
        QCOMPARE(contact.update(-0.5, {0.0, 0.0}, dt).skinDragMm.norm(), 0.0);
    }
};

QTEST_GUILESS_MAIN(TestSimTissue)
#include "test_sim_tissue.moc"
