#include <QCoreApplication>
#include <QFile>
#include <QFileInfo>
#include <QSaveFile>

#include <QElapsedTimer>
#include <QStringList>
#include "cli/command.hpp"
#include "sonopilot/core/errors.hpp"
#include "sonopilot/core/parse.hpp"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "sonopilot/sim/anatomy.hpp"
#include "sonopilot/sim/bmode.hpp"
#include "sonopilot/sim/cohort.hpp"
#include "sonopilot/sim/rgbd.hpp"

namespace sonopilot::cli {
namespace {

class SimulateCommand final : public Command {
    Q_DECLARE_TR_FUNCTIONS(SimulateCommand)

public:
    QString name() const override { return QStringLiteral("simulate"); }
    QString summary() const override {
        return tr("Virtual patients: write a cohort of subjects, or render B-mode frames.");
    }

    void addOptions(QCommandLineParser& parser) const override {
        parser.addPositionalArgument(tr("what"),
                                     tr("cohort: draw subjects from the physiological ranges; frame: render "
                                        "one B-mode frame; sweep: a strip "
                                        "of frames along a path."),
                                     tr("cohort|frame|sweep"));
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
        parser.addOption(
            {"to", tr("sweep: the last pose x,y,z,rx,ry,rz (the first is --probe)."), tr("pose")});
        parser.addOption({"steps", tr("sweep: frames along the path (2-64)."), tr("n"), QStringLiteral("8")});
        parser.addOption(
            {"receive",
             tr("frame, sweep: the scanner's gain and TGC over the subject's preset, as the auto "
                "gain sets them (a scan's gain_db and tgc_db_per_cm): dB,dB/cm."),
             tr("gain,tgc"), QStringLiteral("0,0")});
        parser.addOption({"frequency",
                          tr("frame, sweep: the transmit frequency in MHz, within the probe's band (a "
                             "scan's frequency_mhz; default: the preset's)."),
                          tr("MHz")});
        parser.addOption({"depth",
                          tr("frame, sweep: the imaging depth in mm, the image's height (a scan's deep "
                             "search sets it; default: the preset's)."),
                          tr("mm")});
        parser.addOption(
            {"frames", tr("rgbd: frames to write at 30 frames/s (1-10000)."), tr("n"), QStringLiteral("30")});
        parser.addOption({"posture", tr("rgbd: lying (a ceiling camera) or sitting (a tripod camera)."),
                          tr("posture"), QStringLiteral("lying")});
        parser.addOption(
            {"walkers", tr("rgbd: other people crossing the scene (0-4)."), tr("n"), QStringLiteral("1")});
    }

    ExitCode run(const QCommandLineParser& parser, const QStringList& args, Context& context) override {
        if (args.size() == 1 && args.first() == QLatin1String("frame")) {
            return renderFrame(parser, context);
        }
        if (args.size() == 1 && args.first() == QLatin1String("sweep")) {
            return renderSweep(parser, context);
        }
        if (args.size() == 1 && args.first() == QLatin1String("rgbd")) {
            return renderRgbd(parser, context);
        }
        if (args.size() != 1 || args.first() != QLatin1String("cohort")) {
            throw UsageError(tr("say what to simulate: cohort, frame, sweep or rgbd").toStdString());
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
    // x,y,z,rx,ry,rz in mm and degrees.
    static std::array<double, 6> poseValues(const QCommandLineParser& parser, const char* option) {
        const std::string text = parser.value(option).toStdString();
        const auto values = parseSixNumbers(text);
        if (!values) {
            throw UsageError(std::string("--") + option + ": '" + text + "' is not x,y,z,rx,ry,rz");
        }
        return *values;
    }

    static sim::ProbePose toPose(const std::array<double, 6>& v) {
        return sim::ProbePose::fromMmDeg(v[0], v[1], v[2], v[3], v[4], v[5]);
    }

    static double timeOption(const QCommandLineParser& parser) {
        bool ok = false;
        const double t = parser.value("time").toDouble(&ok);
        if (!ok || t < 0.0) {
            throw UsageError("--time: '" + parser.value("time").toStdString() + "' is not a time >= 0");
        }
        return t;
    }

    // The renderer, with --receive's gain and TGC over the preset, at --frequency.
    static sim::BModeRenderer receiving(const QCommandLineParser& parser) {
        const std::string text = parser.value("receive").toStdString();
        const auto values = parseNumbers<2>(text);
        if (!values || std::abs((*values)[0]) > 60.0 || std::abs((*values)[1]) > 30.0) {
            throw UsageError("--receive: '" + text +
                             "' is not gain,tgc in dB (|gain| <= 60) and dB/cm (|tgc| <= 30)");
        }
        sim::ProbeSpec spec;
        if (parser.isSet("depth")) {
            bool ok = false;
            spec.depthMm = parser.value("depth").toDouble(&ok);
            if (!ok || !(spec.depthMm >= sim::ProbeSpec::kMinDepthMm &&
                         spec.depthMm <= sim::ProbeSpec::kMaxDepthMm)) {
                throw UsageError("--depth: '" + parser.value("depth").toStdString() +
                                 "' is not one of the scanner's imaging depths, 20 to 60 mm");
            }
        }
        sim::BModeRenderer renderer(spec);
        renderer.setReceiveGain((*values)[0], (*values)[1]);
        if (parser.isSet("frequency")) {
            bool ok = false;
            const double f = parser.value("frequency").toDouble(&ok);
            const sim::ProbeSpec& p = renderer.spec();
            if (!ok || !p.inBand(f)) {
                throw UsageError("--frequency: '" + parser.value("frequency").toStdString() +
                                 "' is not a frequency in the probe's band (" +
                                 std::to_string(p.minFrequencyMhz) + " to " + std::to_string(p.frequencyMhz) +
                                 " MHz)");
            }
            renderer.setFrequency(f);
        }
        return renderer;
    }

    static sim::Subject firstSubject(const QCommandLineParser& parser, const char* what) {
        if (!parser.isSet("subject") || !parser.isSet("out")) {
            throw UsageError(std::string(what) + " needs --subject FILE and --out PNG");
        }
        return sim::loadSubjects(parser.value("subject").toStdString()).front();
    }

    static void writePng(const QString& path, const cv::Mat& image) {
        if (!cv::imwrite(path.toStdString(), image)) {
            throw std::runtime_error("cannot write " + path.toStdString());
        }
    }

    static ExitCode renderFrame(const QCommandLineParser& parser, Context& context) {
        const sim::Subject subject = firstSubject(parser, "frame");
        const sim::ProbePose pose = parser.isSet("probe") ? toPose(poseValues(parser, "probe"))
                                                          : sim::probeOverCca(subject, 0.0, 0.0);
        sim::BModeRenderer renderer = receiving(parser);
        const auto& frame = renderer.render(subject, pose, timeOption(parser));
        writePng(parser.value("out"), frame.grey);
        context.out << tr("rendered %1: contact %2%, indentation %3 mm, plane %4 mm from the CCA axis")
                           .arg(parser.value("out"))
                           .arg(std::round(frame.contactFraction * 100.0))
                           .arg(frame.indentationMm, 0, 'f', 2)
                           .arg(frame.planeOffsetMm, 0, 'f', 2)
                    << "\n";
        return ExitCode::Ok;
    }

    static ExitCode renderRgbd(const QCommandLineParser& parser, Context& context) {
        if (!parser.isSet("subject") || !parser.isSet("out")) {
            throw UsageError("rgbd needs --subject FILE and --out DIR");
        }
        const sim::Subject subject = sim::loadSubjects(parser.value("subject").toStdString()).front();
        bool ok = false;
        const int frames = parser.value("frames").toInt(&ok);
        if (!ok || frames < 1 || frames > 10000) {
            throw UsageError("--frames: '" + parser.value("frames").toStdString() + "' is not in [1, 10000]");
        }
        const QString posture = parser.value("posture");
        if (posture != QLatin1String("lying") && posture != QLatin1String("sitting")) {
            throw UsageError("--posture: '" + posture.toStdString() + "' is not lying or sitting");
        }
        const int walkers = parser.value("walkers").toInt(&ok);
        if (!ok || walkers < 0 || walkers > 4) {
            throw UsageError("--walkers: '" + parser.value("walkers").toStdString() + "' is not in [0, 4]");
        }
        sim::RgbdScene scene(subject, {.walkers = walkers,
                                       .posture = posture == QLatin1String("sitting") ? sim::Posture::Sitting
                                                                                      : sim::Posture::Lying});
        sim::writeTum(scene, frames, 30.0, parser.value("out").toStdString());
        context.out << tr("wrote %1 RGB-D frames to %2").arg(frames).arg(parser.value("out")) << "\n";
        return ExitCode::Ok;
    }

    static ExitCode renderSweep(const QCommandLineParser& parser, Context& context) {
        const sim::Subject subject = firstSubject(parser, "sweep");
        if (!parser.isSet("probe") || !parser.isSet("to")) {
            throw UsageError("sweep needs --probe POSE (the start) and --to POSE (the end)");
        }
        const auto from = poseValues(parser, "probe");
        const auto to = poseValues(parser, "to");
        bool ok = false;
        const int steps = parser.value("steps").toInt(&ok);
        if (!ok || steps < 2 || steps > 64) {
            throw UsageError("--steps: '" + parser.value("steps").toStdString() + "' is not in [2, 64]");
        }
        const double t0 = timeOption(parser);
        // Each frame's image area at half size, side by side, the path's poses in order, 20 frames/s.
        sim::BModeRenderer renderer = receiving(parser);
        const cv::Rect area = renderer.spec().imageArea();
        const cv::Size tile(area.width / 2, area.height / 2);
        cv::Mat strip(tile.height, tile.width * steps, CV_8UC1, cv::Scalar(0));
        for (int i = 0; i < steps; ++i) {
            const double f = static_cast<double>(i) / (steps - 1);
            std::array<double, 6> v{};
            for (std::size_t k = 0; k < 6; ++k) {
                v[k] = from[k] + f * (to[k] - from[k]);
            }
            const auto& frame = renderer.render(subject, toPose(v), t0 + i * 0.05);
            cv::Mat target = strip(cv::Rect(i * tile.width, 0, tile.width, tile.height));
            cv::resize(frame.grey(frame.imageArea), target, tile, 0, 0, cv::INTER_AREA);
        }
        writePng(parser.value("out"), strip);
        context.out << tr("rendered a strip of %1 frames: %2").arg(steps).arg(parser.value("out")) << "\n";
        return ExitCode::Ok;
    }
};

}  // namespace

std::unique_ptr<Command> makeSimulateCommand() {
    return std::make_unique<SimulateCommand>();
}

}  // namespace sonopilot::cli
