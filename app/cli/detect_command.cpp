#include <QCoreApplication>
#include <QDir>
#include <QElapsedTimer>
#include <QFileInfo>
#include <QRegularExpression>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "cli/command.hpp"
#include "sonopilot/core/errors.hpp"
#include "sonopilot/devices/image_folder_source.hpp"
#include "sonopilot/ultrasound/analyzer.hpp"
#include "sonopilot/ultrasound/overlay.hpp"

namespace sonopilot::cli {
namespace {

nlohmann::json points(const ultrasound::Polyline& line) {
    nlohmann::json out = nlohmann::json::array();
    for (const auto& p : line) {
        out.push_back({std::round(p.x * 10.0F) / 10.0F, std::round(p.y * 10.0F) / 10.0F});
    }
    return out;
}

nlohmann::json optionalNumber(const std::optional<double>& v, double scale = 1000.0) {
    return v ? nlohmann::json(std::round(*v * scale) / scale) : nlohmann::json(nullptr);
}

const char* sideName(ultrasound::Side side) {
    switch (side) {
        case ultrasound::Side::Left:
            return "left";
        case ultrasound::Side::Right:
            return "right";
        case ultrasound::Side::None:
            break;
    }
    return nullptr;
}

nlohmann::json toJson(const ultrasound::FrameAnalysis& a) {
    const auto& r = a.area.rect;
    nlohmann::json j = {
        {"ok", true},
        {"cca", a.cca.cca},
        {"clear", a.cca.clear},
        {"penalty", a.cca.penalty},
        {"columns", a.cca.columns},
        {"total_columns", a.cca.totalColumns},
        {"diameter_px", std::round(a.cca.diameterPx * 10.0) / 10.0},
        {"diameter_mm", optionalNumber(a.cca.diameterMm, 100.0)},
        {"near_wall", points(a.cca.nearWall)},
        {"far_wall", points(a.cca.farWall)},
        {"far_li", points(a.farWall.li)},
        {"far_ma", points(a.farWall.ma)},
        {"near_li", points(a.nearWall.li)},
        {"near_ma", points(a.nearWall.ma)},
        {"intima_score", a.farWall.intimaScore},
        {"near_intima_score", a.nearWall.intimaScore},
        {"imt_px", optionalNumber(a.farWall.imtPx, 10.0)},
        {"imt_mm", optionalNumber(a.farWall.imtMm)},
        {"roi", {r.x, r.y, r.width, r.height}},
        {"roi_source", a.area.source == ultrasound::AreaSource::Fixed ? "fixed"
                       : a.area.found                                 ? "auto"
                                                                      : "whole-frame"},
        {"tissue_visible", a.contact.tissueVisible},
        {"partial_contact", sideName(a.partialContact.side) != nullptr
                                ? nlohmann::json(sideName(a.partialContact.side))
                                : nlohmann::json(nullptr)},
    };
    if (a.cca.reason != nullptr) {
        j["reason"] = a.cca.reason;
    }
    nlohmann::json candidates = nlohmann::json::array();
    for (const auto& c : a.cca.candidates) {
        nlohmann::json cj = {{"columns", c.columns},
                             {"penalty", c.penalty},
                             {"diameter_px", std::round(c.diameterPx * 10.0) / 10.0},
                             {"centre", {std::round(c.centre.x), std::round(c.centre.y)}},
                             {"wall_ratio", std::round(c.wallRatio * 100.0) / 100.0},
                             {"wall_contrast", std::round(c.wallContrast * 100.0) / 100.0},
                             {"diameter_variation", std::round(c.diameterVariation * 1000.0) / 1000.0},
                             {"longitudinal", c.longitudinal}};
        if (c.rejected != nullptr) {
            cj["rejected"] = c.rejected;
        }
        candidates.push_back(std::move(cj));
    }
    j["candidates"] = std::move(candidates);
    return j;
}

std::optional<cv::Rect> parseRoi(const QString& text) {
    if (text == QLatin1String("auto")) {
        return std::nullopt;
    }
    static const QRegularExpression pattern(QStringLiteral(R"(^(\d+),(\d+),(\d+),(\d+)$)"));
    const auto m = pattern.match(text);
    if (!m.hasMatch() || m.captured(3).toInt() < 16 || m.captured(4).toInt() < 16) {
        throw UsageError("--roi: '" + text.toStdString() + "' is not auto or x,y,w,h (w, h >= 16)");
    }
    return cv::Rect(m.captured(1).toInt(), m.captured(2).toInt(), m.captured(3).toInt(),
                    m.captured(4).toInt());
}

class DetectCommand final : public Command {
    Q_DECLARE_TR_FUNCTIONS(DetectCommand)

public:
    QString name() const override { return QStringLiteral("detect"); }
    QString summary() const override {
        return tr("Analyse B-mode images: CCA section, LI/MA, intima score (one JSON line per image).");
    }

    void addOptions(QCommandLineParser& parser) const override {
        parser.addPositionalArgument(tr("images"), tr("Image files to analyse."), tr("IMAGE..."));
        parser.addOption({"roi", tr("Image area: auto, or x,y,w,h (default: ultrasound.roi)."), tr("area")});
        parser.addOption(
            {"spacing-mm", tr("Pixel spacing in mm (default: ultrasound.spacing_mm)."), tr("mm")});
        parser.addOption({"overlay", tr("Write an overlay PNG per image into <dir>."), tr("dir")});
    }

    ExitCode run(const QCommandLineParser& parser, const QStringList& args, Context& context) override {
        if (args.isEmpty()) {
            throw UsageError(tr("give at least one image").toStdString());
        }
        const QString roiText = parser.isSet("roi")
                                    ? parser.value("roi")
                                    : QString::fromStdString(context.config.getString("ultrasound.roi"));
        const auto roi = parseRoi(roiText);
        std::optional<double> spacing = context.config.getOptionalNumber("ultrasound.spacing_mm");
        if (parser.isSet("spacing-mm")) {
            bool ok = false;
            const double v = parser.value("spacing-mm").toDouble(&ok);
            if (!ok || !(v > 0.0) || v > 5.0) {
                throw UsageError("--spacing-mm: '" + parser.value("spacing-mm").toStdString() +
                                 "' is not a spacing in (0, 5] mm");
            }
            spacing = v;
        }
        QString overlayDir;
        if (parser.isSet("overlay")) {
            overlayDir = parser.value("overlay");
            if (!QDir().mkpath(overlayDir)) {
                throw UsageError("--overlay: cannot create directory '" + overlayDir.toStdString() + "'");
            }
        }

        ultrasound::BModeAnalyzer analyzer;
        analyzer.setFixedArea(roi);
        bool allOk = true;
        for (const auto& path : args) {
            nlohmann::json line = {{"image", path.toStdString()}};
            const cv::Mat decoded = cv::imread(path.toStdString(), cv::IMREAD_UNCHANGED);
            const cv::Mat grey = devices::toGrey8(decoded);
            if (grey.empty()) {
                line["ok"] = false;
                line["error"] =
                    decoded.empty() ? "cannot read the file as an image" : "unsupported pixel format";
                allOk = false;
            } else {
                analyzer.resetStream();  // separate stills, not a stream
                QElapsedTimer timer;
                timer.start();
                const auto& a = analyzer.analyze(grey, spacing);
                const double ms = static_cast<double>(timer.nsecsElapsed()) / 1e6;
                if (!a.ok) {
                    line["ok"] = false;
                    line["error"] = a.error;
                    allOk = false;
                } else {
                    line.update(toJson(a));
                    line["time_ms"] = std::round(ms * 1000.0) / 1000.0;
                }
                if (!overlayDir.isEmpty()) {
                    const QString out = overlayDir + "/" + QFileInfo(path).completeBaseName() + ".png";
                    cv::imwrite(out.toStdString(), ultrasound::renderOverlay(grey, a));
                }
            }
            context.out << QString::fromStdString(line.dump()) << "\n";
            context.out.flush();
        }
        return allOk ? ExitCode::Ok : ExitCode::JobFailed;
    }
};

}  // namespace

std::unique_ptr<Command> makeDetectCommand() {
    return std::make_unique<DetectCommand>();
}

}  // namespace sonopilot::cli
