#include "sonopilot/sim/subject.hpp"

#include <cmath>
#include <sstream>

#include "sonopilot/core/config.hpp"
#include "sonopilot/core/errors.hpp"

namespace sonopilot::sim {
namespace {

// Every number key of a subject, with the range a file may give it. The ranges are wide on purpose (they
// admit the hard tails); docs/virtual-patient.md gives the physiological ranges the cohort generator draws
// from.
struct NumberKey {
    const char* key;
    double Subject::*member;
    double min;
    double max;
};

constexpr NumberKey kNumbers[] = {
    {"neck_radius_mm", &Subject::neckRadiusMm, 35.0, 90.0},
    {"skin_mm", &Subject::skinMm, 0.5, 5.0},
    {"fat_mm", &Subject::fatMm, 0.0, 30.0},
    {"muscle_mm", &Subject::muscleMm, 1.0, 25.0},
    {"cca_depth_mm", &Subject::ccaDepthMm, 5.0, 45.0},
    {"cca_diameter_mm", &Subject::ccaDiameterMm, 3.0, 12.0},
    {"cca_lateral_mm", &Subject::ccaLateralMm, 5.0, 50.0},
    {"cca_yaw_deg", &Subject::ccaYawDeg, -45.0, 45.0},
    {"cca_pitch_deg", &Subject::ccaPitchDeg, -30.0, 30.0},
    {"imt_mm", &Subject::imtMm, 0.3, 2.0},
    {"ijv_diameter_mm", &Subject::ijvDiameterMm, 0.0, 25.0},
    {"ijv_lateral_mm", &Subject::ijvLateralMm, -30.0, 30.0},
    {"ijv_anterior_mm", &Subject::ijvAnteriorMm, -20.0, 20.0},
    {"ijv_collapse_mm", &Subject::ijvCollapseMm, 0.5, 15.0},
    {"heart_rate_bpm", &Subject::heartRateBpm, 30.0, 200.0},
    {"pulse_pct", &Subject::pulsePct, 0.0, 20.0},
    {"gain_db", &Subject::gainDb, -30.0, 30.0},
    {"speckle", &Subject::speckle, 0.0, 1.0},
    {"attenuation_db_cm_mhz", &Subject::attenuationDbCmMhz, 0.1, 2.5},
};

std::string range(double lo, double hi) {
    std::ostringstream out;
    out << "a number in [" << lo << ", " << hi << "]";
    return out.str();
}

double number(const nlohmann::json& v, const std::string& key, double lo, double hi,
              const std::string& origin) {
    if (!v.is_number() || !std::isfinite(v.get<double>()) || v.get<double>() < lo || v.get<double>() > hi) {
        throw ConfigError(key, v.dump(), "must be " + range(lo, hi), origin);
    }
    return v.get<double>();
}

void requireObject(const nlohmann::json& v, const std::string& key, const std::string& origin) {
    if (!v.is_object()) {
        throw ConfigError(key, v.dump(), "must be a JSON object", origin);
    }
}

std::array<double, 3> triple(const nlohmann::json& v, const std::string& key, double limit,
                             const std::string& origin) {
    if (!v.is_array() || v.size() != 3) {
        throw ConfigError(key, v.dump(), "must be an array of 3 numbers", origin);
    }
    std::array<double, 3> out{};
    for (std::size_t i = 0; i < 3; ++i) {
        out[i] = number(v[i], key + "[" + std::to_string(i) + "]", -limit, limit, origin);
    }
    return out;
}

// Checks an object's keys against the allowed ones, naming the first unknown one.
void onlyKeys(const nlohmann::json& obj, std::initializer_list<const char*> allowed,
              const std::string& prefix, const std::string& origin) {
    for (const auto& [name, value] : obj.items()) {
        bool known = false;
        for (const char* a : allowed) {
            known = known || name == a;
        }
        if (!known) {
            throw ConfigError(prefix + name, value.dump(), "unknown key", origin);
        }
    }
}

Motion motionFromJson(const nlohmann::json& j, const std::string& origin) {
    requireObject(j, "motion", origin);
    onlyKeys(j, {"breathing_mm", "breathing_s", "events"}, "motion.", origin);
    Motion m;
    if (j.contains("breathing_mm")) {
        m.breathingMm = number(j["breathing_mm"], "motion.breathing_mm", 0.0, 10.0, origin);
    }
    if (j.contains("breathing_s")) {
        m.breathingS = number(j["breathing_s"], "motion.breathing_s", 1.0, 20.0, origin);
    }
    if (j.contains("events")) {
        if (!j["events"].is_array()) {
            throw ConfigError("motion.events", j["events"].dump(), "must be an array of events", origin);
        }
        for (std::size_t i = 0; i < j["events"].size(); ++i) {
            const auto& e = j["events"][i];
            const std::string key = "motion.events[" + std::to_string(i) + "]";
            requireObject(e, key, origin);
            onlyKeys(e, {"t_s", "translation_mm", "rotation_deg"}, key + ".", origin);
            MotionEvent ev;
            if (!e.contains("t_s")) {
                throw ConfigError(key + ".t_s", "(missing)", "every event needs its time", origin);
            }
            ev.tS = number(e["t_s"], key + ".t_s", 0.0, 3600.0, origin);
            if (e.contains("translation_mm")) {
                ev.translationMm = triple(e["translation_mm"], key + ".translation_mm", 50.0, origin);
            }
            if (e.contains("rotation_deg")) {
                ev.rotationDeg = triple(e["rotation_deg"], key + ".rotation_deg", 90.0, origin);
            }
            m.events.push_back(ev);
        }
    }
    return m;
}

Confounder confounderFromJson(const nlohmann::json& j, const std::string& key, const std::string& origin) {
    requireObject(j, key, origin);
    onlyKeys(j, {"depth_mm", "length_mm", "height_mm", "lateral_mm"}, key + ".", origin);
    Confounder c;
    const auto take = [&](const char* name, double& field, double lo, double hi) {
        if (j.contains(name)) {
            field = number(j[name], key + "." + name, lo, hi, origin);
        }
    };
    take("depth_mm", c.depthMm, 2.0, 45.0);
    take("length_mm", c.lengthMm, 1.0, 60.0);
    take("height_mm", c.heightMm, 0.5, 15.0);
    take("lateral_mm", c.lateralMm, -40.0, 40.0);
    return c;
}

}  // namespace

Subject subjectFromJson(const nlohmann::json& j, const std::string& origin) {
    requireObject(j, "(subject)", origin);
    Subject s;
    for (const auto& [name, value] : j.items()) {
        if (name == "id") {
            if (!value.is_string() || value.get<std::string>().empty()) {
                throw ConfigError("id", value.dump(), "must be a non-empty string", origin);
            }
            s.id = value.get<std::string>();
        } else if (name == "seed") {
            if (!value.is_number_unsigned()) {
                throw ConfigError("seed", value.dump(), "must be a non-negative integer", origin);
            }
            s.seed = value.get<std::uint64_t>();
        } else if (name == "motion") {
            s.motion = motionFromJson(value, origin);
        } else if (name == "confounders") {
            if (!value.is_array() || value.size() > kMaxConfounders) {
                throw ConfigError(
                    "confounders", value.dump().substr(0, 60),
                    "must be an array of at most " + std::to_string(kMaxConfounders) + " dark gaps", origin);
            }
            for (std::size_t i = 0; i < value.size(); ++i) {
                s.confounders.push_back(
                    confounderFromJson(value[i], "confounders[" + std::to_string(i) + "]", origin));
            }
        } else {
            const NumberKey* spec = nullptr;
            for (const auto& k : kNumbers) {
                spec = name == k.key ? &k : spec;
            }
            if (spec == nullptr) {
                throw ConfigError(name, value.dump(), "unknown key", origin);
            }
            s.*(spec->member) = number(value, name, spec->min, spec->max, origin);
        }
    }
    // The artery must lie under the skin, whatever the separate keys say.
    if (s.ccaDepthMm - 0.5 * s.ccaDiameterMm - s.imtMm < s.skinMm) {
        throw ConfigError("cca_depth_mm", std::to_string(s.ccaDepthMm),
                          "must leave the artery's wall below the skin (depth - diameter/2 - imt > skin_mm)",
                          origin);
    }
    return s;
}

nlohmann::json toJson(const Subject& s) {
    nlohmann::json j = {{"id", s.id}, {"seed", s.seed}};
    for (const auto& k : kNumbers) {
        j[k.key] = s.*(k.member);
    }
    nlohmann::json events = nlohmann::json::array();
    for (const auto& e : s.motion.events) {
        events.push_back(
            {{"t_s", e.tS}, {"translation_mm", e.translationMm}, {"rotation_deg", e.rotationDeg}});
    }
    j["motion"] = {
        {"breathing_mm", s.motion.breathingMm}, {"breathing_s", s.motion.breathingS}, {"events", events}};
    nlohmann::json confounders = nlohmann::json::array();
    for (const auto& c : s.confounders) {
        confounders.push_back({{"depth_mm", c.depthMm},
                               {"length_mm", c.lengthMm},
                               {"height_mm", c.heightMm},
                               {"lateral_mm", c.lateralMm}});
    }
    j["confounders"] = confounders;
    return j;
}

std::vector<Subject> loadSubjects(const std::filesystem::path& path) {
    const auto j = config::readJsonFile(path, "--subjects");
    std::vector<Subject> out;
    if (j.is_object() && j.contains("subjects")) {
        onlyKeys(j, {"subjects"}, "", path.string());
        if (!j["subjects"].is_array() || j["subjects"].empty()) {
            throw ConfigError("subjects", j["subjects"].dump().substr(0, 40), "must be a non-empty array",
                              path.string());
        }
        for (std::size_t i = 0; i < j["subjects"].size(); ++i) {
            try {
                out.push_back(subjectFromJson(j["subjects"][i], path.string()));
            } catch (const ConfigError& e) {
                throw ConfigError("subjects[" + std::to_string(i) + "]." + e.key(), e.value(), e.allowed(),
                                  e.origin());
            }
        }
    } else {
        out.push_back(subjectFromJson(j, path.string()));
    }
    return out;
}

}  // namespace sonopilot::sim
