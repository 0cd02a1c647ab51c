// The log queue under concurrent writers, overflow accounting, the writer thread, and the file sink's
// rotation.

#include <QTemporaryDir>
#include <QtTest>
#include <fstream>
#include <mutex>
#include <set>
#include <thread>

#include <nlohmann/json.hpp>

#include "sonopilot/core/log.hpp"

using namespace sonopilot::log;

namespace {

class CollectingSink final : public Sink {
public:
    void write(const Record& record) override {
        const std::lock_guard lock(mutex_);
        records_.push_back(record);
    }
    std::vector<Record> records() const {
        const std::lock_guard lock(mutex_);
        return records_;
    }
    std::size_t size() const {
        const std::lock_guard lock(mutex_);
        return records_.size();
    }

private:
    mutable std::mutex mutex_;
    std::vector<Record> records_;
};

// Messages are "<producer> <sequence>"; checks that each producer's records arrive once each and in order.
void verifyPerProducerOrder(const std::vector<Record>& records, int producers) {
    std::vector<long> last(static_cast<std::size_t>(producers), -1);
    for (const auto& r : records) {
        int p = -1;
        long seq = -1;
        QVERIFY(std::sscanf(r.message.data(), "%d %ld", &p, &seq) == 2);
        QVERIFY(p >= 0 && p < producers);
        QVERIFY2(seq > last[static_cast<std::size_t>(p)],
                 "a producer's records arrived out of order or twice");
        last[static_cast<std::size_t>(p)] = seq;
    }
}

}  // namespace

class TestLog : public QObject {
    Q_OBJECT

private slots:
    void concurrentWritersLoseNothingWhenTheQueueHoldsAll() {
        constexpr int kProducers = 4;
        constexpr int kEach = 5000;
        Logger logger(kProducers * kEach);  // room for everything: no drop is allowed
        auto sink = std::make_shared<CollectingSink>();
        logger.addSink(sink);
        {
            std::vector<std::jthread> threads;
            for (int p = 0; p < kProducers; ++p) {
                threads.emplace_back([&logger, p] {
                    for (int i = 0; i < kEach; ++i) {
                        QVERIFY(logger.logf(Level::Info, "test", "%d %d", p, i));
                    }
                });
            }
        }
        logger.flush();
        QCOMPARE(logger.dropped(), 0ULL);
        QCOMPARE(logger.accepted(), static_cast<unsigned long long>(kProducers * kEach));
        const auto records = sink->records();
        QCOMPARE(records.size(), static_cast<std::size_t>(kProducers * kEach));
        verifyPerProducerOrder(records, kProducers);
        std::set<std::uint32_t> threadsSeen;
        for (const auto& r : records) {
            threadsSeen.insert(r.thread);
        }
        QCOMPARE(threadsSeen.size(), static_cast<std::size_t>(kProducers));
    }

    void concurrentWritersWithRunningWriterAccountForEveryRecord() {
        constexpr int kProducers = 4;
        constexpr int kEach = 50000;
        Logger logger(256);  // small on purpose: some records may be dropped, none may vanish
        auto sink = std::make_shared<CollectingSink>();
        logger.addSink(sink);
        logger.start();
        std::atomic<long> refused{0};
        {
            std::vector<std::jthread> threads;
            for (int p = 0; p < kProducers; ++p) {
                threads.emplace_back([&, p] {
                    for (int i = 0; i < kEach; ++i) {
                        if (!logger.logf(Level::Info, "test", "%d %d", p, i)) {
                            refused.fetch_add(1);
                        }
                    }
                });
            }
        }
        logger.flush();
        QCOMPARE(logger.accepted() + logger.dropped(), static_cast<unsigned long long>(kProducers * kEach));
        QCOMPARE(static_cast<long>(logger.dropped()), refused.load());
        QCOMPARE(sink->size(), static_cast<std::size_t>(logger.accepted()));
        verifyPerProducerOrder(sink->records(), kProducers);
    }

    void fullQueueDropsAndCounts() {
        Logger logger(64);
        auto sink = std::make_shared<CollectingSink>();
        logger.addSink(sink);
        int queued = 0;
        for (int i = 0; i < 100; ++i) {
            queued += logger.logf(Level::Warn, "test", "%d %d", 0, i) ? 1 : 0;
        }
        QCOMPARE(queued, 64);
        QCOMPARE(logger.dropped(), 36ULL);
        logger.flush();
        QCOMPARE(sink->size(), 64U);
        QCOMPARE(std::string(sink->records().back().messageView()),
                 std::string("0 63"));                           // the oldest are kept
        QVERIFY(logger.log(Level::Warn, "test", "room again"));  // drained: accepted again
    }

    void writerThreadDeliversWithoutFlush() {
        Logger logger;
        auto sink = std::make_shared<CollectingSink>();
        logger.addSink(sink);
        logger.start();
        QVERIFY(logger.log(Level::Error, "control", "deadline missed"));
        QTRY_COMPARE_WITH_TIMEOUT(sink->size(), 1U, 5000);
        QCOMPARE(std::string(sink->records().front().categoryView()), std::string("control"));
    }

    void levelFilters() {
        Logger logger;
        auto sink = std::make_shared<CollectingSink>();
        logger.addSink(sink);
        logger.setLevel(Level::Warn);
        QVERIFY(!logger.log(Level::Info, "test", "hidden"));
        QVERIFY(!logger.logf(Level::Debug, "test", "%s", "hidden"));
        QVERIFY(logger.log(Level::Error, "test", "shown"));
        logger.flush();
        QCOMPARE(sink->size(), 1U);
        QCOMPARE(logger.accepted(), 1ULL);
        QCOMPARE(logger.dropped(), 0ULL);
    }

    void levelNamesRoundTrip() {
        for (const auto level : {Level::Trace, Level::Debug, Level::Info, Level::Warn, Level::Error}) {
            QCOMPARE(levelFromName(levelName(level)), std::optional<Level>(level));
        }
        QVERIFY(!levelFromName("verbose").has_value());
    }

    void longTextIsTruncatedNotOverrun() {
        Logger logger;
        auto sink = std::make_shared<CollectingSink>();
        logger.addSink(sink);
        const std::string longText(1000, 'x');
        QVERIFY(logger.log(Level::Info, std::string(100, 'c'), longText));
        QVERIFY(logger.logf(Level::Info, "test", "%s", longText.c_str()));
        logger.flush();
        for (const auto& r : sink->records()) {
            QCOMPARE(r.messageView().size(), Record::kMessageSize - 1);
        }
        QCOMPARE(sink->records().front().categoryView().size(), Record::kCategorySize - 1);
    }

    void jsonLineHasEveryField() {
        Record r;
        r.unixNs = 1'781'000'000'123'000'000LL;
        r.thread = 3;
        r.level = Level::Warn;
        std::snprintf(r.category.data(), r.category.size(), "devices");
        std::snprintf(r.message.data(), r.message.size(), "quote \" and \xff byte");
        const auto j = nlohmann::json::parse(toJsonLine(r));
        QCOMPARE(j.at("level").get<std::string>(), std::string("warn"));
        QCOMPARE(j.at("cat").get<std::string>(), std::string("devices"));
        QCOMPARE(j.at("thread").get<int>(), 3);
        QVERIFY(j.at("msg").get<std::string>().find("quote \" and") == 0);
        QCOMPARE(j.at("t").get<std::string>(), std::string("2026-06-09T10:13:20.123Z"));
    }

    void fileSinkRotatesAndKeepsN() {
        QTemporaryDir dir;
        const std::filesystem::path root = dir.path().toStdString();
        constexpr int kKeep = 3;
        constexpr std::uintmax_t kMax = 2048;
        {
            Logger logger;
            auto file = std::make_shared<RotatingFileSink>(root / "state", kMax, kKeep);
            logger.addSink(file);
            for (int i = 0; i < 200; ++i) {
                QVERIFY(logger.logf(Level::Info, "test", "%d %d", 0, i));
            }
            logger.flush();
        }
        QVERIFY(std::filesystem::exists(root / "state" / "sonopilot.log"));
        for (int i = 1; i <= kKeep; ++i) {
            QVERIFY(std::filesystem::exists(root / "state" / ("sonopilot.log." + std::to_string(i))));
        }
        QVERIFY(!std::filesystem::exists(root / "state" / ("sonopilot.log." + std::to_string(kKeep + 1))));
        // Every kept line is valid JSON, no file passes the limit, and the newest line is in the live file.
        long lastSeq = -1;
        for (int i = kKeep; i >= 0; --i) {
            const auto path = root / "state" /
                              (i == 0 ? std::string("sonopilot.log") : "sonopilot.log." + std::to_string(i));
            QVERIFY(std::filesystem::file_size(path) <= kMax);
            std::ifstream in(path);
            for (std::string line; std::getline(in, line);) {
                const auto j = nlohmann::json::parse(line);
                long seq = 0;
                int p = 0;
                QVERIFY(std::sscanf(j.at("msg").get<std::string>().c_str(), "%d %ld", &p, &seq) == 2);
                QVERIFY(seq > lastSeq);
                lastSeq = seq;
            }
        }
        QCOMPARE(lastSeq, 199L);
    }

    void fileSinkReportsUnusableDirectory() {
        QTemporaryDir dir;
        const std::filesystem::path blocker = std::filesystem::path(dir.path().toStdString()) / "file";
        std::ofstream(blocker) << "x";
        QVERIFY_THROWS_EXCEPTION(std::runtime_error, RotatingFileSink(blocker / "sub", 1024, 2));
    }

    void scopedSinkDetachesAndFlushes() {
        Logger logger;
        auto sink = std::make_shared<CollectingSink>();
        {
            const ScopedSink scoped(logger, sink);
            QVERIFY(logger.log(Level::Info, "test", "inside"));
        }
        QCOMPARE(sink->size(), 1U);  // flushed on the way out
        QVERIFY(logger.log(Level::Info, "test", "outside"));
        logger.flush();
        QCOMPARE(sink->size(), 1U);  // no longer attached
    }
};

QTEST_GUILESS_MAIN(TestLog)
#include "test_log.moc"
