#include <QCoreApplication>
#include <QFile>
#include <QFileInfo>
#include <QSaveFile>

#include "cli/command.hpp"
#include "sonopilot/core/errors.hpp"
#include "sonopilot/sim/cohort.hpp"

namespace sonopilot::cli {
namespace {

class SimulateCommand final : public Command {
    Q_DECLARE_TR_FUNCTIONS(SimulateCommand)

public:
    QString name() const override { return QStringLiteral("simulate"); }
    QString summary() const override { return tr("Virtual patients: write a cohort of subjects."); }

    void addOptions(QCommandLineParser& parser) const override {
        parser.addPositionalArgument(tr("what"), tr("cohort: draw subjects from the physiological ranges."),
                                     tr("cohort"));
        parser.addOption({"count", tr("Number of subjects (1-100000)."), tr("N"), QStringLiteral("30")});
        parser.addOption({"seed", tr("Random seed (non-negative integer)."), tr("S"), QStringLiteral("1")});
        parser.addOption({"out", tr("Cohort file to write."), tr("file")});
        parser.addOption({"hard", tr("Draw from the tails and add confounders and motion events.")});
    }

    ExitCode run(const QCommandLineParser& parser, const QStringList& args, Context& context) override {
        if (args.size() != 1 || args.first() != QLatin1String("cohort")) {
            throw UsageError(tr("say what to simulate: cohort").toStdString());
        }
        bool ok = false;
        const int count = parser.value("count").toInt(&ok);
        if (!ok || count < 1 || count > 100000) {
            throw UsageError("--count: '" + parser.value("count").toStdString() + "' is not in [1, 100000]");
        }
        const qulonglong seed = parser.value("seed").toULongLong(&ok);
        if (!ok) {
            throw UsageError("--seed: '" + parser.value("seed").toStdString() +
                             "' is not a non-negative integer");
        }
        if (!parser.isSet("out")) {
            throw UsageError(tr("--out FILE is required").toStdString());
        }
        const auto subjects = sim::drawCohort(count, seed, parser.isSet("hard"));
        // Written whole or not at all: a half-written cohort file must never be left behind.
        QSaveFile file(parser.value("out"));
        const auto text = sim::cohortToJson(subjects).dump(1) + "\n";
        if (!file.open(QIODevice::WriteOnly) ||
            file.write(text.data(), static_cast<qint64>(text.size())) != static_cast<qint64>(text.size()) ||
            !file.commit()) {
            throw std::runtime_error("cannot write " + parser.value("out").toStdString() + ": " +
                                     file.errorString().toStdString());
        }
        context.out << tr("wrote %1 subjects to %2").arg(count).arg(QFileInfo(parser.value("out")).filePath())
                    << "\n";
        return ExitCode::Ok;
    }
};

}  // namespace

std::unique_ptr<Command> makeSimulateCommand() {
    return std::make_unique<SimulateCommand>();
}

}  // namespace sonopilot::cli
