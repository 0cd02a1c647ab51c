// How long a producer spends handing one record to the log queue, with a writer draining it concurrently: the
// cost the 200 Hz control thread pays for each log line, and the throughput before records are dropped.

#include <atomic>
#include <chrono>
#include <thread>

#include "sonopilot/bench/registry.hpp"
#include "sonopilot/bench/stats.hpp"
#include "sonopilot/core/log.hpp"

namespace sonopilot::bench {
namespace {

class CountingSink final : public log::Sink {
public:
    void write(const log::Record& record) override {
        bytes_ += record.messageView().size();
        ++count_;
    }
    [[nodiscard]] std::uint64_t count() const { return count_; }

private:
    std::uint64_t count_ = 0;
    std::uint64_t bytes_ = 0;
};

std::vector<Figure> runLog(const Options& options) {
    using Clock = std::chrono::steady_clock;
    constexpr int kProducers = 2;
    log::Logger logger;
    auto sink = std::make_shared<CountingSink>();
    logger.addSink(sink);
    logger.start();

    std::vector<std::vector<double>> latencies(kProducers);
    std::atomic<bool> go{false};
    const auto duration = std::chrono::duration<double>(options.seconds);
    {
        std::vector<std::jthread> producers;
        for (int p = 0; p < kProducers; ++p) {
            producers.emplace_back([&, p] {
                auto& mine = latencies[static_cast<std::size_t>(p)];
                mine.reserve(1U << 22U);
                while (!go.load(std::memory_order_acquire)) {
                    std::this_thread::yield();
                }
                const auto end = Clock::now() + duration;
                for (std::uint64_t i = 0; Clock::now() < end; ++i) {
                    const auto t0 = Clock::now();
                    logger.logf(log::Level::Info, "bench", "cycle %llu setpoint %.3f mm",
                                static_cast<unsigned long long>(i), 0.001 * static_cast<double>(i));
                    const auto t1 = Clock::now();
                    if (mine.size() < mine.capacity()) {
                        mine.push_back(std::chrono::duration<double, std::nano>(t1 - t0).count());
                    }
                }
            });
        }
        go.store(true, std::memory_order_release);
    }
    logger.flush();

    std::vector<double> all;
    for (auto& l : latencies) {
        all.insert(all.end(), l.begin(), l.end());
    }
    const double offered = static_cast<double>(logger.accepted() + logger.dropped());
    return {
        {"records_per_s", static_cast<double>(sink->count()) / options.seconds},
        {"offered_per_s", offered / options.seconds},
        {"dropped", static_cast<double>(logger.dropped())},
        {"push_p50_ns", quantile(all, 0.50)},
        {"push_p99_ns", quantile(all, 0.99)},
        {"push_max_ns", quantile(all, 1.0)},
    };
}

}  // namespace

Benchmark logBenchmark() {
    return {
        .name = "log",
        .description = "log queue: producer hand-off latency and drain throughput (2 producers, 1 writer)",
        .run = runLog};
}

}  // namespace sonopilot::bench
