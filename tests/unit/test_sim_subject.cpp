// Virtual-patient subjects: the JSON schema (defaults, unknown keys, types, ranges), cohort and
// single-subject files, and cohorts drawn from the documented ranges.

#include <QTemporaryDir>
#include <QtTest>
#include <cmath>
#include <fstream>
#include <set>

#include "sonopilot/core/errors.hpp"
#include "sonopilot/sim/anatomy.hpp"
#include "sonopilot/sim/cohort.hpp"

using namespace sonopilot;
using namespace sonopilot::sim;

class TestSimSubject : public QObject {
    Q_OBJECT

    QTemporaryDir dir_;

    std::filesystem::path write(const char* name, const std::string& text) {
        const auto path = std::filesystem::path(dir_.path().toStdString()) / name;
        std::ofstream(path) << text;
        return path;
    }

private slots:
    void missingKeysTakeTheDefaults() {
        const Subject s =
            subjectFromJson(nlohmann::json::parse(R"({"id": "a", "cca_diameter_mm": 7.5})"), "t");
        const Subject defaults;
        QCOMPARE(s.id, std::string("a"));
        QCOMPARE(s.ccaDiameterMm, 7.5);
        QCOMPARE(s.ccaDepthMm, defaults.ccaDepthMm);
        QCOMPARE(s.ijvCollapseMm, defaults.ijvCollapseMm);
        QVERIFY(s.confounders.empty());
        QVERIFY(s.motion.events.empty());
    }

    void everyKeyOfTheIssueSchemaIsRead() {
        const auto j = nlohmann::json::parse(R"({
            "id": "full", "seed": 42, "neck_radius_mm": 60, "skin_mm": 2, "fat_mm": 5, "muscle_mm": 8,
            "cca_depth_mm": 20, "cca_diameter_mm": 6.5, "cca_lateral_mm": 25, "cca_yaw_deg": 5, "cca_pitch_deg": -3,
            "ijv_diameter_mm": 12, "ijv_lateral_mm": 7, "ijv_anterior_mm": 3, "ijv_collapse_mm": 4,
            "heart_rate_bpm": 65, "pulse_pct": 8, "gain_db": -3, "speckle": 0.9, "attenuation_db_cm_mhz": 0.7,
            "motion": {"breathing_mm": 1.0, "breathing_s": 4.5,
                       "events": [{"t_s": 30, "translation_mm": [1, 2, 3], "rotation_deg": [0, 10, 0]}]},
            "confounders": [{"depth_mm": 9, "length_mm": 15, "height_mm": 3, "lateral_mm": -4}]})");
        const Subject s = subjectFromJson(j, "t");
        QCOMPARE(s.seed, 42ULL);
        QCOMPARE(s.ccaYawDeg, 5.0);
        QCOMPARE(s.attenuationDbCmMhz, 0.7);
        QCOMPARE(s.motion.events.size(), 1U);
        QCOMPARE(s.motion.events[0].rotationDeg[1], 10.0);
        QCOMPARE(s.confounders.size(), 1U);
        QCOMPARE(s.confounders[0].lateralMm, -4.0);
        // And it survives a round trip.
        const Subject again = subjectFromJson(toJson(s), "t");
        QCOMPARE(toJson(again), toJson(s));
    }

    void rejects_data() {
        QTest::addColumn<QString>("json");
        QTest::addColumn<QString>("key");
        QTest::newRow("unknown key") << R"({"cca_diameter": 6})"
                                     << "cca_diameter";
        QTest::newRow("unknown motion key") << R"({"motion": {"breath_mm": 1}})"
                                            << "motion.breath_mm";
        QTest::newRow("unknown event key") << R"({"motion": {"events": [{"t_s": 1, "angle": 3}]}})"
                                           << "motion.events[0].angle";
        QTest::newRow("event without time") << R"({"motion": {"events": [{"rotation_deg": [0, 1, 0]}]}})"
                                            << "motion.events[0].t_s";
        QTest::newRow("short translation")
            << R"({"motion": {"events": [{"t_s": 1, "translation_mm": [1, 2]}]}})"
            << "motion.events[0].translation_mm";
        QTest::newRow("unknown confounder key") << R"({"confounders": [{"depth_mm": 5, "width_mm": 2}]})"
                                                << "confounders[0].width_mm";
        QTest::newRow("string for number") << R"({"cca_depth_mm": "20"})"
                                           << "cca_depth_mm";
        QTest::newRow("out of range") << R"({"cca_diameter_mm": 30})"
                                      << "cca_diameter_mm";
        QTest::newRow("speckle above 1") << R"({"speckle": 1.5})"
                                         << "speckle";
        QTest::newRow("negative seed") << R"({"seed": -1})"
                                       << "seed";
        QTest::newRow("empty id") << R"({"id": ""})"
                                  << "id";
        QTest::newRow("artery above the skin") << R"({"cca_depth_mm": 5, "cca_diameter_mm": 8})"
                                               << "cca_depth_mm";
        QTest::newRow("not an object") << R"([1, 2])"
                                       << "(subject)";
    }
    void rejects() {
        QFETCH(QString, json);
        QFETCH(QString, key);
        try {
            (void)subjectFromJson(nlohmann::json::parse(json.toStdString()), "subject.json");
            QFAIL("accepted");
        } catch (const ConfigError& e) {
            QCOMPARE(QString::fromStdString(e.key()), key);
            QCOMPARE(e.origin(), std::string("subject.json"));
        }
    }

    void loadsCohortAndSingleSubjectFiles() {
        const auto single = write("one.json", R"({"id": "only", "cca_depth_mm": 15})");
        const auto cohort = write("many.json", R"({"subjects": [{"id": "a"}, {"id": "b", "gain_db": 3}]})");
        QCOMPARE(loadSubjects(single).size(), 1U);
        QCOMPARE(loadSubjects(single)[0].ccaDepthMm, 15.0);
        const auto many = loadSubjects(cohort);
        QCOMPARE(many.size(), 2U);
        QCOMPARE(many[1].gainDb, 3.0);
    }

    void badFilesNameTheProblem() {
        const auto inCohort = write("bad.json", R"({"subjects": [{"id": "a"}, {"id": "b", "pulse": 3}]})");
        try {
            (void)loadSubjects(inCohort);
            QFAIL("accepted");
        } catch (const ConfigError& e) {
            QCOMPARE(e.key(), std::string("subjects[1].pulse"));
        }
        const auto malformed = write("broken.json", "{\n  \"id\": \"a\",\n  \"seed\": ,\n}");
        try {
            (void)loadSubjects(malformed);
            QFAIL("accepted");
        } catch (const ConfigParseError& e) {
            QCOMPARE(e.line(), 3);
        }
        QVERIFY_THROWS_EXCEPTION(ConfigError, (void)loadSubjects("/nonexistent/cohort.json"));
        QVERIFY_THROWS_EXCEPTION(ConfigError, (void)loadSubjects(write("empty.json", R"({"subjects": []})")));
    }

    void cohortsAreDeterministicAndValid_data() {
        QTest::addColumn<bool>("hard");
        QTest::newRow("default") << false;
        QTest::newRow("hard") << true;
    }
    void cohortsAreDeterministicAndValid() {
        QFETCH(bool, hard);
        const auto a = drawCohort(200, 11, hard);
        const auto b = drawCohort(200, 11, hard);
        const auto c = drawCohort(200, 12, hard);
        QCOMPARE(a.size(), 200U);
        QCOMPARE(cohortToJson(a), cohortToJson(b));
        QVERIFY(cohortToJson(a) != cohortToJson(c));
        std::set<std::string> ids;
        for (const auto& s : a) {
            ids.insert(s.id);
            // Every drawn subject is a valid subject file.
            const Subject again = subjectFromJson(toJson(s), "drawn");
            QCOMPARE(toJson(again), toJson(s));
            // The beam over the artery passes lateral of the trachea's air: the air column's quadric stays
            // above 1 all along it (its minimum over the line, c - b^2 / 4a).
            const Eigen::Isometry3d probe = probeOverCca(s, 0.0, 0.0).patientFromProbe;
            const auto line =
                anatomyAt(s, 0.0, 0.0).trachea.alongLine(probe.translation(), probe.linear().col(2));
            QVERIFY2(line.a > 0.0 && line.c - line.b * line.b / (4.0 * line.a) > 1.0, s.id.c_str());
            // And the artery's lumen lies outside the trachea's cartilage wall, by more than half a
            // millimetre (the draw keeps a millimetre): the distance from the air column's axis is its radius
            // times the square root of its quadric.
            const Anatomy anatomy = anatomyAt(s, 0.0, 0.0);
            const Eigen::Vector3d fromTrachea = anatomy.ccaCentre - anatomy.trachea.centre;
            const double apartMm =
                kTracheaAirRadiusMm * std::sqrt(fromTrachea.dot(anatomy.trachea.shape * fromTrachea));
            QVERIFY2(apartMm - anatomy.ccaLumenRadiusMm > kTracheaAirRadiusMm + anatomy.tracheaWallMm + 0.5,
                     s.id.c_str());
            if (!hard) {  // the documented default ranges
                QVERIFY(s.ccaDiameterMm >= 5.0 && s.ccaDiameterMm <= 9.0);
                QVERIFY(s.ccaDepthMm >= 10.0 && s.ccaDepthMm <= 30.0);
                QVERIFY(s.pulsePct >= 5.0 && s.pulsePct <= 10.0);
                QVERIFY(s.confounders.empty() && s.motion.events.empty());
            }
        }
        QCOMPARE(ids.size(), 200U);
    }

    // A distance along the skin from the point over the CCA, as probeOverCca's lateral offset across the
    // patient frame: the same on a near-flat neck, shorter round a small neck's side, the side itself past
    // it; and the skin point it gives lies that far along the skin.
    void aDistanceAlongTheSkinIsOffsetAcross_data() {
        QTest::addColumn<double>("neckRadiusMm");
        QTest::addColumn<double>("ccaLateralMm");
        QTest::addColumn<double>("alongMm");
        QTest::addColumn<double>("acrossMm");
        QTest::newRow("a near-flat neck") << 5000.0 << 20.0 << 15.0 << 15.0;
        QTest::newRow("round a small neck's side") << 46.15 << 35.28 << 10.0 << 5.57;
        QTest::newRow("past the side") << 46.0 << 40.0 << 30.0 << 6.0;
    }
    void aDistanceAlongTheSkinIsOffsetAcross() {
        QFETCH(double, neckRadiusMm);
        QFETCH(double, ccaLateralMm);
        QFETCH(double, alongMm);
        QFETCH(double, acrossMm);
        Subject s;
        s.neckRadiusMm = neckRadiusMm;
        s.ccaLateralMm = ccaLateralMm;
        const double across = lateralOffsetAlongSkinMm(s, alongMm);
        QVERIFY2(std::abs(across - acrossMm) < 0.01, qPrintable(QString::number(across)));
        // The arc between the two skin points (the probe's face just on the skin) along the neck's circle.
        const Eigen::Vector3d a = probeOverCca(s, 0.0, 0.0).patientFromProbe.translation();
        const Eigen::Vector3d b = probeOverCca(s, across, 0.0).patientFromProbe.translation();
        const Eigen::Vector3d axis(0.0, 0.0, -neckRadiusMm);
        const double arc =
            neckRadiusMm *
            std::acos(std::clamp((a - axis).normalized().dot((b - axis).normalized()), -1.0, 1.0));
        const double sideArc =
            neckRadiusMm * (0.5 * 3.14159265358979323846 - std::asin(ccaLateralMm / neckRadiusMm));
        QVERIFY2(std::abs(arc - std::min(alongMm, sideArc)) < 0.01, qPrintable(QString::number(arc)));
    }

    void hardCohortsHaveTheirTailsAndConfounders() {
        const auto hard = drawCohort(200, 5, true);
        int confounded = 0;
        int ijvOver = 0;
        int events = 0;
        int tails = 0;
        for (const auto& s : hard) {
            confounded += s.confounders.empty() ? 0 : 1;
            ijvOver += std::abs(s.ijvLateralMm) <= 1.0 && s.ijvAnteriorMm > 0.5 * s.ccaDiameterMm ? 1 : 0;
            events += s.motion.events.empty() ? 0 : 1;
            tails += s.ccaDiameterMm < 5.0 || s.ccaDiameterMm > 9.0 || s.ccaDepthMm > 30.0 ||
                             std::abs(s.ccaYawDeg) > 10.0
                         ? 1
                         : 0;
        }
        QVERIFY2(confounded > 60 && ijvOver > 30 && events > 60 && tails > 20,
                 qPrintable(QString("%1 %2 %3 %4").arg(confounded).arg(ijvOver).arg(events).arg(tails)));
    }
};

QTEST_GUILESS_MAIN(TestSimSubject)
#include "test_sim_subject.moc"
