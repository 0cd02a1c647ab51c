// Units, frame names and the state directory.

#include <QtTest>

#include "sonopilot/core/frames.hpp"
#include "sonopilot/core/paths.hpp"
#include "sonopilot/core/units.hpp"

using namespace sonopilot;

class TestCoreBasics : public QObject {
    Q_OBJECT

private slots:
    void conversions_data() {
        QTest::addColumn<double>("deg");
        QTest::addColumn<double>("rad");
        QTest::newRow("zero") << 0.0 << 0.0;
        QTest::newRow("right angle") << 90.0 << units::kPi / 2;
        QTest::newRow("negative") << -20.0 << -units::kPi / 9;
    }
    void conversions() {
        QFETCH(double, deg);
        QFETCH(double, rad);
        QVERIFY(qAbs(units::degToRad(deg) - rad) < 1e-12);
        QVERIFY(qAbs(units::radToDeg(rad) - deg) < 1e-12);
        QCOMPARE(units::msToS(5.0), 0.005);
        QCOMPARE(units::sToMs(0.005), 5.0);
        QCOMPARE(units::mToMm(0.038), 38.0);
        QCOMPARE(units::mmToM(38.0), 0.038);
    }

    void everyFrameHasAUniqueName() {
        const Frame all[] = {Frame::RobotBase, Frame::Platform, Frame::Probe,
                             Frame::Image,     Frame::Camera,   Frame::Patient};
        QSet<QString> names;
        for (const auto f : all) {
            const auto name = frameName(f);
            QVERIFY(name != "unknown");
            names.insert(QString::fromUtf8(name.data(), static_cast<qsizetype>(name.size())));
            QCOMPARE(frameFromName(name), std::optional<Frame>(f));
        }
        QCOMPARE(names.size(), 6);
        QVERIFY(!frameFromName("world").has_value());
    }

    void stateDirectoryFollowsXdg() {
        qputenv("XDG_STATE_HOME", "/tmp/state-test");
        QCOMPARE(stateDirectory().string(), std::string("/tmp/state-test/sonopilot"));
        qunsetenv("XDG_STATE_HOME");
        qputenv("HOME", "/home/op");
        QCOMPARE(stateDirectory().string(), std::string("/home/op/.local/state/sonopilot"));
    }
};

QTEST_GUILESS_MAIN(TestCoreBasics)
#include "test_core_basics.moc"
