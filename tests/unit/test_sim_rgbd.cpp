// The virtual patient's RGB-D scene: ground truth that agrees with the pixels, depth noise growing with
// distance, holes, walkers, posture, and the TUM RGB-D files.

#include <QTemporaryDir>
#include <QtTest>
#include <fstream>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "sonopilot/core/errors.hpp"
#include "sonopilot/devices/tum_rgbd_source.hpp"
#include "sonopilot/sim/rgbd.hpp"

using namespace sonopilot::sim;

namespace {

CameraSpec halfCamera() {  // half resolution keeps the debug build's tests quick; the geometry is the same
    CameraSpec c;
    c.width = 320;
    c.height = 240;
    c.fx = c.fy = 307.5;
    c.cx = 160.0;
    c.cy = 120.0;
    return c;
}

cv::Point2d project(const RgbdScene& scene, const Eigen::Vector3d& base) {
    const Eigen::Vector3d c = scene.cameraFromBase() * base;
    const auto& k = scene.camera();
    return {k.fx * c.x() / c.z() + k.cx, k.fy * c.y() / c.z() + k.cy};
}

}  // namespace

class TestSimRgbd : public QObject {
    Q_OBJECT

private slots:
    void groundTruthAgreesWithThePixels_data() {
        QTest::addColumn<int>("posture");
        QTest::addColumn<double>("neckRadiusMm");
        QTest::newRow("lying") << static_cast<int>(Posture::Lying) << 58.0;
        QTest::newRow("sitting") << static_cast<int>(Posture::Sitting) << 58.0;
        QTest::newRow("lying, slim") << static_cast<int>(Posture::Lying) << 48.0;
        QTest::newRow("sitting, broad") << static_cast<int>(Posture::Sitting) << 70.0;
    }
    void groundTruthAgreesWithThePixels() {
        QFETCH(int, posture);
        QFETCH(double, neckRadiusMm);
        Subject subject;
        subject.neckRadiusMm = neckRadiusMm;
        RgbdScene scene(subject, SceneSpec{.walkers = 0, .posture = static_cast<Posture>(posture)},
                        halfCamera());
        const auto& f = scene.render(0.0);
        QCOMPARE(f.colour.type(), CV_8UC3);
        QCOMPARE(f.depthMm.type(), CV_16UC1);
        QCOMPARE(f.persons.size(), 1U);
        const auto& patient = f.persons.front();
        QCOMPARE(patient.id, 0);
        // The neck target is on the visible skin, inside the patient's box, at the depth the camera measures.
        const cv::Point2d target = project(scene, f.neckTargetMm);
        QVERIFY(patient.box.contains(cv::Point(static_cast<int>(target.x), static_cast<int>(target.y))));
        const double targetZ = (scene.cameraFromBase() * f.neckTargetMm).z();
        cv::Mat around =
            f.depthMm(cv::Rect(static_cast<int>(target.x) - 2, static_cast<int>(target.y) - 2, 5, 5));
        double measured = 0.0;
        cv::minMaxLoc(around, nullptr, &measured);
        QVERIFY2(std::abs(measured - targetZ) < 40.0,
                 qPrintable(QString("%1 vs %2").arg(measured).arg(targetZ)));
        // Nose and both shoulders are seen, inside the box, the shoulders either side of the nose's line.
        QVERIFY(patient.nosePx.x >= 0.0);
        QVERIFY(patient.box.contains(
            cv::Point(static_cast<int>(patient.nosePx.x), static_cast<int>(patient.nosePx.y))));
        QVERIFY(patient.shouldersPx[0].x >= 0.0 && patient.shouldersPx[1].x >= 0.0);
        const cv::Point2d mid = 0.5 * (patient.shouldersPx[0] + patient.shouldersPx[1]);
        const cv::Point2d axis = patient.nosePx - mid;  // the body's long axis in the image
        const auto side = [&](const cv::Point2d& p) { return axis.cross(p - mid); };
        QVERIFY(side(patient.shouldersPx[0]) * side(patient.shouldersPx[1]) < 0.0);
        QVERIFY(f.postureOk);
    }

    void bodySizeVariesWithTheSubject() {
        // Girth follows the neck; height is drawn from the seed, within adult stature's spread.
        Subject slim;
        slim.neckRadiusMm = 48.0;
        Subject broad;
        broad.neckRadiusMm = 70.0;
        QVERIFY(bodySizeOf(broad).girth > 1.15 * bodySizeOf(slim).girth);
        std::vector<double> heights;
        for (std::uint64_t seed = 1; seed <= 20; ++seed) {
            Subject s;
            s.seed = seed;
            heights.push_back(bodySizeOf(s).height);
            QVERIFY(heights.back() >= 0.9 && heights.back() <= 1.1);
        }
        QVERIFY(*std::max_element(heights.begin(), heights.end()) -
                    *std::min_element(heights.begin(), heights.end()) >
                0.1);
        // And the camera sees it: the broad patient covers more pixels.
        const auto pixels = [](const Subject& s) {
            RgbdScene scene(s, SceneSpec{.walkers = 0, .lightChanges = false}, halfCamera());
            return scene.render(0.0).persons.front().box.area();
        };
        QVERIFY(pixels(broad) > pixels(slim));
    }

    void depthNoiseGrowsWithDistanceAndHasHoles() {
        RgbdScene scene(Subject{}, SceneSpec{.walkers = 0, .lightChanges = false}, halfCamera());
        const cv::Mat a = scene.render(0.0).depthMm.clone();
        const cv::Mat b = scene.render(0.001).depthMm.clone();  // a fresh noise draw of a still scene
        std::vector<double> nearDiff;
        std::vector<double> farDiff;
        int holes = 0;
        int valid = 0;
        for (int v = 0; v < a.rows; ++v) {
            for (int u = 0; u < a.cols; ++u) {
                const double za = a.at<std::uint16_t>(v, u);
                const double zb = b.at<std::uint16_t>(v, u);
                holes += za == 0.0 ? 1 : 0;
                ++valid;
                if (za == 0.0 || zb == 0.0 || std::abs(za - zb) > 60.0) {
                    continue;  // holes, flying pixels
                }
                (za < 1400.0 ? nearDiff : (za > 2300.0 ? farDiff : nearDiff)).push_back(za - zb);
            }
        }
        const auto sd = [](const std::vector<double>& x) {
            double m = 0.0;
            for (const double v : x) {
                m += v;
            }
            m /= static_cast<double>(x.size());
            double s = 0.0;
            for (const double v : x) {
                s += (v - m) * (v - m);
            }
            return std::sqrt(s / static_cast<double>(x.size()));
        };
        QVERIFY(nearDiff.size() > 1000 && farDiff.size() > 1000);
        const double nearSd = sd(nearDiff);
        const double farSd = sd(farDiff);
        qInfo("depth noise (difference of two frames): %.2f mm near, %.2f mm far", nearSd, farSd);
        QVERIFY2(farSd > 2.0 * nearSd, qPrintable(QString("%1 vs %2").arg(farSd).arg(nearSd)));
        const double holeFraction = static_cast<double>(holes) / valid;
        QVERIFY2(holeFraction > 0.005 && holeFraction < 0.1, qPrintable(QString::number(holeFraction)));
    }

    void aWalkerCrossesTheScene() {
        RgbdScene scene(Subject{}, SceneSpec{.walkers = 1}, halfCamera());
        std::vector<int> xs;
        for (const double t : {1.6, 2.1, 2.6}) {  // the walker crosses from -1.8 m at 0.8 m/s
            for (const auto& p : scene.render(t).persons) {
                if (p.id == 1) {
                    xs.push_back(p.box.x + p.box.width / 2);
                }
            }
        }
        QVERIFY2(xs.size() >= 2, qPrintable(QString::number(xs.size())));
        QVERIFY(xs.back() != xs.front());  // it moves
    }

    void headTurnSpoilsThePosture() {
        Subject s;
        s.motion.events.push_back({.tS = 1.0, .translationMm = {0, 0, 0}, .rotationDeg = {0, 25, 0}});
        RgbdScene scene(s, SceneSpec{.walkers = 0}, halfCamera());
        QVERIFY(scene.render(0.5).postureOk);
        QVERIFY(!scene.render(2.0).postureOk);
    }

    void renderingIsDeterministic() {
        RgbdScene one(Subject{}, SceneSpec{}, halfCamera());
        RgbdScene two(Subject{}, SceneSpec{}, halfCamera());
        QCOMPARE(cv::norm(one.render(0.5).depthMm, two.render(0.5).depthMm, cv::NORM_INF), 0.0);
    }

    void writesTheTumLayout() {
        QTemporaryDir dir;
        RgbdScene scene(Subject{}, SceneSpec{.walkers = 0}, halfCamera());
        writeTum(scene, 3, 30.0, dir.path().toStdString());
        const std::string root = dir.path().toStdString();
        std::ifstream rgb(root + "/rgb.txt");
        std::vector<std::string> files;
        for (std::string line; std::getline(rgb, line);) {
            if (!line.empty() && line[0] != '#') {
                files.push_back(line.substr(line.find(' ') + 1));
            }
        }
        QCOMPARE(files.size(), 3U);
        QVERIFY(!cv::imread(root + "/" + files[0], cv::IMREAD_COLOR).empty());
        const cv::Mat depth = cv::imread(root + "/depth/0.033333.png", cv::IMREAD_UNCHANGED);
        QCOMPARE(depth.type(), CV_16UC1);
        // TUM's scale: 5 units per mm.
        const auto& f = scene.render(1.0 / 30.0);
        const int u = f.persons.front().box.x + f.persons.front().box.width / 2;
        const int v = f.persons.front().box.y + f.persons.front().box.height / 2;
        if (f.depthMm.at<std::uint16_t>(v, u) != 0) {
            QCOMPARE(static_cast<int>(depth.at<std::uint16_t>(v, u)), 5 * f.depthMm.at<std::uint16_t>(v, u));
        }
        std::ifstream truth(root + "/groundtruth.jsonl");
        int lines = 0;
        for (std::string line; std::getline(truth, line); ++lines) {
            const auto j = nlohmann::json::parse(line);
            for (const char* key : {"frame", "t", "primary_id", "persons", "neck_target_mm", "posture_ok"}) {
                QVERIFY2(j.contains(key), key);
            }
            QCOMPARE(j["persons"][0]["box"].size(), 4U);
        }
        QCOMPARE(lines, 3);
    }

    void tumRecordingReplaysAsASource() {
        QTemporaryDir dir;
        RgbdScene scene(Subject{}, SceneSpec{.walkers = 0}, halfCamera());
        writeTum(scene, 3, 30.0, dir.path().toStdString());
        SimRgbdSource live(Subject{}, SceneSpec{.walkers = 0}, halfCamera(), 30.0);
        sonopilot::devices::TumRgbdSource replay(dir.path().toStdString(), live.intrinsics());
        QCOMPARE(replay.size(), 3U);
        QCOMPARE(replay.backend(), std::string_view("tum"));
        for (int i = 0; i < 3; ++i) {
            const auto a = live.next();
            const auto b = replay.next();
            QCOMPARE(b.status, sonopilot::devices::ReadStatus::Ok);
            QVERIFY(std::abs(b.frame.tS - a.frame.tS) < 1e-6);  // the file names keep microseconds
            QCOMPARE(cv::norm(a.frame.colour, b.frame.colour, cv::NORM_INF), 0.0);
            QCOMPARE(cv::norm(a.frame.depthMm, b.frame.depthMm, cv::NORM_INF), 0.0);  // 5 units per mm
            QVERIFY(live.truth() != nullptr && !live.truth()->persons.empty());
        }
        QCOMPARE(replay.next().status, sonopilot::devices::ReadStatus::EndOfStream);
    }

    void tumReplayReportsBadFrames() {
        QTemporaryDir dir;
        RgbdScene scene(Subject{}, SceneSpec{.walkers = 0}, halfCamera());
        writeTum(scene, 3, 30.0, dir.path().toStdString());
        QVERIFY(QFile::remove(dir.filePath("depth/0.033333.png")));
        {
            QFile truncated(dir.filePath("rgb/0.066667.png"));
            QVERIFY(truncated.open(QIODevice::WriteOnly));
            truncated.write("not a png");
        }
        sonopilot::devices::TumRgbdSource replay(dir.path().toStdString());
        QCOMPARE(replay.next().status, sonopilot::devices::ReadStatus::Ok);
        const auto missing = replay.next();
        QCOMPARE(missing.status, sonopilot::devices::ReadStatus::Corrupt);
        QVERIFY2(missing.error.find("0.033333") != std::string::npos, missing.error.c_str());
        const auto garbage = replay.next();
        QCOMPARE(garbage.status, sonopilot::devices::ReadStatus::Corrupt);
        QVERIFY2(garbage.error.find("0.066667") != std::string::npos, garbage.error.c_str());
        // A malformed list names its file and line.
        QFile list(dir.filePath("rgb.txt"));
        QVERIFY(list.open(QIODevice::Append));
        list.write("12.5\n");
        list.close();
        try {
            sonopilot::devices::TumRgbdSource bad(dir.path().toStdString());
            QFAIL("a malformed list was accepted");
        } catch (const sonopilot::DeviceError& e) {
            QVERIFY2(std::string(e.what()).find("rgb.txt:7") != std::string::npos, e.what());
        }
    }
};

QTEST_GUILESS_MAIN(TestSimRgbd)
#include "test_sim_rgbd.moc"
