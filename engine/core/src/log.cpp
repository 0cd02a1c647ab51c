#include <algorithm>
#include <bit>
#include <chrono>
#include <cstdio>
#include <cstring>

#include "sonopilot/core/log.hpp"

namespace sonopilot::log {
namespace {

constexpr std::array<std::string_view, 5> kLevelNames{"trace", "debug", "info", "warn", "error"};

std::uint32_t threadNumber() noexcept {
    static std::atomic<std::uint32_t> next{0};
    thread_local const std::uint32_t number = next.fetch_add(1, std::memory_order_relaxed) + 1;
    return number;
}

template <std::size_t N>
void copyTruncated(std::array<char, N>& out, std::string_view text) noexcept {
    const std::size_t n = std::min(text.size(), N - 1);
    std::memcpy(out.data(), text.data(), n);
    out[n] = '\0';
}

void stamp(Record& record, Level level, std::string_view category) noexcept {
    record.unixNs = std::chrono::duration_cast<std::chrono::nanoseconds>(
                        std::chrono::system_clock::now().time_since_epoch())
                        .count();
    record.thread = threadNumber();
    record.level = level;
    copyTruncated(record.category, category);
}

}  // namespace

std::string_view levelName(Level level) noexcept {
    return kLevelNames.at(static_cast<std::size_t>(level));
}

std::optional<Level> levelFromName(std::string_view name) noexcept {
    for (std::size_t i = 0; i < kLevelNames.size(); ++i) {
        if (kLevelNames[i] == name) {
            return static_cast<Level>(i);
        }
    }
    return std::nullopt;
}

// The ring of D. Vyukov's bounded MPMC queue: each cell's sequence says whether it is free for the producer
// at that position (sequence == pos) or holds a record for the consumer (sequence == pos + 1).
RecordQueue::RecordQueue(std::size_t capacity)
    : cells_(std::make_unique<Cell[]>(std::bit_ceil(std::max<std::size_t>(capacity, 2)))),  // NOLINT
      mask_(std::bit_ceil(std::max<std::size_t>(capacity, 2)) - 1) {
    for (std::size_t i = 0; i <= mask_; ++i) {
        cells_[i].sequence.store(i, std::memory_order_relaxed);
    }
}

bool RecordQueue::tryPush(const Record& record) noexcept {
    std::size_t pos = enqueuePos_.load(std::memory_order_relaxed);
    while (true) {
        Cell& cell = cells_[pos & mask_];
        const std::size_t seq = cell.sequence.load(std::memory_order_acquire);
        const auto diff = static_cast<std::ptrdiff_t>(seq) - static_cast<std::ptrdiff_t>(pos);
        if (diff == 0) {
            if (enqueuePos_.compare_exchange_weak(pos, pos + 1, std::memory_order_relaxed)) {
                cell.record = record;
                cell.sequence.store(pos + 1, std::memory_order_release);
                return true;
            }
        } else if (diff < 0) {
            return false;  // full
        } else {
            pos = enqueuePos_.load(std::memory_order_relaxed);
        }
    }
}

bool RecordQueue::tryPop(Record& record) noexcept {
    std::size_t pos = dequeuePos_.load(std::memory_order_relaxed);
    while (true) {
        Cell& cell = cells_[pos & mask_];
        const std::size_t seq = cell.sequence.load(std::memory_order_acquire);
        const auto diff = static_cast<std::ptrdiff_t>(seq) - static_cast<std::ptrdiff_t>(pos + 1);
        if (diff == 0) {
            if (dequeuePos_.compare_exchange_weak(pos, pos + 1, std::memory_order_relaxed)) {
                record = cell.record;
                cell.sequence.store(pos + mask_ + 1, std::memory_order_release);
                return true;
            }
        } else if (diff < 0) {
            return false;  // empty
        } else {
            pos = dequeuePos_.load(std::memory_order_relaxed);
        }
    }
}

Logger::Logger(std::size_t capacity) : queue_(capacity) {}

Logger::~Logger() {
    if (writer_.joinable()) {
        writer_.request_stop();
        writer_.join();
    }
    flush();
}

void Logger::addSink(std::shared_ptr<Sink> sink) {
    const std::lock_guard lock(sinksMutex_);
    sinks_.push_back(std::move(sink));
}

void Logger::removeSink(const Sink* sink) {
    const std::lock_guard lock(sinksMutex_);
    drainLocked();
    for (const auto& s : sinks_) {
        if (s.get() == sink) {
            s->flush();
        }
    }
    std::erase_if(sinks_, [&](const std::shared_ptr<Sink>& s) { return s.get() == sink; });
}

bool Logger::push(Record& record) noexcept {
    if (!queue_.tryPush(record)) {
        dropped_.fetch_add(1, std::memory_order_relaxed);
        return false;
    }
    accepted_.fetch_add(1, std::memory_order_relaxed);
    // Sequentially consistent with the writer's "asleep" store: either the writer sees the new count before
    // it sleeps, or this thread sees it asleep and wakes it. No wake-up is lost, and none is paid for
    // needlessly.
    wakeups_.fetch_add(1, std::memory_order_seq_cst);
    if (writerAsleep_.load(std::memory_order_seq_cst)) {
        wakeups_.notify_one();
    }
    return true;
}

bool Logger::log(Level level, std::string_view category, std::string_view message) noexcept {
    if (!enabled(level)) {
        return false;
    }
    Record record;
    stamp(record, level, category);
    copyTruncated(record.message, message);
    return push(record);
}

bool Logger::logf(Level level, std::string_view category, const char* format, ...) noexcept {
    std::va_list args;
    va_start(args, format);
    const bool queued = vlogf(level, category, format, args);
    va_end(args);
    return queued;
}

bool Logger::vlogf(Level level, std::string_view category, const char* format, std::va_list args) noexcept {
    if (!enabled(level)) {
        return false;
    }
    Record record;
    stamp(record, level, category);
    std::vsnprintf(record.message.data(), record.message.size(), format, args);
    return push(record);
}

void Logger::start() {
    if (!writer_.joinable()) {
        writer_ = std::jthread([this](const std::stop_token& stop) { run(stop); });
    }
}

void Logger::drainLocked() {
    Record record;
    while (queue_.tryPop(record)) {
        for (const auto& sink : sinks_) {
            sink->write(record);
        }
    }
}

void Logger::flush() {
    const std::lock_guard lock(sinksMutex_);
    drainLocked();
    for (const auto& sink : sinks_) {
        sink->flush();
    }
}

void Logger::run(const std::stop_token& stop) {
    // Woken by producers through the atomic counter, and by the stop request through the same counter.
    const std::stop_callback wake(stop, [this] {
        wakeups_.fetch_add(1, std::memory_order_seq_cst);
        wakeups_.notify_all();
    });
    while (!stop.stop_requested()) {
        const auto seen = wakeups_.load(std::memory_order_seq_cst);
        flush();
        writerAsleep_.store(true, std::memory_order_seq_cst);
        wakeups_.wait(seen, std::memory_order_seq_cst);
        writerAsleep_.store(false, std::memory_order_seq_cst);
    }
}

namespace {
struct Global {
    std::shared_ptr<StderrSink> stderrSink = std::make_shared<StderrSink>();
    Logger logger;
    Global() {
        logger.addSink(stderrSink);
        logger.start();
    }
};
Global& globalInstance() {
    static Global instance;
    return instance;
}
}  // namespace

Logger& global() {
    return globalInstance().logger;
}
StderrSink& globalStderr() {
    return *globalInstance().stderrSink;
}

bool Category::log(Level level, const char* format, ...) const noexcept {
    std::va_list args;
    va_start(args, format);
    const bool queued = global().vlogf(level, name_, format, args);
    va_end(args);
    return queued;
}

ScopedSink::ScopedSink(Logger& logger, std::shared_ptr<Sink> sink) : logger_(logger), sink_(std::move(sink)) {
    logger_.addSink(sink_);
}

ScopedSink::~ScopedSink() {
    logger_.removeSink(sink_.get());
}

}  // namespace sonopilot::log
