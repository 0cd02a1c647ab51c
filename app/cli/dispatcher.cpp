#include <QCoreApplication>
#include <QStringList>

#include "cli/command.hpp"
#include "cli/session_log.hpp"
#include "sonopilot/core/errors.hpp"
#include "sonopilot/core/log.hpp"
#include "sonopilot/version.hpp"

namespace sonopilot::cli {
namespace {

class Dispatcher {
    Q_DECLARE_TR_FUNCTIONS(Dispatcher)

public:
    Dispatcher(QTextStream& out, QTextStream& err) : out_(out), err_(err) {
        commands_.push_back(makeConfigCommand());
        commands_.push_back(makeBenchCommand());
        commands_.push_back(makeSelfCheckCommand());
        commands_.push_back(makeDetectCommand());
        commands_.push_back(makeSimulateCommand());
        commands_.push_back(makeScanCommand());
    }

    int run(const QStringList& arguments) {
        const int commandIndex = findCommandIndex(arguments);
        Command* command = nullptr;
        if (commandIndex > 0) {
            command = findCommand(arguments.at(commandIndex));
            if (command == nullptr) {
                return usageError(tr("unknown command '%1'").arg(arguments.at(commandIndex)));
            }
        }

        QCommandLineParser parser;
        parser.setSingleDashWordOptionMode(QCommandLineParser::ParseAsLongOptions);
        addGlobalOptions(parser);
        if (command != nullptr) {
            parser.addPositionalArgument(command->name(), command->summary());
            command->addOptions(parser);
        } else {
            parser.addPositionalArgument(tr("command"), tr("one of: %1").arg(commandNames().join(", ")));
        }
        if (!parser.parse(arguments)) {
            return usageError(parser.errorText());
        }
        if (parser.isSet(QStringLiteral("version"))) {
            out_ << "sonopilot " << kVersion << " (" << kBuildType << ")\n";
            return static_cast<int>(ExitCode::Ok);
        }
        if (parser.isSet(QStringLiteral("help")) || command == nullptr) {
            printHelp(parser, command);
            return static_cast<int>(ExitCode::Ok);
        }
        return runCommand(*command, parser);
    }

private:
    // The subcommand is the first argument that is neither an option nor the value of a global option.
    static int findCommandIndex(const QStringList& arguments) {
        for (int i = 1; i < arguments.size(); ++i) {
            const QString& a = arguments.at(i);
            if (a == QLatin1String("--config") || a == QLatin1String("--set")) {
                ++i;
            } else if (!a.startsWith('-')) {
                return i;
            }
        }
        return -1;
    }

    Command* findCommand(const QString& name) const {
        for (const auto& c : commands_) {
            if (c->name() == name) {
                return c.get();
            }
        }
        return nullptr;
    }

    QStringList commandNames() const {
        QStringList names;
        for (const auto& c : commands_) {
            names << c->name();
        }
        return names;
    }

    static void addGlobalOptions(QCommandLineParser& parser) {
        parser.addOption({{"h", "help"}, tr("Show help for sonopilot or for a command.")});
        parser.addOption({"version", tr("Print the version and exit.")});
        parser.addOption({"config", tr("Read configuration from <file>, over the user file."), tr("file")});
        parser.addOption({"set", tr("Override one configuration key (repeatable)."), tr("key=value")});
    }

    void printHelp(const QCommandLineParser& parser, const Command* command) {
        if (command != nullptr) {
            out_ << tr("Usage: sonopilot %1 [options]").arg(command->name()) << "\n"
                 << command->summary() << "\n";
        } else {
            out_ << tr("Sonopilot: robot-assisted carotid ultrasound console.") << "\n";
            out_ << tr("Usage: sonopilot [options] <command> [command options]") << "\n\n";
            out_ << tr("Commands:") << "\n";
            for (const auto& c : commands_) {
                out_ << "  " << c->name().leftJustified(12) << c->summary() << "\n";
            }
            out_ << "\n" << tr("Run 'sonopilot <command> --help' for a command's options.") << "\n";
        }
        // The option table, without Qt's own usage line.
        const QString text = parser.helpText();
        const auto optionsAt = text.indexOf(QLatin1String("\nOptions:"));
        out_ << (optionsAt >= 0 ? text.mid(optionsAt) : text);
    }

    int usageError(const QString& message) {
        err_ << "sonopilot: " << message << "\n" << tr("Try 'sonopilot --help'.") << "\n";
        return static_cast<int>(ExitCode::Usage);
    }

    int runCommand(Command& command, const QCommandLineParser& parser) {
        const QString prefix = "sonopilot " + command.name() + ": ";
        try {
            config::Sources sources;
            sources.userFile = config::userConfigPath();
            if (parser.isSet(QStringLiteral("config"))) {
                sources.configFile = parser.value(QStringLiteral("config")).toStdString();
            }
            for (const auto& s : parser.values(QStringLiteral("set"))) {
                sources.sets.push_back(s.toStdString());
            }
            const auto config = config::Config::load(sources);
            log::global().setLevel(*log::levelFromName(config.getString("log.level")));
            log::globalStderr().setThreshold(*log::levelFromName(config.getString("log.stderr_level")));

            Context context{config, out_, err_};
            QStringList positional = parser.positionalArguments();
            positional.removeFirst();  // the command name
            std::optional<SessionLog> session;
            if (command.opensSession()) {
                session.emplace(config, command.name());
            }
            return static_cast<int>(command.run(parser, positional, context));
        } catch (const ConfigError& e) {
            err_ << prefix << e.what() << "\n";
            return static_cast<int>(ExitCode::Usage);
        } catch (const ConfigParseError& e) {
            err_ << prefix << e.what() << "\n";
            return static_cast<int>(ExitCode::Usage);
        } catch (const UsageError& e) {
            err_ << prefix << e.what() << "\n"
                 << tr("Try 'sonopilot %1 --help'.").arg(command.name()) << "\n";
            return static_cast<int>(ExitCode::Usage);
        } catch (const std::exception& e) {
            err_ << prefix << tr("error: %1").arg(QString::fromUtf8(e.what())) << "\n";
            return static_cast<int>(ExitCode::JobFailed);
        }
    }

    QTextStream& out_;
    QTextStream& err_;
    std::vector<std::unique_ptr<Command>> commands_;
};

}  // namespace

int dispatch(const QStringList& arguments, QTextStream& out, QTextStream& err) {
    Dispatcher dispatcher(out, err);
    const int code = dispatcher.run(arguments);
    out.flush();
    err.flush();
    return code;
}

}  // namespace sonopilot::cli
