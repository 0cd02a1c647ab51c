#include "cli/session_log.hpp"

#include <QString>

#include "sonopilot/core/paths.hpp"

namespace sonopilot::cli {
namespace {
const log::Category kLog{"session"};
}

SessionLog::SessionLog(const config::Config& config, const QString& command) {
    const auto dir = stateDirectory();
    try {
        auto file = std::make_shared<log::RotatingFileSink>(
            dir, static_cast<std::uintmax_t>(config.getInt("log.file_max_kib")) * 1024U,
            static_cast<int>(config.getInt("log.file_count")));
        sink_.emplace(log::global(), std::move(file));
        kLog.log(log::Level::Info, "session started: %s (log %s)", command.toUtf8().constData(),
                 (dir / "sonopilot.log").c_str());
    } catch (const std::exception& e) {
        kLog.log(log::Level::Warn, "no session log file, stderr only: %s", e.what());
    }
}

SessionLog::~SessionLog() {
    if (sink_) {
        kLog.log(log::Level::Info, "session ended");
    }
    log::global().flush();
}

}  // namespace sonopilot::cli
