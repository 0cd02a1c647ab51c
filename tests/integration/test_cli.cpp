// The `sonopilot` executable as a user meets it: exit statuses, error messages naming the bad option or key,
// configuration layering through the real files and environment, the session log, benchmarks and
// translations.

#include <QProcess>
#include <QTemporaryDir>
#include <QtTest>
#include <fstream>

#include <nlohmann/json.hpp>

namespace {

struct Result {
    int code = -1;
    QString out;
    QString err;
};

}  // namespace

class TestCli : public QObject {
    Q_OBJECT

    QTemporaryDir home_;

    Result run(const QStringList& args, const QProcessEnvironment& extra = {}) {
        QProcess p;
        auto env = QProcessEnvironment::systemEnvironment();
        env.insert("XDG_CONFIG_HOME", home_.path() + "/config");  // no user file unless a test writes one
        env.insert("XDG_STATE_HOME", home_.path() + "/state");
        env.insert("LANG", "C.UTF-8");
        env.remove("LANGUAGE");
        env.remove("LC_ALL");
        for (const auto& key : extra.keys()) {
            env.insert(key, extra.value(key));
        }
        p.setProcessEnvironment(env);
        p.start(SONOPILOT_BIN, args);
        if (!p.waitForFinished(60000)) {
            p.kill();
            return {};
        }
        return {p.exitStatus() == QProcess::NormalExit ? p.exitCode() : -2,
                QString::fromUtf8(p.readAllStandardOutput()), QString::fromUtf8(p.readAllStandardError())};
    }

    QString writeFile(const QString& relative, const std::string& text) {
        const QString path = home_.path() + "/" + relative;
        QDir().mkpath(QFileInfo(path).absolutePath());
        std::ofstream(path.toStdString()) << text;
        return path;
    }

private slots:
    void exitStatus_data() {
        QTest::addColumn<QStringList>("args");
        QTest::addColumn<int>("code");
        QTest::addColumn<QString>("outContains");
        QTest::addColumn<QString>("errContains");
        QTest::newRow("version") << QStringList{"--version"} << 0 << "sonopilot 0.1.0"
                                 << "";
        QTest::newRow("no arguments prints help") << QStringList{} << 0 << "Commands:"
                                                  << "";
        QTest::newRow("help") << QStringList{"--help"} << 0 << "selfcheck"
                              << "";
        QTest::newRow("unknown command") << QStringList{"frobnicate"} << 2 << ""
                                         << "unknown command 'frobnicate'";
        QTest::newRow("unknown global option") << QStringList{"--frob"} << 2 << ""
                                               << "frob";
        QTest::newRow("unknown command option") << QStringList{"config", "--print", "--frob"} << 2 << ""
                                                << "frob";
        QTest::newRow("missing option value") << QStringList{"config", "--print", "--set"} << 2 << ""
                                              << "set";
        QTest::newRow("config print") << QStringList{"config", "--print"} << 0 << "\"level\": \"info\""
                                      << "";
        QTest::newRow("config without action") << QStringList{"config"} << 2 << ""
                                               << "--print";
        QTest::newRow("config extra argument") << QStringList{"config", "--print", "x"} << 2 << ""
                                               << "'x'";
        QTest::newRow("set overrides")
            << QStringList{"config", "--print", "--set", "log.level=debug"} << 0 << "\"level\": \"debug\""
            << "";
        QTest::newRow("set before command")
            << QStringList{"--set", "log.file_count=9", "config", "--print"} << 0 << "\"file_count\": 9"
            << "";
        QTest::newRow("set unknown key")
            << QStringList{"config", "--print", "--set", "log.levle=debug"} << 2 << ""
            << "log.levle";
        QTest::newRow("set out of range")
            << QStringList{"config", "--print", "--set", "log.file_count=0"} << 2 << ""
            << "log.file_count = 0";
        QTest::newRow("set wrong type")
            << QStringList{"config", "--print", "--set", "devices.ultrasound.loop=2"} << 2 << ""
            << "must be true or false";
        QTest::newRow("missing config file")
            << QStringList{"--config", "/nonexistent/x.json", "config", "--print"} << 2 << ""
            << "/nonexistent/x.json";
        QTest::newRow("schema") << QStringList{"config", "--schema"} << 0 << "devices.robot.can_interface"
                                << "";
        QTest::newRow("bench list") << QStringList{"bench", "--list"} << 0 << "log"
                                    << "";
        QTest::newRow("bench unknown") << QStringList{"bench", "nosuch"} << 2 << ""
                                       << "unknown benchmark 'nosuch'";
        QTest::newRow("bench no name") << QStringList{"bench"} << 2 << ""
                                       << "--list";
        QTest::newRow("bench bad seconds") << QStringList{"bench", "log", "--seconds", "abc"} << 2 << ""
                                           << "--seconds";
        QTest::newRow("selfcheck") << QStringList{"selfcheck"} << 0 << "socketcan"
                                   << "";
        QTest::newRow("selfcheck bad interface survives")
            << QStringList{"selfcheck", "--set", "devices.robot.can_interface=nope0"} << 0 << "nope0"
            << "";
        QTest::newRow("detect without images") << QStringList{"detect"} << 2 << ""
                                               << "at least one image";
        QTest::newRow("detect bad roi") << QStringList{"detect", "--roi", "1,2,3", "x.png"} << 2 << ""
                                        << "--roi";
        QTest::newRow("detect bad spacing") << QStringList{"detect", "--spacing-mm", "-1", "x.png"} << 2 << ""
                                            << "--spacing-mm";
        QTest::newRow("detect bad roi in config")
            << QStringList{"detect", "--set", "ultrasound.roi=left", "x.png"} << 2 << ""
            << "ultrasound.roi";
        QTest::newRow("simulate without target") << QStringList{"simulate"} << 2 << ""
                                                 << "cohort";
        QTest::newRow("simulate cohort without out") << QStringList{"simulate", "cohort"} << 2 << ""
                                                     << "--out";
        QTest::newRow("simulate bad count")
            << QStringList{"simulate", "cohort", "--count", "0", "--out", "x"} << 2 << ""
            << "--count";
        QTest::newRow("simulate bad seed")
            << QStringList{"simulate", "cohort", "--seed", "-3", "--out", "x"} << 2 << ""
            << "--seed";
        QTest::newRow("simulate unwritable")
            << QStringList{"simulate", "cohort", "--out", "/nonexistent/dir/c.json"} << 1 << ""
            << "cannot write";
        QTest::newRow("selfcheck bad subject")
            << QStringList{"selfcheck", "--set", "devices.ultrasound.subject=/nonexistent.json"} << 0
            << "unavailable"
            << "";
        QTest::newRow("selfcheck required but not ready")
            << QStringList{"selfcheck", "--require-ready"} << 1 << "unavailable"
            << "not ready";
    }

    void exitStatus() {
        QFETCH(QStringList, args);
        QFETCH(int, code);
        QFETCH(QString, outContains);
        QFETCH(QString, errContains);
        const auto r = run(args);
        QVERIFY2(r.code == code, qPrintable(QString("exit %1, stderr: %2").arg(r.code).arg(r.err)));
        QVERIFY2(r.out.contains(outContains), qPrintable(r.out));
        QVERIFY2(r.err.contains(errContains), qPrintable(r.err));
    }

    void everyCommandHasHelp_data() {
        QTest::addColumn<QString>("command");
        QTest::addColumn<QString>("option");
        QTest::newRow("config") << "config"
                                << "--print";
        QTest::newRow("bench") << "bench"
                               << "--json";
        QTest::newRow("selfcheck") << "selfcheck"
                                   << "--require-ready";
    }
    void everyCommandHasHelp() {
        QFETCH(QString, command);
        QFETCH(QString, option);
        const auto r = run({command, "--help"});
        QCOMPARE(r.code, 0);
        QVERIFY2(r.out.contains("Usage: sonopilot " + command), qPrintable(r.out));
        QVERIFY2(r.out.contains(option), qPrintable(r.out));
        QVERIFY2(r.out.contains("--config"), qPrintable(r.out));  // global options are listed too
    }

    void helpListsEveryCommand() {
        const auto r = run({"--help"});
        for (const auto& c : {"config", "bench", "selfcheck", "detect", "simulate"}) {
            QVERIFY2(r.out.contains(QString("  ") + c), c);
        }
    }

    void malformedConfigFileGivesLineAndColumn() {
        const auto path = writeFile("bad.json", "{\n  \"log\": {\"level\": \"info\",,}\n}\n");
        const auto r = run({"--config", path, "config", "--print"});
        QCOMPARE(r.code, 2);
        QVERIFY2(r.err.contains(path + ":2:"), qPrintable(r.err));
        QVERIFY(r.out.isEmpty());
    }

    void userFileThenConfigThenSet() {
        writeFile("config/sonopilot/config.json", R"({"log": {"level": "warn", "file_count": 3}})");
        const auto cfg = writeFile("cfg.json", R"({"log": {"file_count": 4, "file_max_kib": 64}})");
        const auto r = run({"--config", cfg, "--set", "log.file_max_kib=99", "config", "--print"});
        QFile::remove(home_.path() + "/config/sonopilot/config.json");
        QCOMPARE(r.code, 0);
        const auto j = nlohmann::json::parse(r.out.toStdString());
        QCOMPARE(j["log"]["level"].get<std::string>(), std::string("warn"));
        QCOMPARE(j["log"]["file_count"].get<int>(), 4);
        QCOMPARE(j["log"]["file_max_kib"].get<int>(), 99);
    }

    void badUserFileNamesItself() {
        const auto path = writeFile("config/sonopilot/config.json", R"({"log": {"level": "loud"}})");
        const auto r = run({"config", "--print"});
        QFile::remove(path);
        QCOMPARE(r.code, 2);
        QVERIFY2(r.err.contains("log.level") && r.err.contains(path), qPrintable(r.err));
    }

    void selfCheckJsonAndSessionLog() {
        const auto r = run({"selfcheck", "--json"});
        QCOMPARE(r.code, 0);
        const auto lines = r.out.trimmed().split('\n');
        QCOMPARE(lines.size(), 6);
        for (const auto& line : lines) {
            const auto j = nlohmann::json::parse(line.toStdString());
            for (const char* key : {"role", "backend", "selected", "state", "detail"}) {
                QVERIFY2(j.contains(key), key);
            }
        }
        // The virtual patient is the default B-mode source, and it is ready.
        const auto first = nlohmann::json::parse(lines[0].toStdString());
        QCOMPARE(first["backend"].get<std::string>(), std::string("sim"));
        QVERIFY(first["selected"].get<bool>());
        QCOMPARE(first["state"].get<std::string>(), std::string("ready"));
        // So are the simulated CANopen drives, the default robot.
        const auto robot = nlohmann::json::parse(lines[2].toStdString());
        QCOMPARE(robot["backend"].get<std::string>(), std::string("canopen-sim"));
        QVERIFY(robot["selected"].get<bool>());
        QCOMPARE(robot["state"].get<std::string>(), std::string("ready"));
        // The job ran as a session: its log is JSON Lines under $XDG_STATE_HOME/sonopilot.
        QFile log(home_.path() + "/state/sonopilot/sonopilot.log");
        QVERIFY(log.open(QIODevice::ReadOnly));
        const auto logLines = QString::fromUtf8(log.readAll()).trimmed().split('\n');
        bool sawRobot = false;
        for (const auto& line : logLines) {
            const auto j = nlohmann::json::parse(line.toStdString());
            sawRobot =
                sawRobot || (j["cat"] == "selfcheck" && j["msg"].get<std::string>().find("robot/") == 0);
        }
        QVERIFY(sawRobot);
    }

    void stderrThresholdIsSeparateFromTheFileLevel() {
        const auto quiet = run({"selfcheck"});
        QCOMPARE(quiet.code, 0);
        QVERIFY2(!quiet.err.contains("selfcheck:"),
                 qPrintable(quiet.err));  // info stays out of stderr by default
        const auto loud = run({"selfcheck", "--set", "log.stderr_level=info"});
        QVERIFY2(loud.err.contains(" info  selfcheck: robot/socketcan"), qPrintable(loud.err));
    }

    void benchJsonHasFiguresWithUnits() {
        const auto r = run({"bench", "log", "--json", "--seconds", "0.2"});
        QCOMPARE(r.code, 0);
        const auto j = nlohmann::json::parse(r.out.toStdString());
        QCOMPARE(j["benchmark"].get<std::string>(), std::string("log"));
        for (const char* key : {"records_per_s", "push_p50_ns", "push_p99_ns", "dropped"}) {
            QVERIFY2(j.contains(key) && j[key].is_number(), key);
        }
        QVERIFY(j["records_per_s"].get<double>() > 0.0);
        QVERIFY(j["push_p50_ns"].get<double>() <= j["push_p99_ns"].get<double>());
    }

    void detectPrintsJsonLinesWithEveryField() {
        const QString images = SONOPILOT_SHARED_DATA "/carotid-cy/images/";
        const QString overlays = home_.path() + "/overlays";
        const auto r = run({"detect", "--spacing-mm", "0.06", "--overlay", overlays, images + "AAAAA.png",
                            images + "AAAIO.png", images + "AAAMS.png"});
        QVERIFY2(r.code == 0, qPrintable(r.err));
        const auto lines = r.out.trimmed().split('\n');
        QCOMPARE(lines.size(), 3);
        for (const auto& line : lines) {
            const auto j = nlohmann::json::parse(line.toStdString());
            for (const char* key : {"image", "ok", "cca", "clear", "penalty", "columns", "diameter_mm",
                                    "diameter_px", "near_wall", "far_wall", "far_li", "far_ma", "near_li",
                                    "intima_score", "imt_px", "imt_mm", "roi", "time_ms"}) {
                QVERIFY2(j.contains(key), key);
            }
            QVERIFY(j["ok"].get<bool>());
            QVERIFY(j["cca"].get<bool>());
            QVERIFY(j["diameter_mm"].is_number());
            QVERIFY(j["far_li"].size() >= 10);
            QCOMPARE(j["far_li"][0].size(), 2U);  // [x, y] in full-frame pixels
            QCOMPARE(j["roi"].size(), 4U);
            QVERIFY(j["far_li"][0][1].get<double>() > j["roi"][1].get<double>());
        }
        QCOMPARE(QDir(overlays).entryList({"*.png"}).size(), 3);
    }

    void detectWithoutSpacingGivesPixelsOnly() {
        const auto r = run({"detect", SONOPILOT_SHARED_DATA "/carotid-cy/images/AAAAA.png"});
        QCOMPARE(r.code, 0);
        const auto j = nlohmann::json::parse(r.out.toStdString());
        QVERIFY(j["diameter_mm"].is_null());
        QVERIFY(j["imt_mm"].is_null());
        QVERIFY(j["imt_px"].is_number());
        QVERIFY(j["diameter_px"].is_number());
    }

    void detectFixedRoi() {
        const auto r =
            run({"detect", "--roi", "120,60,560,440", SONOPILOT_SHARED_DATA "/carotid-cy/images/AAAAA.png"});
        QCOMPARE(r.code, 0);
        const auto j = nlohmann::json::parse(r.out.toStdString());
        QCOMPARE(j["roi"], nlohmann::json::parse("[120,60,560,440]"));
    }

    void detectReportsBadFilesAndGoesOn() {
        const auto bad = writeFile("not-an-image.png", "plain text, not a PNG");
        const auto r = run({"detect", bad, home_.path() + "/missing.png",
                            SONOPILOT_SHARED_DATA "/carotid-cy/images/AAAAA.png"});
        QCOMPARE(r.code, 1);
        const auto lines = r.out.trimmed().split('\n');
        QCOMPARE(lines.size(), 3);
        for (int i = 0; i < 2; ++i) {
            const auto j = nlohmann::json::parse(lines[i].toStdString());
            QCOMPARE(j["ok"].get<bool>(), false);
            QVERIFY(j["error"].is_string());
        }
        QVERIFY(nlohmann::json::parse(lines[2].toStdString())["ok"].get<bool>());
    }

    void simulateCohortWritesALoadableCohort() {
        const QString out = home_.path() + "/cohort.json";
        const auto r = run({"simulate", "cohort", "--count", "12", "--seed", "3", "--hard", "--out", out});
        QVERIFY2(r.code == 0, qPrintable(r.err));
        QFile f(out);
        QVERIFY(f.open(QIODevice::ReadOnly));
        const auto j = nlohmann::json::parse(f.readAll().toStdString());
        QCOMPARE(j["subjects"].size(), 12U);
        QCOMPARE(j["subjects"][0]["id"].get<std::string>(), std::string("hard0001"));
        const auto again =
            run({"simulate", "cohort", "--count", "12", "--seed", "3", "--hard", "--out", out + "2"});
        QFile f2(out + "2");
        QVERIFY(f2.open(QIODevice::ReadOnly));
        QCOMPARE(nlohmann::json::parse(f2.readAll().toStdString()), j);  // deterministic for a seed
    }

    void simulateFrameRendersWhatTheDetectorReads() {
        const auto subject = writeFile("subject.json", R"({"id": "cli", "seed": 9})");
        const QString png = home_.path() + "/frame.png";
        const auto r = run({"simulate", "frame", "--subject", subject, "--out", png});
        QVERIFY2(r.code == 0, qPrintable(r.err));
        QVERIFY(r.out.contains("plane 0.00 mm"));
        const auto d = run({"detect", "--spacing-mm", "0.0833", png});
        QCOMPARE(d.code, 0);
        const auto j = nlohmann::json::parse(d.out.toStdString());
        QVERIFY(j["cca"].get<bool>());
        QVERIFY(j["tissue_visible"].get<bool>());
        // --receive: the scanner's gain over the preset; 40 dB down, the detector sees no tissue.
        QCOMPARE(run({"simulate", "frame", "--subject", subject, "--out", png, "--receive", "-40,0"}).code,
                 0);
        const auto dim =
            nlohmann::json::parse(run({"detect", "--spacing-mm", "0.0833", png}).out.toStdString());
        QVERIFY(!dim["tissue_visible"].get<bool>());
        // --depth: the image 50 mm deep, as a scan's deep search sets it; the pixels grow with it, and the
        // artery measures the same.
        QCOMPARE(run({"simulate", "frame", "--subject", subject, "--out", png, "--depth", "50"}).code, 0);
        const auto deep = nlohmann::json::parse(
            run({"detect", "--spacing-mm", QString::number(50.0 / 480.0), png}).out.toStdString());
        QVERIFY(deep["cca"].get<bool>());
        const double shallowMm = j["diameter_mm"].get<double>();
        QVERIFY2(std::abs(deep["diameter_mm"].get<double>() - shallowMm) < 0.1 * shallowMm,
                 qPrintable(QString::fromStdString(deep["diameter_mm"].dump())));
        QCOMPARE(run({"simulate", "frame", "--subject", subject, "--out", png, "--depth", "70"}).code, 2);
        QCOMPARE(run({"simulate", "frame", "--subject", subject, "--out", png, "--receive", "6"}).code, 2);
        QCOMPARE(run({"simulate", "frame", "--subject", subject, "--out", png, "--receive", "nan,0"}).code,
                 2);
        QCOMPARE(run({"simulate", "frame", "--subject", subject, "--out", png, "--probe", "1,2,3"}).code, 2);
        QCOMPARE(run({"simulate", "frame", "--out", png}).code, 2);
        const auto bad = writeFile("bad-subject.json", R"({"id": "x", "cca_depth": 3})");
        const auto e = run({"simulate", "frame", "--subject", bad, "--out", png});
        QCOMPARE(e.code, 2);
        QVERIFY2(e.err.contains("cca_depth"), qPrintable(e.err));
    }

    void simulateSweepWritesAStrip() {
        const auto subject = writeFile("sweep-subject.json", R"({"id": "sweep"})");
        const QString png = home_.path() + "/sweep.png";
        const auto r = run({"simulate", "sweep", "--subject", subject, "--probe", "23,-10,-4,0,22,0", "--to",
                            "19,10,-4,0,22,0", "--steps", "5", "--out", png});
        QVERIFY2(r.code == 0, qPrintable(r.err));
        QFile f(png);
        QVERIFY(f.exists() && f.size() > 1000);
        QCOMPARE(
            run({"simulate", "sweep", "--subject", subject, "--probe", "23,0,-4,0,22,0", "--out", png}).code,
            2);
        QCOMPARE(run({"simulate", "sweep", "--subject", subject, "--probe", "23,0,-4,0,22,0", "--to",
                      "19,0,-4,0,22,0", "--steps", "1", "--out", png})
                     .code,
                 2);
    }

    void simulateRgbdWritesTum() {
        const auto subject = writeFile("rgbd-subject.json", R"({"id": "rgbd"})");
        const QString out = home_.path() + "/rgbd";
        const auto r = run({"simulate", "rgbd", "--subject", subject, "--frames", "2", "--out", out});
        QVERIFY2(r.code == 0, qPrintable(r.err));
        QVERIFY(QFile::exists(out + "/rgb.txt") && QFile::exists(out + "/depth.txt"));
        QVERIFY(QFile::exists(out + "/rgb/0.000000.png") && QFile::exists(out + "/depth/0.033333.png"));
        QFile truth(out + "/groundtruth.jsonl");
        QVERIFY(truth.open(QIODevice::ReadOnly));
        QCOMPARE(QString::fromUtf8(truth.readAll()).trimmed().split('\n').size(), 2);
    }

    void japaneseTranslationIsUsed() {
        QProcessEnvironment ja;
        ja.insert("LANGUAGE", "ja");
        ja.insert("LC_ALL", "ja_JP.UTF-8");
        const auto r = run({"--help"}, ja);
        QCOMPARE(r.code, 0);
        QVERIFY2(r.out.contains(QString::fromUtf8("コマンド")), qPrintable(r.out));
        const auto en = run({"--help"});
        QVERIFY(!en.out.contains(QString::fromUtf8("コマンド")));
    }
};

QTEST_GUILESS_MAIN(TestCli)
#include "test_cli.moc"
