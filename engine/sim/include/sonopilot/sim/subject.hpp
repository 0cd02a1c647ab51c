#pragma once
// A virtual patient's anatomy, acoustics and motion, as written in a subject JSON file
// (docs/virtual-patient.md). Keys are in mm, degrees and seconds as named; unknown keys are errors; missing
// keys take the defaults below.

#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace sonopilot::sim {

struct MotionEvent {
    double tS = 0.0;                        ///< when it starts, s after the sequence starts
    std::array<double, 3> translationMm{};  ///< of the neck in the patient frame
    std::array<double, 3> rotationDeg{};    ///< about the patient frame's x, y, z
};

struct Motion {
    double breathingMm = 0.0;         ///< amplitude of the breathing displacement (anterior)
    double breathingS = 4.0;          ///< breathing period
    std::vector<MotionEvent> events;  ///< head turns and swallowing
};

/// The renderer draws up to this many confounding gaps; a subject file may not ask for more.
inline constexpr std::size_t kMaxConfounders = 8;

struct Confounder {
    double depthMm = 8.0;    ///< skin to centre
    double lengthMm = 12.0;  ///< along the neck
    double heightMm = 3.0;   ///< in depth
    double lateralMm = 0.0;  ///< from the CCA's axis
};

struct Subject {
    std::string id = "subject";
    std::uint64_t seed = 1;
    // Neck and layers
    double neckRadiusMm = 58.0;
    double skinMm = 1.8;
    double fatMm = 4.0;
    double muscleMm = 7.0;  ///< sternocleidomastoid
    // Common carotid artery
    double ccaDepthMm = 18.0;  ///< skin to lumen centre
    double ccaDiameterMm = 6.3;
    double ccaLateralMm = 22.0;  ///< from the neck midline
    double ccaYawDeg = 0.0;      ///< axis angle against the neck's long axis, about the anterior axis
    double ccaPitchDeg = 0.0;    ///< ... and in depth
    double imtMm = 0.6;          ///< intima-media thickness
    // Internal jugular vein, offset from the CCA centre (lateral positive away from the midline)
    double ijvDiameterMm = 11.0;
    double ijvLateralMm = 8.0;
    double ijvAnteriorMm = 4.0;
    double ijvCollapseMm = 3.0;  ///< probe indentation that halves its diameter
    // Physiology
    double heartRateBpm = 70.0;
    double pulsePct = 7.0;  ///< systolic diameter increase of the CCA
    // Acoustics
    double gainDb = 0.0;
    double speckle = 1.0;  ///< 0: none, 1: fully developed
    double attenuationDbCmMhz = 0.6;
    Motion motion;
    std::vector<Confounder> confounders;
};

/// Reads one subject from JSON, validating every key; `origin` names the file in errors. Throws ConfigError.
[[nodiscard]] Subject subjectFromJson(const nlohmann::json& j, const std::string& origin);
[[nodiscard]] nlohmann::json toJson(const Subject& s);

/// Reads a subject file or a cohort file (`{"subjects": [...]}`). Throws ConfigError / ConfigParseError.
[[nodiscard]] std::vector<Subject> loadSubjects(const std::filesystem::path& path);

}  // namespace sonopilot::sim
