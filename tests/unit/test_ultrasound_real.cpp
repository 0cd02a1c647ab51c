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

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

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

enum class Transform { None, Gain05, Gain2, Gamma07, Gamma14, Scale640, Mirror };

// The frame as another scanner, gain setting or frame grabber might deliver it; the tracing moves with it.
cv::Mat transform(const cv::Mat& grey, Transform t, double& sx, double& sy, bool& mirrored) {
    cv::Mat out = grey.clone();
    sx = 1.0;
    sy = 1.0;
    mirrored = false;
    const auto gamma = [&](double g) {
        cv::Mat lut(1, 256, CV_8U);
        for (int i = 0; i < 256; ++i) {
            lut.at<unsigned char>(i) = cv::saturate_cast<unsigned char>(255.0 * std::pow(i / 255.0, g));
        }
        cv::LUT(grey, lut, out);
    };
    switch (t) {
        case Transform::None:
            break;
        case Transform::Gain05:
            grey.convertTo(out, -1, 0.5);
            break;
        case Transform::Gain2:
            grey.convertTo(out, -1, 2.0);
            break;
        case Transform::Gamma07:
            gamma(0.7);
            break;
        case Transform::Gamma14:
            gamma(1.4);
            break;
        case Transform::Scale640:
            cv::resize(grey, out, cv::Size(640, 480), 0, 0, cv::INTER_AREA);
            sx = 640.0 / grey.cols;
            sy = 480.0 / grey.rows;
            break;
        case Transform::Mirror:
            cv::flip(grey, out, 1);
            mirrored = true;
            break;
    }
    return out;
}

}  // namespace

Q_DECLARE_METATYPE(Transform)

class TestUltrasoundReal : public QObject {
    Q_OBJECT

    std::map<std::string, Traced> traced_;
    std::vector<Scored> scored_;

    std::vector<Scored> score(Transform how) const {
        std::vector<Scored> out;
        const auto dir = dataDir();
        BModeAnalyzer analyzer;
        for (const auto& [id, t] : traced_) {
            if (!t.valid) {
                continue;  // the expert points were copied from another image
            }
            const cv::Mat original = cv::imread(dir + "/images/" + id + ".png", cv::IMREAD_GRAYSCALE);
            if (original.empty()) {
                continue;  // counted as missing by the callers' size checks
            }
            double sx = 1.0;
            double sy = 1.0;
            bool mirrored = false;
            const cv::Mat grey = transform(original, how, sx, sy, mirrored);
            const double spacing = t.spacing / sx;  // square pixels, scaled alike
            analyzer.resetStream();
            const auto& a = analyzer.analyze(grey, spacing);
            Scored s{.group = t.group, .cca = a.ok && a.cca.cca};
            std::vector<double> errors;
            for (const auto& p : t.li) {
                const double x = mirrored ? (original.cols - 1) - p.x : p.x * sx;
                const auto y = rowAt(a.farWall.li, x);
                errors.push_back(y ? std::abs(*y - p.y * sy) * spacing : 1e9);
            }
            s.liErrorMm = median(errors);
            if (a.farWall.imtMm) {
                s.imtErrorMm = std::abs(*a.farWall.imtMm - t.imtMm);
            }
            out.push_back(s);
        }
        return out;
    }

    // Group-weighted fraction of frames for which `pass` holds, among those for which `counts` holds.
    template <typename Pass, typename Counts>
    static double rate(const std::vector<Scored>& scored, Pass pass, Counts counts) {
        std::map<std::string, std::pair<double, double>> groups;  // passes, counted
        for (const auto& s : scored) {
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
        scored_ = score(Transform::None);
        QVERIFY(scored_.size() >= 30);
    }

    void ccaDetectedInDistinctFrames() {
        const double r = rate(
            scored_, [](const Scored& s) { return s.cca; }, [](const Scored&) { return true; });
        qInfo("CCA detected in %.1f%% of distinct frames", 100.0 * r);
        QVERIFY2(r >= 0.95, qPrintable(QString::number(r)));
    }

    void farLiNearTheClinician() {
        const double r = rate(
            scored_, [](const Scored& s) { return s.liErrorMm <= 0.3; }, [](const Scored&) { return true; });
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
        const double reported = rate(
            scored_, [](const Scored& s) { return s.imtErrorMm.has_value(); },
            [](const Scored&) { return true; });
        const double accurate = rate(
            scored_, [](const Scored& s) { return *s.imtErrorMm <= 0.15; },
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

    // The same frames as other gains, display mappings and frame grabbers would give them. Not tuned on: the
    // bounds are looser than above, and the test exists to catch a method that only works on this one
    // scanner.
    void robustToGainMappingAndSize_data() {
        QTest::addColumn<Transform>("how");
        QTest::newRow("gain 0.5x") << Transform::Gain05;
        QTest::newRow("gain 2x") << Transform::Gain2;
        QTest::newRow("gamma 0.7") << Transform::Gamma07;
        QTest::newRow("gamma 1.4") << Transform::Gamma14;
        QTest::newRow("640x480 capture") << Transform::Scale640;
        QTest::newRow("mirrored") << Transform::Mirror;
    }
    void robustToGainMappingAndSize() {
        QFETCH(Transform, how);
        const auto scored = score(how);
        QCOMPARE(scored.size(), scored_.size());
        const auto all = [](const Scored&) { return true; };
        const double detected = rate(
            scored, [](const Scored& s) { return s.cca; }, all);
        const double li = rate(
            scored, [](const Scored& s) { return s.liErrorMm <= 0.3; }, all);
        qInfo("detected %.1f%%, LI within 0.3 mm %.1f%%", 100.0 * detected, 100.0 * li);
        QVERIFY2(detected >= 0.90, qPrintable(QString::number(detected)));
        QVERIFY2(li >= 0.75, qPrintable(QString::number(li)));
    }
};

QTEST_GUILESS_MAIN(TestUltrasoundReal)
#include "test_ultrasound_real.moc"
