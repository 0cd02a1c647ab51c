#include <QCoreApplication>

#include "cli/command.hpp"
#include "sonopilot/core/errors.hpp"

namespace sonopilot::cli {
namespace {

const char* typeName(config::ValueType type) {
    switch (type) {
        case config::ValueType::Bool:
            return "bool";
        case config::ValueType::Integer:
            return "integer";
        case config::ValueType::Number:
            return "number";
        case config::ValueType::String:
            return "string";
        case config::ValueType::Choice:
            return "choice";
    }
    return "unknown";
}

class ConfigCommand final : public Command {
    Q_DECLARE_TR_FUNCTIONS(ConfigCommand)

public:
    QString name() const override { return QStringLiteral("config"); }
    QString summary() const override { return tr("Print the effective configuration or its schema."); }
    bool opensSession() const override { return false; }

    void addOptions(QCommandLineParser& parser) const override {
        parser.addOption(
            {"print", tr("Print the effective configuration (defaults, user file, --config, --set).")});
        parser.addOption(
            {"schema", tr("Print every key with its type, default and allowed values (Markdown table).")});
    }

    ExitCode run(const QCommandLineParser& parser, const QStringList& args, Context& context) override {
        if (!args.isEmpty()) {
            throw UsageError(tr("unexpected argument '%1'").arg(args.first()).toStdString());
        }
        if (parser.isSet(QStringLiteral("schema"))) {
            // The same Markdown table as docs/configuration.md, so the document can be regenerated from here.
            context.out << "| key | type | default | allowed | description |\n|---|---|---|---|---|\n";
            for (const auto& spec : config::Schema::builtin().keys()) {
                context.out << "| `" << QString::fromStdString(spec.key) << "` | " << typeName(spec.type)
                            << " | `" << QString::fromStdString(spec.defaultValue.dump()) << "` | "
                            << QString::fromStdString(spec.allowedText()) << " | "
                            << QString::fromStdString(spec.description) << " |\n";
            }
            return ExitCode::Ok;
        }
        if (!parser.isSet(QStringLiteral("print"))) {
            throw UsageError(tr("say what to do: --print or --schema").toStdString());
        }
        context.out << QString::fromStdString(context.config.effective().dump(2)) << "\n";
        return ExitCode::Ok;
    }
};

}  // namespace

std::unique_ptr<Command> makeConfigCommand() {
    return std::make_unique<ConfigCommand>();
}

}  // namespace sonopilot::cli
