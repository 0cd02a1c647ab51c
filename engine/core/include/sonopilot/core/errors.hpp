#pragma once
// Typed exceptions thrown at API edges for misuse and configuration errors. The real-time path never throws:
// it returns [[nodiscard]] status values instead (see docs/architecture.md, "Errors").

#include <stdexcept>
#include <string>

namespace sonopilot {

/// A command line that cannot be understood: unknown option, missing argument, unknown subcommand.
class UsageError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

/// A configuration value that is rejected. Carries the key, the offending value and what is allowed.
class ConfigError : public std::runtime_error {
public:
    ConfigError(std::string key, std::string value, std::string allowed, std::string origin);

    [[nodiscard]] const std::string& key() const noexcept { return key_; }
    [[nodiscard]] const std::string& value() const noexcept { return value_; }
    [[nodiscard]] const std::string& allowed() const noexcept { return allowed_; }
    /// Which layer the value came from: "defaults", a file path, or "--set".
    [[nodiscard]] const std::string& origin() const noexcept { return origin_; }

private:
    std::string key_;
    std::string value_;
    std::string allowed_;
    std::string origin_;
};

/// A configuration file that is not valid JSON, with the 1-based line and column of the error.
class ConfigParseError : public std::runtime_error {
public:
    ConfigParseError(std::string file, int line, int column, const std::string& reason);

    [[nodiscard]] const std::string& file() const noexcept { return file_; }
    [[nodiscard]] int line() const noexcept { return line_; }
    [[nodiscard]] int column() const noexcept { return column_; }

private:
    std::string file_;
    int line_;
    int column_;
};

/// A device that cannot be opened or used (missing interface, unsupported protocol family, unreadable file).
class DeviceError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

}  // namespace sonopilot
