#include <cerrno>
#include <cstring>
#include <ctime>
#include <stdexcept>
#include <system_error>

#include <nlohmann/json.hpp>

#include "sonopilot/core/log.hpp"

namespace sonopilot::log {
namespace {

// "2026-12-12T22:14:05.123Z", or only "22:14:05.123" for terminal lines.
std::string formatTime(std::int64_t unixNs, bool withDate) {
    const std::time_t seconds = static_cast<std::time_t>(unixNs / 1'000'000'000);
    const auto millis = static_cast<int>((unixNs / 1'000'000) % 1000);
    std::tm utc{};
    gmtime_r(&seconds, &utc);
    std::array<char, 40> buf{};
    const std::size_t n =
        std::strftime(buf.data(), buf.size(), withDate ? "%Y-%m-%dT%H:%M:%S" : "%H:%M:%S", &utc);
    std::snprintf(buf.data() + n, buf.size() - n, withDate ? ".%03dZ" : ".%03d", millis);
    return buf.data();
}

}  // namespace

std::string toJsonLine(const Record& record) {
    const nlohmann::json line = {
        {"t", formatTime(record.unixNs, true)},
        {"level", levelName(record.level)},
        {"cat", record.categoryView()},
        {"thread", record.thread},
        {"msg", std::string(record.messageView())},
    };
    // Replace invalid UTF-8 instead of throwing: a log line must never take the writer down.
    return line.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

void StderrSink::write(const Record& record) {
    if (record.level < threshold_.load(std::memory_order_relaxed)) {
        return;
    }
    std::fprintf(stderr, "%s %-5s %.*s: %.*s\n", formatTime(record.unixNs, false).c_str(),
                 levelName(record.level).data(), static_cast<int>(record.categoryView().size()),
                 record.categoryView().data(), static_cast<int>(record.messageView().size()),
                 record.messageView().data());
}

void StderrSink::flush() {
    std::fflush(stderr);
}

RotatingFileSink::RotatingFileSink(std::filesystem::path dir, std::uintmax_t maxBytes, int keep)
    : dir_(std::move(dir)), maxBytes_(maxBytes), keep_(keep) {
    if (keep_ < 1 || maxBytes_ == 0) {
        throw std::invalid_argument("log file: keep must be >= 1 and the size limit > 0");
    }
    std::error_code ec;
    std::filesystem::create_directories(dir_, ec);
    if (ec) {
        throw std::runtime_error("log file: cannot create " + dir_.string() + ": " + ec.message());
    }
    open();
}

RotatingFileSink::~RotatingFileSink() {
    if (file_ != nullptr) {
        std::fclose(file_);
    }
}

void RotatingFileSink::open() {
    file_ = std::fopen(path().c_str(), "ab");
    if (file_ == nullptr) {
        throw std::runtime_error("log file: cannot open " + path().string() + ": " + std::strerror(errno));
    }
    std::error_code ec;
    size_ = std::filesystem::file_size(path(), ec);
    if (ec) {
        size_ = 0;
    }
}

void RotatingFileSink::rotate() {
    std::fclose(file_);
    file_ = nullptr;
    std::error_code ec;
    const auto numbered = [&](int i) { return dir_ / ("sonopilot.log." + std::to_string(i)); };
    std::filesystem::remove(numbered(keep_), ec);
    for (int i = keep_ - 1; i >= 1; --i) {
        std::filesystem::rename(numbered(i), numbered(i + 1), ec);  // a missing one is fine
    }
    std::filesystem::rename(path(), numbered(1), ec);
    open();
}

void RotatingFileSink::write(const Record& record) {
    const std::string line = toJsonLine(record) + "\n";
    if (size_ > 0 && size_ + line.size() > maxBytes_) {
        rotate();
    }
    std::fwrite(line.data(), 1, line.size(), file_);
    size_ += line.size();
}

void RotatingFileSink::flush() {
    std::fflush(file_);
}

}  // namespace sonopilot::log
