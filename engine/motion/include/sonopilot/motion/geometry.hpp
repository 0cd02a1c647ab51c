#pragma once
// The geometry of the probe holder's parallel mechanism, in the robot base frame (mm, rad).
//
// Six legs join base anchors (fixed, in `robot_base`) to platform anchors (in `platform`). Two kinds:
// - 6-UPS (Stewart-Gough): each leg is a linear actuator; its joint value is the leg length (mm).
// - 6-RUS: each leg is a rotary crank at the base anchor, turning about the base circle's tangent, and a rod
// of
//   fixed length to the platform anchor; its joint value is the crank angle (rad, 0 = crank pointing radially
//   outwards, positive towards +z of the base).
// The platform hangs below the base (base z points up, away from the patient), and the probe below the
// platform.

#include <array>

#include <Eigen/Geometry>

namespace sonopilot::config {
class Config;
}

namespace sonopilot::motion {

enum class Mechanism { Ups, Rus };

using Joints = Eigen::Matrix<double, 6, 1>;  ///< leg lengths (mm, UPS) or crank angles (rad, RUS)

struct Geometry {
    Mechanism mechanism = Mechanism::Ups;
    std::array<Eigen::Vector3d, 6> baseAnchorsMm;      ///< in `robot_base`
    std::array<Eigen::Vector3d, 6> platformAnchorsMm;  ///< in `platform`
    std::array<Eigen::Vector3d, 6> crankAxes;  ///< RUS: unit rotation axis of each crank, in `robot_base`
    double crankMm = 0.0;                      ///< RUS crank length
    double rodMm = 0.0;                        ///< RUS rod length
    int rusBranch = 1;  ///< RUS assembly branch, +1 or -1: which of the two crank angles that reach a rod end
    Joints jointMin = Joints::Zero();  ///< actuator range: mm (UPS) or rad (RUS)
    Joints jointMax = Joints::Zero();
    Eigen::Isometry3d homePlatform = Eigen::Isometry3d::Identity();     ///< T_base_platform at the home pose
    Eigen::Isometry3d platformToProbe = Eigen::Isometry3d::Identity();  ///< T_platform_probe (the tool)
    double characteristicLengthMm = 1.0;  ///< scales rotation against translation in the condition number
    double maxCondition = 0.0;            ///< the singularity limit on the Jacobian's condition number

    [[nodiscard]] Eigen::Isometry3d homeProbe() const { return homePlatform * platformToProbe; }
};

/// Sizes of a symmetric mechanism, from which the anchors are laid out.
struct GeometryParams {
    Mechanism mechanism = Mechanism::Ups;
    double baseRadiusMm = 90.0;
    double platformRadiusMm = 45.0;
    double basePairHalfDeg = 20.0;      ///< base anchors at 120k ± this
    double platformPairHalfDeg = 15.0;  ///< platform anchors at 60 + 120k ± this
    double homeHeightMm = 150.0;        ///< platform centre below the base centre at home
    double upsMinLengthMm = 0.0;        ///< 0: home length - kUpsDefaultStrokeMm
    double upsMaxLengthMm = 0.0;        ///< 0: home length + kUpsDefaultStrokeMm
    double rusCrankMm = 60.0;
    double rusRodMm = 160.0;
    double rusMinDeg = -110.0;
    double rusMaxDeg = 40.0;
    Eigen::Isometry3d platformToProbe = defaultTool();
    double maxCondition = 60.0;

    static constexpr double kUpsDefaultStrokeMm = 55.0;
    /// The probe 60 mm below the platform, its beam (probe z) along base -z, its array (probe x) along base
    /// x.
    [[nodiscard]] static Eigen::Isometry3d defaultTool();
};

/// Lays out the anchors of a symmetric mechanism. Throws UsageError if the sizes cannot form one.
[[nodiscard]] Geometry makeGeometry(const GeometryParams& params);

/// The geometry from the `motion.*` keys of a configuration. Throws ConfigError for sizes that cannot form a
/// mechanism, naming the key.
[[nodiscard]] Geometry geometryFromConfig(const config::Config& config);

/// A pose from x, y, z in mm and rx, ry, rz in degrees, R = Rx(rx) Ry(ry) Rz(rz) (the order `simulate
/// --probe` uses).
[[nodiscard]] Eigen::Isometry3d poseFromMmDeg(const std::array<double, 6>& values);

}  // namespace sonopilot::motion
