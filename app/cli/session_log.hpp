#pragma once

#include <QString>
#include <memory>
#include <optional>

#include "sonopilot/core/config.hpp"
#include "sonopilot/core/log.hpp"

namespace sonopilot::cli {

/// While a job runs, the global logger also writes JSON Lines to a rotating file under the state directory
/// ($XDG_STATE_HOME/sonopilot/sonopilot.log). A directory that cannot be written is reported once on stderr
/// and the job goes on with stderr logging alone.
class SessionLog {
public:
    SessionLog(const config::Config& config, const QString& command);
    ~SessionLog();
    SessionLog(const SessionLog&) = delete;
    SessionLog& operator=(const SessionLog&) = delete;
    SessionLog(SessionLog&&) = delete;
    SessionLog& operator=(SessionLog&&) = delete;

private:
    std::optional<log::ScopedSink> sink_;
};

}  // namespace sonopilot::cli
