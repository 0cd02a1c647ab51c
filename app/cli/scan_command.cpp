// `sonopilot scan`: the autonomous probe sequence on virtual patients, one JSON line per subject and a
// summary; `scan merge` joins the outputs of shards into one summary.

#include <QCoreApplication>
#include <QFile>
#include <QStringList>
#include <fstream>
#include <thread>

#include "cli/command.hpp"
#include "sonopilot/core/errors.hpp"
#include "sonopilot/runtime/scan.hpp"
#include "sonopilot/sim/cohort.hpp"

namespace sonopilot::cli {
namespace {

struct Shard {
    int index = 0;
    int count = 1;
};

Shard parseShard(const QString& text) {
    const auto parts = text.split('/');
    bool okK = false;
    bool okN = false;
    Shard s;
    if (parts.size() == 2) {
        s.index = parts[0].toInt(&okK);
        s.count = parts[1].toInt(&okN);
    }
    if (!okK || !okN || s.count < 1 || s.index < 0 || s.index >= s.count) {
        throw UsageError("--shard: '" + text.toStdString() + "' is not K/N with 0 <= K < N");
    }
    return s;
}

int parseBounded(const QCommandLineParser& parser, const char* name, int lo, int hi) {
    bool ok = false;
    const int v = parser.value(name).toInt(&ok);
    if (!ok || v < lo || v > hi) {
        throw UsageError(std::string("--") + name + ": '" + parser.value(name).toStdString() +
                         "' is not in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
    }
    return v;
}

class ScanCommand final : public Command {
    Q_DECLARE_TR_FUNCTIONS(ScanCommand)

public:
    QString name() const override { return QStringLiteral("scan"); }
    QString summary() const override {
        return tr(
            "Run the autonomous probe sequence on virtual patients (headless), or merge shard outputs.");
    }

    void addOptions(QCommandLineParser& parser) const override {
        parser.addPositionalArgument(tr("merge"), tr("merge FILE...: join the JSON lines of shards."),
                                     tr("[merge FILE...]"));
        parser.addOption({"headless", tr("Run without the console (the only mode of this command so far).")});
        parser.addOption(
            {"subjects", tr("Subject or cohort file (default: a drawn cohort, see --count)."), tr("file")});
        parser.addOption({"count", tr("Without --subjects: subjects of the default cohort (1-10000)."),
                          tr("N"), QStringLiteral("10")});
        parser.addOption({"hard", tr("Without --subjects: draw a hard cohort.")});
        parser.addOption(
            {"realtime", tr("Run on the steady clock with the pipeline's threads (one subject at a "
                            "time), not as fast as the CPU allows.")});
        parser.addOption({"stop-after", tr("Press Stop this many seconds after Start."), tr("s")});
        parser.addOption(
            {"seed", tr("Seed of the drawn cohort, or a new speckle seed for every subject."), tr("S")});
        parser.addOption(
            {"record", tr("Write each subject's transitions and frame results to DIR."), tr("dir")});
        parser.addOption({"shard", tr("Run every N-th subject starting at K (0-based)."), tr("K/N"),
                          QStringLiteral("0/1")});
        parser.addOption(
            {"jobs", tr("Subjects run at once (headless; default: the CPU's threads)."), tr("n")});
    }

    ExitCode run(const QCommandLineParser& parser, const QStringList& args, Context& context) override {
        if (!args.isEmpty() && args.first() == QLatin1String("merge")) {
            return merge(args.mid(1), context);
        }
        if (!args.isEmpty()) {
            throw UsageError("scan takes no positional arguments except 'merge FILE...'");
        }
        if (!parser.isSet("headless")) {
            throw UsageError("scan needs --headless until the console lands");
        }
        std::vector<sim::Subject> subjects;
        std::uint64_t seed = 1;
        if (parser.isSet("seed")) {
            bool ok = false;
            seed = parser.value("seed").toULongLong(&ok);
            if (!ok) {
                throw UsageError("--seed: '" + parser.value("seed").toStdString() + "' is not a number");
            }
        }
        if (parser.isSet("subjects")) {
            subjects = sim::loadSubjects(parser.value("subjects").toStdString());
            if (parser.isSet("seed")) {  // the same anatomy, a new speckle draw
                for (std::size_t i = 0; i < subjects.size(); ++i) {
                    subjects[i].seed =
                        subjects[i].seed * 6364136223846793005ULL + seed * 1442695040888963407ULL + i;
                }
            }
        } else {
            subjects = sim::drawCohort(parseBounded(parser, "count", 1, 10000), seed, parser.isSet("hard"));
        }
        const Shard shard = parseShard(parser.value("shard"));
        std::vector<sim::Subject> mine;
        for (std::size_t i = static_cast<std::size_t>(shard.index); i < subjects.size();
             i += static_cast<std::size_t>(shard.count)) {
            mine.push_back(subjects[i]);
        }
        runtime::ScanOptions options;
        options.recordDir = parser.value("record").toStdString();
        options.realtime = parser.isSet("realtime");
        if (parser.isSet("stop-after")) {
            bool ok = false;
            options.stopAfterS = parser.value("stop-after").toDouble(&ok);
            if (!ok || options.stopAfterS < 0.0 || options.stopAfterS > 3600.0) {
                throw UsageError("--stop-after: '" + parser.value("stop-after").toStdString() +
                                 "' is not in [0, 3600] seconds");
            }
        }
        if (options.realtime && !options.recordDir.empty()) {
            throw UsageError("--record is headless only: the record reads the control thread's state");
        }
        const int jobs = parser.isSet("jobs")
                             ? parseBounded(parser, "jobs", 1, 64)
                             : static_cast<int>(std::max(1U, std::thread::hardware_concurrency()));
        const auto reports = runtime::runScans(mine, context.config, options, jobs);
        std::vector<nlohmann::json> lines;
        for (const auto& r : reports) {
            lines.push_back(r.toJson());
            context.out << QString::fromStdString(lines.back().dump()) << "\n";
        }
        context.out << QString::fromStdString(runtime::summarise(lines).dump()) << "\n";
        return ExitCode::Ok;
    }

private:
    static ExitCode merge(const QStringList& files, Context& context) {
        if (files.isEmpty()) {
            throw UsageError("scan merge needs the shards' output files");
        }
        std::vector<nlohmann::json> lines;
        for (const auto& file : files) {
            std::ifstream in(file.toStdString());
            if (!in) {
                throw UsageError("cannot read " + file.toStdString());
            }
            int number = 0;
            for (std::string line; std::getline(in, line);) {
                ++number;
                if (line.empty()) {
                    continue;
                }
                nlohmann::json j;
                try {
                    j = nlohmann::json::parse(line);
                } catch (const nlohmann::json::exception&) {
                    throw UsageError(file.toStdString() + ":" + std::to_string(number) + ": not a JSON line");
                }
                if (j.contains("subject")) {
                    lines.push_back(j);
                }
            }
        }
        context.out << QString::fromStdString(runtime::summarise(lines).dump()) << "\n";
        return ExitCode::Ok;
    }
};

}  // namespace

std::unique_ptr<Command> makeScanCommand() {
    return std::make_unique<ScanCommand>();
}

}  // namespace sonopilot::cli
