#include <QCoreApplication>
#include <QFile>
#include <QFileInfo>
#include <QSaveFile>

#include <QElapsedTimer>
#include <QStringList>
#include "cli/command.hpp"
#include "sonopilot/core/errors.hpp"

#include <opencv2/imgcodecs.hpp>

#include "sonopilot/sim/anatomy.hpp"
#include "sonopilot/sim/bmode.hpp"
#include "sonopilot/sim/cohort.hpp"

namespace sonopilot::cli {
namespace {

class SimulateCommand final : public Command {
    Q_DECLARE_TR_FUNCTIONS(SimulateCommand)

public:
    QString name() const override { return QStringLiteral("simulate"); }
    QString summary() const override {
        return tr("Virtual patients: write a cohort of subjects, or render a B-mode frame.");
    }

    void addOptions(QCommandLineParser& parser) const override {
        parser.addPositionalArgument(
            tr("what"),
            tr("cohort: draw subjects from the physiological ranges; frame: render one B-mode frame."),
            tr("cohort|frame"));
        parser.addOption({"count", tr("Number of subjects (1-100000)."), tr("N"), QStringLiteral("30")});
        parser.addOption({"seed", tr("Random seed (non-negative integer)."), tr("S"), QStringLiteral("1")});
        parser.addOption({"out", tr("Cohort file to write."), tr("file")});
        parser.addOption({"hard", tr("Draw from the tails and add confounders and motion events.")});
        parser.addOption({"subject", tr("Subject or cohort file (frame: its first subject)."), tr("file")});
        parser.addOption({"probe",
                          tr("Probe pose x,y,z,rx,ry,rz in mm and degrees, patient frame (default: over "
                             "the CCA, normal to the skin, just touching)."),
                          tr("pose")});
        parser.addOption({"time", tr("Time in seconds (pulsation, breathing, motion events)."), tr("s"),
                          QStringLiteral("0")});
    }

    ExitCode run(const QCommandLineParser& parser, const QStringList& args, Context& context) override {
        if (args.size() == 1 && args.first() == QLatin1String("frame")) {
            return renderFrame(parser, context);
        }
        if (args.size() != 1 || args.first() != QLatin1String("cohort")) {
            throw UsageError(tr("say what to simulate: cohort or frame").toStdString());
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

private:
    static ExitCode renderFrame(const QCommandLineParser& parser, Context& context) {
        if (!parser.isSet("subject") || !parser.isSet("out")) {
            throw UsageError(tr("frame needs --subject FILE and --out PNG").toStdString());
        }
        const auto subjects = sim::loadSubjects(parser.value("subject").toStdString());
        const sim::Subject& subject = subjects.front();
        sim::ProbePose pose = sim::probeOverCca(subject, 0.0, 0.0);
        if (parser.isSet("probe")) {
            const QStringList parts = parser.value("probe").split(',');
            std::array<double, 6> v{};
            bool ok = parts.size() == 6;
            for (int i = 0; ok && i < 6; ++i) {
                v[static_cast<std::size_t>(i)] = parts[i].toDouble(&ok);
            }
            if (!ok) {
                throw UsageError("--probe: '" + parser.value("probe").toStdString() +
                                 "' is not x,y,z,rx,ry,rz");
            }
            pose = sim::ProbePose::fromMmDeg(v[0], v[1], v[2], v[3], v[4], v[5]);
        }
        bool ok = false;
        const double t = parser.value("time").toDouble(&ok);
        if (!ok || t < 0.0) {
            throw UsageError("--time: '" + parser.value("time").toStdString() + "' is not a time >= 0");
        }
        sim::BModeRenderer renderer;
        const auto& frame = renderer.render(subject, pose, t);
        if (!cv::imwrite(parser.value("out").toStdString(), frame.grey)) {
            throw std::runtime_error("cannot write " + parser.value("out").toStdString());
        }
        context.out << tr("rendered %1: contact %2%, indentation %3 mm, plane %4 mm from the CCA axis")
                           .arg(parser.value("out"))
                           .arg(std::round(frame.contactFraction * 100.0))
                           .arg(frame.indentationMm, 0, 'f', 2)
                           .arg(frame.planeOffsetMm, 0, 'f', 2)
                    << "\n";
        return ExitCode::Ok;
    }
};

}  // namespace

std::unique_ptr<Command> makeSimulateCommand() {
    return std::make_unique<SimulateCommand>();
}

}  // namespace sonopilot::cli
