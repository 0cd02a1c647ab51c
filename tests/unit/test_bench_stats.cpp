#include <QtTest>

#include "sonopilot/bench/registry.hpp"
#include "sonopilot/bench/stats.hpp"

class TestBenchStats : public QObject {
    Q_OBJECT

private slots:
    void quantileByNearestRank_data() {
        QTest::addColumn<double>("q");
        QTest::addColumn<double>("expected");
        QTest::newRow("min") << 0.0 << 1.0;
        QTest::newRow("median") << 0.5 << 50.0;
        QTest::newRow("p99") << 0.99 << 99.0;
        QTest::newRow("max") << 1.0 << 100.0;
    }
    void quantileByNearestRank() {
        QFETCH(double, q);
        QFETCH(double, expected);
        std::vector<double> samples;
        for (int i = 100; i >= 1; --i) {
            samples.push_back(i);
        }
        QCOMPARE(sonopilot::bench::quantile(samples, q), expected);
    }
    void emptySamples() {
        std::vector<double> none;
        QCOMPARE(sonopilot::bench::quantile(none, 0.5), 0.0);
    }
    void registryFindsByName() {
        QVERIFY(!sonopilot::bench::all().empty());
        for (const auto& b : sonopilot::bench::all()) {
            QCOMPARE(sonopilot::bench::find(b.name), &b);
            QVERIFY(b.run != nullptr);
        }
        QVERIFY(sonopilot::bench::find("no-such-benchmark") == nullptr);
    }
};

QTEST_GUILESS_MAIN(TestBenchStats)
#include "test_bench_stats.moc"
