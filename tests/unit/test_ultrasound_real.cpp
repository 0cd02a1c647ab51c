// The B-mode analysis on real carotid captures (../shared/data/carotid-cy) against a clinician's far-wall
// tracing. Scored over distinct frames: near-duplicate captures share a `group`, and each group weighs as one
// frame.
//   - CCA detected in >= 95%;
//   - far-wall LI within 0.3 mm of the clinician's (median over the traced points) in >= 90%;
//   - IMT reported in >= 80%, and within 0.15 mm of the database's IMT in >= 80% of those.

#include <QtTest>
#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>

#include <opencv2/imgcodecs.hpp>

#include "sonopilot/ultrasound/analyzer.hpp"

using namespace sonopilot::ultrasound;

namespace {

struct Traced {
    std::string group;
    double spacing = 0.0;
    double imtMm = 0.0;
    bool valid = false;
    std::vector<cv::Point2d> li;
};

struct Scored {
    std::string group;
    bool cca = false;
    double liErrorMm = 1e9;  ///< median over traced points; a point outside our polyline counts as a miss
    std::optional<double> imtErrorMm;
};

std::string dataDir() {
    if (const char* env = std::getenv("SONOPILOT_DATA_DIR"); env != nullptr && *env != '\0') {
        return std::string(env) + "/carotid-cy";
    }
    return SONOPILOT_SHARED_DATA "/carotid-cy";
}

std::map<std::string, Traced> readAnnotations(const std::string& path) {
    std::map<std::string, Traced> out;
    std::ifstream in(path);
    std::string line;
    std::getline(in, line);  // id,group,wall,source,k,x_li,y_li,x_ma,y_ma,scale_mm_per_px,imt_mm,valid
    while (std::getline(in, line)) {
        if (!line.empty() && line.back() == '\r') {
            line.pop_back();
        }
        std::vector<std::string> f;
        std::stringstream ss(line);
        for (std::string cell; std::getline(ss, cell, ',');) {
            f.push_back(cell);
        }
        if (f.size() < 12 || f[2] != "far" || f[3] != "expert") {
            continue;
        }
        auto& t = out[f[0]];
        t.group = f[1];
        t.spacing = std::stod(f[9]);
        t.imtMm = std::stod(f[10]);
        t.valid = f[11] == "1";
        t.li.emplace_back(std::stod(f[5]), std::stod(f[6]));
    }
    return out;
}

// Our far LI row at column x, by linear interpolation between sampled points; nullopt outside the polyline.
std::optional<double> rowAt(const Polyline& line, double x) {
    if (line.empty() || x < line.front().x - 5.0 || x > line.back().x + 5.0) {
        return std::nullopt;
    }
    for (std::size_t i = 0; i + 1 < line.size(); ++i) {
        if (x >= line[i].x && x <= line[i + 1].x) {
            const double t = (x - line[i].x) / std::max(1e-9, static_cast<double>(line[i + 1].x - line[i].x));
            return line[i].y + t * (line[i + 1].y - line[i].y);
        }
    }
    return x < line.front().x ? line.front().y : line.back().y;
}

double median(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v.empty() ? 0.0 : v[v.size() / 2];
}

double quantile(std::vector<double> v, double q) {
    std::sort(v.begin(), v.end());
    return v.empty() ? 0.0 : v[static_cast<std::size_t>(q * static_cast<double>(v.size() - 1))];
}

}  // namespace

class TestUltrasoundReal : public QObject {
    Q_OBJECT

    std::map<std::string, Traced> traced_;
    std::vector<Scored> scored_;

    // Group-weighted fraction of frames for which `pass` holds, among those for which `counts` holds.
    template <typename Pass, typename Counts>
    double rate(Pass pass, Counts counts) const {
        std::map<std::string, std::pair<double, double>> groups;  // passes, counted
        for (const auto& s : scored_) {
            if (counts(s)) {
                groups[s.group].first += pass(s) ? 1.0 : 0.0;
                groups[s.group].second += 1.0;
            }
        }
        double total = 0.0;
        for (const auto& [g, pc] : groups) {
            total += pc.first / pc.second;
        }
        return groups.empty() ? 0.0 : total / static_cast<double>(groups.size());
    }

private slots:
    void initTestCase() {
        const auto dir = dataDir();
        traced_ = readAnnotations(dir + "/annotations.csv");
        QVERIFY2(traced_.size() >= 30, qPrintable(QString::fromStdString("no annotations in " + dir +
                                                                         " (set SONOPILOT_DATA_DIR)")));
        BModeAnalyzer analyzer;
        for (const auto& [id, t] : traced_) {
            if (!t.valid) {
                continue;  // the expert points were copied from another image
            }
            const cv::Mat grey = cv::imread(dir + "/images/" + id + ".png", cv::IMREAD_GRAYSCALE);
            QVERIFY2(!grey.empty(), id.c_str());
            analyzer.resetStream();
            const auto& a = analyzer.analyze(grey, t.spacing);
            QVERIFY2(a.ok, id.c_str());
            Scored s{.group = t.group, .cca = a.cca.cca};
            std::vector<double> errors;
            for (const auto& p : t.li) {
                const auto y = rowAt(a.farWall.li, p.x);
                errors.push_back(y ? std::abs(*y - p.y) * t.spacing : 1e9);
            }
            s.liErrorMm = median(errors);
            if (a.farWall.imtMm) {
                s.imtErrorMm = std::abs(*a.farWall.imtMm - t.imtMm);
            }
            scored_.push_back(s);
        }
        QVERIFY(scored_.size() >= 30);
    }

    void ccaDetectedInDistinctFrames() {
        const double r = rate([](const Scored& s) { return s.cca; }, [](const Scored&) { return true; });
        qInfo("CCA detected in %.1f%% of distinct frames", 100.0 * r);
        QVERIFY2(r >= 0.95, qPrintable(QString::number(r)));
    }

    void farLiNearTheClinician() {
        const double r =
            rate([](const Scored& s) { return s.liErrorMm <= 0.3; }, [](const Scored&) { return true; });
        std::vector<double> e;
        for (const auto& s : scored_) {
            e.push_back(std::min(s.liErrorMm, 99.0) * 1000.0);
        }
        qInfo(
            "far LI within 0.3 mm in %.1f%% of distinct frames; per-frame median error: median %.0f um, "
            "90th percentile %.0f um",
            100.0 * r, median(e), quantile(e, 0.9));
        QVERIFY2(r >= 0.90, qPrintable(QString::number(r)));
    }

    void imtReportedAndAccurate() {
        const double reported = rate([](const Scored& s) { return s.imtErrorMm.has_value(); },
                                     [](const Scored&) { return true; });
        const double accurate = rate([](const Scored& s) { return *s.imtErrorMm <= 0.15; },
                                     [](const Scored& s) { return s.imtErrorMm.has_value(); });
        std::vector<double> e;
        for (const auto& s : scored_) {
            if (s.imtErrorMm) {
                e.push_back(*s.imtErrorMm * 1000.0);
            }
        }
        qInfo(
            "IMT reported in %.1f%% of distinct frames, within 0.15 mm in %.1f%% of those; error median %.0f "
            "um, "
            "90th percentile %.0f um",
            100.0 * reported, 100.0 * accurate, median(e), quantile(e, 0.9));
        QVERIFY2(reported >= 0.80, qPrintable(QString::number(reported)));
        QVERIFY2(accurate >= 0.80, qPrintable(QString::number(accurate)));
    }
};

QTEST_GUILESS_MAIN(TestUltrasoundReal)
#include "test_ultrasound_real.moc"
