// Configuration: the four layers, and every way a value is rejected.

#include <QRegularExpression>
#include <QTemporaryDir>
#include <QtTest>
#include <fstream>
#include <sstream>

#include "sonopilot/core/config.hpp"
#include "sonopilot/core/errors.hpp"

using sonopilot::ConfigError;
using sonopilot::ConfigParseError;
using namespace sonopilot::config;

namespace {
nlohmann::json::json_pointer pointerFor(const std::string& key) {
    auto pointer = "/" + key;
    std::replace(pointer.begin(), pointer.end(), '.', '/');
    return nlohmann::json::json_pointer(pointer);
}

std::filesystem::path writeFile(const QTemporaryDir& dir, const char* name, const std::string& text) {
    const auto path = std::filesystem::path(dir.path().toStdString()) / name;
    std::ofstream(path) << text;
    return path;
}
}  // namespace

class TestConfig : public QObject {
    Q_OBJECT

private slots:
    void defaultsComeFromTheSchema() {
        const Config config;
        QCOMPARE(config.getString("log.level"), std::string("info"));
        QCOMPARE(config.getInt("log.file_count"), 5LL);
        QCOMPARE(config.getString("devices.robot.can_interface"), std::string("can0"));
        QCOMPARE(config.getBool("devices.ultrasound.loop"), false);
        for (const auto& spec : Schema::builtin().keys()) {
            QCOMPARE(config.effective().at(pointerFor(spec.key)), spec.defaultValue);
        }
    }

    void layersApplyInOrder() {
        QTemporaryDir dir;
        const auto user = writeFile(dir, "user.json", R"({"log": {"level": "warn", "file_count": 7}})");
        const auto file = writeFile(dir, "cfg.json", R"({"log": {"file_count": 9, "file_max_kib": 64}})");
        Sources sources{.userFile = user, .configFile = file, .sets = {"log.file_max_kib=128"}};
        const auto config = Config::load(sources);
        QCOMPARE(config.getString("log.level"), std::string("warn"));  // user file over defaults
        QCOMPARE(config.getInt("log.file_count"), 9LL);                // --config over user file
        QCOMPARE(config.getInt("log.file_max_kib"), 128LL);            // --set over --config
        QCOMPARE(config.getString("devices.robot.can_interface"), std::string("can0"));  // untouched default
    }

    void missingUserFileIsSkipped() {
        const Sources sources{.userFile = std::filesystem::path("/nonexistent/sonopilot/config.json")};
        QCOMPARE(Config::load(sources).getString("log.level"), std::string("info"));
    }

    void missingConfigFileIsAnError() {
        const Sources sources{.configFile = std::filesystem::path("/nonexistent/cfg.json")};
        try {
            (void)Config::load(sources);
            QFAIL("no error for a missing --config file");
        } catch (const ConfigError& e) {
            QCOMPARE(e.key(), std::string("--config"));
            QVERIFY(std::string(e.what()).find("/nonexistent/cfg.json") != std::string::npos);
        }
    }

    void userConfigPathFollowsXdg() {
        qputenv("XDG_CONFIG_HOME", "/tmp/xdg-test");
        QCOMPARE(userConfigPath()->string(), std::string("/tmp/xdg-test/sonopilot/config.json"));
        qunsetenv("XDG_CONFIG_HOME");
        qputenv("HOME", "/home/op");
        QCOMPARE(userConfigPath()->string(), std::string("/home/op/.config/sonopilot/config.json"));
    }

    void rejectsInvalidLayer_data() {
        QTest::addColumn<QString>("json");
        QTest::addColumn<QString>("key");
        QTest::addColumn<QString>("allowed");
        QTest::newRow("unknown top-level key") << R"({"lgo": {"level": "info"}})"
                                               << "lgo"
                                               << "unknown key";
        QTest::newRow("unknown nested key, suggestion") << R"({"log": {"levle": "info"}})"
                                                        << "log.levle"
                                                        << "did you mean log.level?";
        QTest::newRow("unknown leaf under a group") << R"({"devices": {"robot": {"speed": 1}}})"
                                                    << "devices.robot.speed"
                                                    << "unknown key";
        QTest::newRow("string for integer") << R"({"log": {"file_count": "5"}})"
                                            << "log.file_count"
                                            << "must be an integer in [1, 100]";
        QTest::newRow("fraction for integer") << R"({"log": {"file_count": 5.5}})"
                                              << "log.file_count"
                                              << "must be an integer";
        QTest::newRow("integer above range") << R"({"log": {"file_count": 101}})"
                                             << "log.file_count"
                                             << "[1, 100]";
        QTest::newRow("integer below range") << R"({"log": {"file_count": 0}})"
                                             << "log.file_count"
                                             << "[1, 100]";
        QTest::newRow("choice not listed") << R"({"log": {"level": "verbose"}})"
                                           << "log.level"
                                           << "must be one of trace, debug, info, warn, error";
        QTest::newRow("number for choice") << R"({"log": {"level": 3}})"
                                           << "log.level"
                                           << "must be one of";
        QTest::newRow("string for bool") << R"({"devices": {"ultrasound": {"loop": "yes"}}})"
                                         << "devices.ultrasound.loop"
                                         << "must be true or false";
        QTest::newRow("null for non-nullable") << R"({"devices": {"robot": {"can_interface": null}}})"
                                               << "devices.robot.can_interface"
                                               << "must be a string";
        QTest::newRow("value where a group belongs") << R"({"log": 3})"
                                                     << "log"
                                                     << "must be an object";
        QTest::newRow("top level not an object") << R"([1, 2])"
                                                 << "(top level)"
                                                 << "must be a JSON object";
    }

    void rejectsInvalidLayer() {
        QFETCH(QString, json);
        QFETCH(QString, key);
        QFETCH(QString, allowed);
        Config config;
        const auto before = config.effective();
        try {
            config.merge(parseJson(json.toStdString(), "test.json"), "test.json");
            QFAIL("layer accepted");
        } catch (const ConfigError& e) {
            QCOMPARE(QString::fromStdString(e.key()), key);
            QVERIFY2(QString::fromStdString(e.allowed()).contains(allowed), e.what());
            QCOMPARE(e.origin(), std::string("test.json"));
            QVERIFY2(QString(e.what()).contains(key), e.what());
        }
        QCOMPARE(config.effective(), before);  // nothing of a rejected layer is merged
    }

    void reportsMalformedJsonPosition_data() {
        QTest::addColumn<QString>("text");
        QTest::addColumn<int>("line");
        QTest::addColumn<int>("column");
        QTest::newRow("missing value") << "{\n  \"log\": {\n    \"level\": ,\n  }\n}" << 3 << 14;
        QTest::newRow("trailing comma") << "{\"log\": {\"level\": \"info\",}}" << 1 << 26;
        QTest::newRow("unterminated string") << "{\n\"log\": \"abc\n}" << 2 << 12;
        QTest::newRow("empty file") << "" << 1 << 1;
        QTest::newRow("bare word") << "\n\n   hello" << 3 << 4;
    }

    void reportsMalformedJsonPosition() {
        QFETCH(QString, text);
        QFETCH(int, line);
        QFETCH(int, column);
        QTemporaryDir dir;
        const auto file = writeFile(dir, "bad.json", text.toStdString());
        try {
            (void)Config::load(Sources{.configFile = file});
            QFAIL("malformed JSON accepted");
        } catch (const ConfigParseError& e) {
            QCOMPARE(e.line(), line);
            QCOMPARE(e.column(), column);
            QCOMPARE(e.file(), file.string());
            const auto where =
                file.string() + ":" + std::to_string(line) + ":" + std::to_string(column) + ":";
            QVERIFY2(std::string(e.what()).rfind(where, 0) == 0, e.what());
        }
    }

    void setOverrides_data() {
        QTest::addColumn<QString>("assignment");
        QTest::addColumn<QString>("key");
        QTest::addColumn<QString>("expectedJson");
        QTest::newRow("plain word for a choice") << "log.level=debug"
                                                 << "log.level"
                                                 << R"("debug")";
        QTest::newRow("quoted string") << R"(log.level="error")"
                                       << "log.level"
                                       << R"("error")";
        QTest::newRow("integer") << "log.file_count=7"
                                 << "log.file_count"
                                 << "7";
        QTest::newRow("bool") << "devices.ultrasound.loop=true"
                              << "devices.ultrasound.loop"
                              << "true";
        QTest::newRow("string that looks like a number") << "devices.robot.can_interface=1"
                                                         << "devices.robot.can_interface"
                                                         << R"("1")";
        QTest::newRow("fixed roi") << "ultrasound.roi=10,20,600,400"
                                   << "ultrasound.roi"
                                   << R"("10,20,600,400")";
        QTest::newRow("spacing") << "ultrasound.spacing_mm=0.06"
                                 << "ultrasound.spacing_mm"
                                 << "0.06";
        QTest::newRow("spacing back to unknown") << "ultrasound.spacing_mm=null"
                                                 << "ultrasound.spacing_mm"
                                                 << "null";
        QTest::newRow("path with equals sign") << "devices.ultrasound.folder=/data/a=b"
                                               << "devices.ultrasound.folder"
                                               << R"("/data/a=b")";
    }

    void setOverrides() {
        QFETCH(QString, assignment);
        QFETCH(QString, key);
        QFETCH(QString, expectedJson);
        Config config;
        config.set(assignment.toStdString());
        QCOMPARE(config.effective().at(pointerFor(key.toStdString())),
                 nlohmann::json::parse(expectedJson.toStdString()));
    }

    void setRejects_data() {
        QTest::addColumn<QString>("assignment");
        QTest::addColumn<QString>("key");
        QTest::newRow("unknown key") << "log.colour=red"
                                     << "log.colour";
        QTest::newRow("no equals sign") << "log.level"
                                        << "log.level";
        QTest::newRow("empty key") << "=3"
                                   << "=3";
        QTest::newRow("word for integer") << "log.file_count=abc"
                                          << "log.file_count";
        QTest::newRow("out of range") << "log.file_max_kib=1"
                                      << "log.file_max_kib";
        QTest::newRow("group as leaf") << "devices.robot=3"
                                       << "devices.robot";
    }

    void setRejects() {
        QFETCH(QString, assignment);
        QFETCH(QString, key);
        Config config;
        try {
            config.set(assignment.toStdString());
            QFAIL("accepted");
        } catch (const ConfigError& e) {
            QCOMPARE(QString::fromStdString(e.key()), key);
            QCOMPARE(e.origin(), std::string("--set"));
        }
    }

    void schemaRejectsBadDefinitions() {
        Schema schema;
        schema.add({.key = "a.b", .type = ValueType::Integer, .defaultValue = 1, .min = 0, .max = 2});
        QVERIFY_THROWS_EXCEPTION(std::logic_error, schema.add({.key = "a.b", .defaultValue = "x"}));
        QVERIFY_THROWS_EXCEPTION(
            std::logic_error,
            schema.add({.key = "a.c", .type = ValueType::Integer, .defaultValue = 5, .min = 0, .max = 2}));
        const Config config(schema);
        QVERIFY_THROWS_EXCEPTION(std::logic_error, (void)config.getString("a.b"));  // wrong type asked
        QVERIFY_THROWS_EXCEPTION(std::logic_error, (void)config.getInt("a.zzz"));   // not in the schema
    }

    // docs/configuration.md must list exactly the schema's keys, each with its default.
    void documentationMatchesSchema() {
        std::ifstream in(SONOPILOT_SOURCE_DIR "/docs/configuration.md");
        QVERIFY(in.good());
        std::stringstream text;
        text << in.rdbuf();
        const QString doc = QString::fromStdString(text.str());
        const QRegularExpression row(R"(^\| `([a-z0-9_.]+)` \| ([a-z]+) \| `([^`]*)` \|)",
                                     QRegularExpression::MultilineOption);
        QMap<QString, QString> documented;
        for (auto it = row.globalMatch(doc); it.hasNext();) {
            const auto m = it.next();
            documented.insert(m.captured(1), m.captured(3));
        }
        QStringList schemaKeys;
        for (const auto& spec : Schema::builtin().keys()) {
            const auto key = QString::fromStdString(spec.key);
            schemaKeys << key;
            QVERIFY2(documented.contains(key), qPrintable("undocumented key " + key));
            QCOMPARE(documented.value(key), QString::fromStdString(spec.defaultValue.dump()));
        }
        for (const auto& key : documented.keys()) {
            QVERIFY2(schemaKeys.contains(key), qPrintable("documented key not in the schema: " + key));
        }
    }
};

QTEST_GUILESS_MAIN(TestConfig)
#include "test_config.moc"
