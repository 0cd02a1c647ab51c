#include <QCoreApplication>

#include <nlohmann/json.hpp>

#include "cli/command.hpp"
#include "sonopilot/bench/registry.hpp"
#include "sonopilot/core/errors.hpp"

namespace sonopilot::cli {
namespace {

class BenchCommand final : public Command {
    Q_DECLARE_TR_FUNCTIONS(BenchCommand)

public:
    QString name() const override { return QStringLiteral("bench"); }
    QString summary() const override { return tr("Run a benchmark and print its figures."); }

    void addOptions(QCommandLineParser& parser) const override {
        parser.addPositionalArgument(tr("name"), tr("The benchmark to run (see --list)."), tr("NAME"));
        parser.addOption({"list", tr("List the benchmarks.")});
        parser.addOption({"json", tr("Print the figures as one JSON object.")});
        parser.addOption(
            {"seconds", tr("Length of timed loops (default: the benchmark's own, see --list)."), tr("s")});
    }

    ExitCode run(const QCommandLineParser& parser, const QStringList& args, Context& context) override {
        if (parser.isSet(QStringLiteral("list"))) {
            for (const auto& b : bench::all()) {
                context.out << QString::fromStdString(b.name).leftJustified(12)
                            << QString::fromStdString(b.description) << "\n";
            }
            return ExitCode::Ok;
        }
        if (args.size() != 1) {
            throw UsageError(tr("give exactly one benchmark name, or --list").toStdString());
        }
        const auto* benchmark = bench::find(args.first().toStdString());
        if (benchmark == nullptr) {
            throw UsageError(tr("unknown benchmark '%1'").arg(args.first()).toStdString());
        }
        bool ok = true;
        const double seconds = parser.isSet(QStringLiteral("seconds"))
                                   ? parser.value(QStringLiteral("seconds")).toDouble(&ok)
                                   : benchmark->defaultSeconds;
        if (!ok || !(seconds > 0.0) || seconds > 3600.0) {
            throw UsageError(tr("--seconds: '%1' is not a duration in (0, 3600]")
                                 .arg(parser.value("seconds"))
                                 .toStdString());
        }
        const auto figures = benchmark->run(bench::Options{.seconds = seconds});
        if (parser.isSet(QStringLiteral("json"))) {
            nlohmann::json object = {{"benchmark", benchmark->name}};
            for (const auto& f : figures) {
                object[f.key] = f.value;
            }
            context.out << QString::fromStdString(object.dump()) << "\n";
        } else {
            context.out << QString::fromStdString(benchmark->name) << ": "
                        << QString::fromStdString(benchmark->description) << "\n";
            for (const auto& f : figures) {
                context.out << "  " << QString::fromStdString(f.key).leftJustified(20) << f.value << "\n";
            }
        }
        return ExitCode::Ok;
    }
};

}  // namespace

std::unique_ptr<Command> makeBenchCommand() {
    return std::make_unique<BenchCommand>();
}

}  // namespace sonopilot::cli
