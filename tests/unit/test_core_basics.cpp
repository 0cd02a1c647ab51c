// Units, frame names and the state directory.

#include <QtTest>

#include "sonopilot/core/frames.hpp"
#include "sonopilot/core/parse.hpp"
#include "sonopilot/core/paths.hpp"
#include "sonopilot/core/units.hpp"

using namespace sonopilot;

class TestCoreBasics : public QObject {
    Q_OBJECT

private slots:
    void sixNumbers_data() {
        QTest::addColumn<QString>("text");
        QTest::addColumn<bool>("valid");
        QTest::addColumn<double>("last");
        QTest::newRow("plain") << "0,0,-60,180,0,0" << true << 0.0;
        QTest::newRow("signs, exponent, blanks") << " +1, -2.5 ,3e1,4,5 , 6.25 " << true << 6.25;
        QTest::newRow("five") << "1,2,3,4,5" << false << 0.0;
        QTest::newRow("seven") << "1,2,3,4,5,6,7" << false << 0.0;
        QTest::newRow("empty field") << "1,,3,4,5,6" << false << 0.0;
        QTest::newRow("trailing comma") << "1,2,3,4,5,6," << false << 0.0;
        QTest::newRow("word") << "1,2,3,4,5,x" << false << 0.0;
        QTest::newRow("nan") << "1,2,3,4,5,nan" << false << 0.0;
        QTest::newRow("inf") << "1,2,3,4,5,inf" << false << 0.0;
        QTest::newRow("two signs") << "1,2,3,4,5,+-6" << false << 0.0;
        QTest::newRow("blank") << "" << false << 0.0;
    }
    void sixNumbers() {
        QFETCH(QString, text);
        QFETCH(bool, valid);
        QFETCH(double, last);
        const auto values = parseSixNumbers(text.toStdString());
        QCOMPARE(values.has_value(), valid);
        if (valid) {
            QCOMPARE((*values)[5], last);
        }
    }
    void otherCountsOfNumbers() {
        const auto two = parseNumbers<2>(" -6.5, 2 ");
        QVERIFY(two.has_value());
        QCOMPARE((*two)[0], -6.5);
        QCOMPARE((*two)[1], 2.0);
        QVERIFY(!parseNumbers<2>("6").has_value());
        QVERIFY(!parseNumbers<2>("6,1,2").has_value());
        QVERIFY(!parseNumbers<2>("nan,0").has_value());
        QVERIFY(!parseNumbers<1>("").has_value());
    }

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
