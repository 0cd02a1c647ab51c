#pragma once
// Structured logging with levels and named categories.
//
// Producers (any thread, the 200 Hz control thread included) format into a fixed-size record and hand it to a
// bounded lock-free queue: no lock, no allocation, no system call but an occasional futex wake. When the
// queue is full the record is dropped and counted, never waited for. One writer thread drains the queue into
// the sinks (stderr as text, the session file as JSON Lines).

#include <array>
#include <atomic>
#include <cstdarg>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

namespace sonopilot::log {

enum class Level : std::uint8_t { Trace, Debug, Info, Warn, Error };

[[nodiscard]] std::string_view levelName(Level level) noexcept;
[[nodiscard]] std::optional<Level> levelFromName(std::string_view name) noexcept;

struct Record {
    static constexpr std::size_t kCategorySize = 24;
    static constexpr std::size_t kMessageSize = 216;

    std::int64_t unixNs = 0;   ///< wall-clock time of the call, ns since the Unix epoch
    std::uint32_t thread = 0;  ///< small per-process thread number, 1 for the first thread that logged
    Level level = Level::Info;
    std::array<char, kCategorySize> category{};
    std::array<char, kMessageSize> message{};

    [[nodiscard]] std::string_view categoryView() const noexcept { return category.data(); }
    [[nodiscard]] std::string_view messageView() const noexcept { return message.data(); }
};

/// Bounded multi-producer multi-consumer queue of records (a sequence-numbered ring). Never blocks.
class RecordQueue {
public:
    explicit RecordQueue(std::size_t capacity);  ///< rounded up to a power of two, at least 2
    [[nodiscard]] bool tryPush(const Record& record) noexcept;
    [[nodiscard]] bool tryPop(Record& record) noexcept;
    [[nodiscard]] std::size_t capacity() const noexcept { return mask_ + 1; }

private:
    struct Cell {
        std::atomic<std::size_t> sequence{0};
        Record record;
    };
    std::unique_ptr<Cell[]> cells_;  // NOLINT(*-avoid-c-arrays): fixed ring allocated once
    std::size_t mask_;
    alignas(64) std::atomic<std::size_t> enqueuePos_{0};
    alignas(64) std::atomic<std::size_t> dequeuePos_{0};
};

class Sink {
public:
    Sink() = default;
    Sink(const Sink&) = delete;
    Sink& operator=(const Sink&) = delete;
    Sink(Sink&&) = delete;
    Sink& operator=(Sink&&) = delete;
    virtual ~Sink() = default;
    virtual void write(const Record& record) = 0;
    virtual void flush() {}
};

/// Text lines on stderr: `22:14:05.123 warn  devices: message`, for records at or above its own threshold.
class StderrSink final : public Sink {
public:
    explicit StderrSink(Level threshold = Level::Info) noexcept : threshold_(threshold) {}
    void setThreshold(Level threshold) noexcept { threshold_.store(threshold, std::memory_order_relaxed); }
    void write(const Record& record) override;
    void flush() override;

private:
    std::atomic<Level> threshold_;
};

/// JSON Lines in `dir/sonopilot.log`, rotated to `sonopilot.log.1` ... `.keep` when it would pass maxBytes.
class RotatingFileSink final : public Sink {
public:
    RotatingFileSink(std::filesystem::path dir, std::uintmax_t maxBytes,
                     int keep);  ///< throws on an unusable dir
    ~RotatingFileSink() override;
    RotatingFileSink(const RotatingFileSink&) = delete;
    RotatingFileSink& operator=(const RotatingFileSink&) = delete;
    RotatingFileSink(RotatingFileSink&&) = delete;
    RotatingFileSink& operator=(RotatingFileSink&&) = delete;

    void write(const Record& record) override;
    void flush() override;
    [[nodiscard]] std::filesystem::path path() const { return dir_ / "sonopilot.log"; }

private:
    void open();
    void rotate();
    std::filesystem::path dir_;
    std::uintmax_t maxBytes_;
    int keep_;
    std::FILE* file_ = nullptr;
    std::uintmax_t size_ = 0;
};

/// Formats one record as a JSON object (one line, no newline).
[[nodiscard]] std::string toJsonLine(const Record& record);

class Logger {
public:
    static constexpr std::size_t kDefaultCapacity = 16384;

    explicit Logger(std::size_t capacity = kDefaultCapacity);
    ~Logger();
    Logger(const Logger&) = delete;
    Logger& operator=(const Logger&) = delete;
    Logger(Logger&&) = delete;
    Logger& operator=(Logger&&) = delete;

    void addSink(std::shared_ptr<Sink> sink);
    void removeSink(const Sink* sink);
    void setLevel(Level level) noexcept { level_.store(level, std::memory_order_relaxed); }
    [[nodiscard]] Level level() const noexcept { return level_.load(std::memory_order_relaxed); }
    [[nodiscard]] bool enabled(Level level) const noexcept { return level >= this->level(); }

    /// Queues one record. Returns false when it was filtered out by level or dropped because the queue was
    /// full.
    bool log(Level level, std::string_view category, std::string_view message) noexcept;
    bool logf(Level level, std::string_view category, const char* format, ...) noexcept
        __attribute__((format(printf, 4, 5)));
    bool vlogf(Level level, std::string_view category, const char* format, std::va_list args) noexcept
        __attribute__((format(printf, 4, 0)));

    /// Starts the writer thread (idempotent). Without it records wait in the queue until flush().
    void start();
    /// Writes everything queued so far to the sinks and flushes them. Not for the real-time thread.
    void flush();

    [[nodiscard]] std::uint64_t accepted() const noexcept {
        return accepted_.load(std::memory_order_relaxed);
    }
    [[nodiscard]] std::uint64_t dropped() const noexcept { return dropped_.load(std::memory_order_relaxed); }
    [[nodiscard]] std::size_t capacity() const noexcept { return queue_.capacity(); }

private:
    bool push(Record& record) noexcept;
    void drainLocked();
    void run(const std::stop_token& stop);

    RecordQueue queue_;
    std::atomic<Level> level_{Level::Info};
    std::atomic<std::uint64_t> accepted_{0};
    std::atomic<std::uint64_t> dropped_{0};
    std::atomic<std::uint32_t> wakeups_{0};
    std::atomic<bool> writerAsleep_{false};  // producers make the wake-up system call only when it is set
    std::mutex sinksMutex_;                  // taken by the writer and by flush/addSink, never by producers
    std::vector<std::shared_ptr<Sink>> sinks_;
    std::jthread writer_;
};

/// The process-wide logger: a stderr sink and a running writer from first use.
[[nodiscard]] Logger& global();
/// The stderr sink of the global logger, whose threshold `log.stderr_level` sets.
[[nodiscard]] StderrSink& globalStderr();

/// A named category that logs to the global logger: `const log::Category kLog{"devices"};
/// kLog.log(Level::Warn, "%s", what)`.
class Category {
public:
    constexpr explicit Category(std::string_view name) noexcept : name_(name) {}
    [[nodiscard]] constexpr std::string_view name() const noexcept { return name_; }
    bool log(Level level, const char* format, ...) const noexcept __attribute__((format(printf, 3, 4)));

private:
    std::string_view name_;
};

/// Adds a sink to a logger for the lifetime of this object, and flushes before removing it.
class ScopedSink {
public:
    ScopedSink(Logger& logger, std::shared_ptr<Sink> sink);
    ~ScopedSink();
    ScopedSink(const ScopedSink&) = delete;
    ScopedSink& operator=(const ScopedSink&) = delete;
    ScopedSink(ScopedSink&&) = delete;
    ScopedSink& operator=(ScopedSink&&) = delete;

private:
    Logger& logger_;
    std::shared_ptr<Sink> sink_;
};

}  // namespace sonopilot::log
