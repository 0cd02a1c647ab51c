#pragma once
// A `sonopilot` subcommand. The dispatcher parses the command line, loads the configuration and runs one
// command; it maps what escapes to an exit status (see ExitCode).

#include <QCommandLineParser>
#include <QString>
#include <QTextStream>
#include <memory>
#include <vector>

#include "sonopilot/core/config.hpp"

namespace sonopilot::cli {

enum class ExitCode : int {
    Ok = 0,         ///< the job succeeded
    JobFailed = 1,  ///< the job ran and failed (or a check it was asked to make did not pass)
    Usage = 2,      ///< bad command line or configuration; nothing was done
};

struct Context {
    const config::Config& config;
    QTextStream& out;
    QTextStream& err;
};

class Command {
public:
    Command() = default;
    Command(const Command&) = delete;
    Command& operator=(const Command&) = delete;
    Command(Command&&) = delete;
    Command& operator=(Command&&) = delete;
    virtual ~Command() = default;

    [[nodiscard]] virtual QString name() const = 0;
    [[nodiscard]] virtual QString summary() const = 0;
    /// Adds the command's own options and positional arguments (the global ones are already there).
    virtual void addOptions(QCommandLineParser& parser) const = 0;
    /// Jobs that do work open a session log; commands that only print do not.
    [[nodiscard]] virtual bool opensSession() const { return true; }
    /// `args` are the positional arguments after the command name. Throws UsageError for bad arguments.
    virtual ExitCode run(const QCommandLineParser& parser, const QStringList& args, Context& context) = 0;
};

std::unique_ptr<Command> makeConfigCommand();
std::unique_ptr<Command> makeBenchCommand();
std::unique_ptr<Command> makeSelfCheckCommand();
std::unique_ptr<Command> makeDetectCommand();
std::unique_ptr<Command> makeSimulateCommand();
std::unique_ptr<Command> makeScanCommand();

/// Runs `sonopilot` with the given arguments (argv[0] first) and returns the exit status.
int dispatch(const QStringList& arguments, QTextStream& out, QTextStream& err);

}  // namespace sonopilot::cli
