#include "sonopilot/motion/geometry.hpp"

#include <cmath>
#include <limits>
#include <string>

#include "sonopilot/core/config.hpp"
#include "sonopilot/core/errors.hpp"
#include "sonopilot/core/parse.hpp"
#include "sonopilot/core/units.hpp"
#include "sonopilot/motion/kinematics.hpp"

namespace sonopilot::motion {
namespace {

Eigen::Vector3d onCircle(double radiusMm, double angleRad, double zMm) {
    return {radiusMm * std::cos(angleRad), radiusMm * std::sin(angleRad), zMm};
}

}  // namespace

Eigen::Isometry3d GeometryParams::defaultTool() {
    return poseFromMmDeg({0.0, 0.0, -60.0, 180.0, 0.0, 0.0});
}

Eigen::Isometry3d poseFromMmDeg(const std::array<double, 6>& v) {
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
    pose.linear() = (Eigen::AngleAxisd(units::degToRad(v[3]), Eigen::Vector3d::UnitX()) *
                     Eigen::AngleAxisd(units::degToRad(v[4]), Eigen::Vector3d::UnitY()) *
                     Eigen::AngleAxisd(units::degToRad(v[5]), Eigen::Vector3d::UnitZ()))
                        .toRotationMatrix();
    pose.translation() = Eigen::Vector3d(v[0], v[1], v[2]);
    return pose;
}

Geometry makeGeometry(const GeometryParams& p) {
    if (!(p.baseRadiusMm > 0.0 && p.platformRadiusMm > 0.0 && p.homeHeightMm > 0.0)) {
        throw UsageError("mechanism: radii and home height must be positive");
    }
    Geometry g;
    g.mechanism = p.mechanism;
    g.platformToProbe = p.platformToProbe;
    g.maxCondition = p.maxCondition;
    g.characteristicLengthMm = p.platformRadiusMm;
    g.homePlatform = Eigen::Isometry3d::Identity();
    g.homePlatform.translation() = Eigen::Vector3d(0.0, 0.0, -p.homeHeightMm);
    const double baseHalf = units::degToRad(p.basePairHalfDeg);
    const double platformHalf = units::degToRad(p.platformPairHalfDeg);
    for (int k = 0; k < 3; ++k) {
        const double pairCentre = units::degToRad(120.0 * k);
        const double platformCentre = units::degToRad(120.0 * k + 60.0);
        // Leg 2k runs from the base anchor at pairCentre + baseHalf to the platform anchor on the following
        // platform pair; leg 2k+1 from pairCentre - baseHalf to the preceding one. The legs cross, which
        // gives the platform its stiffness in rotation about z.
        const auto i = static_cast<std::size_t>(2 * k);
        g.baseAnchorsMm[i] = onCircle(p.baseRadiusMm, pairCentre + baseHalf, 0.0);
        g.baseAnchorsMm[i + 1] = onCircle(p.baseRadiusMm, pairCentre - baseHalf, 0.0);
        g.platformAnchorsMm[i] = onCircle(p.platformRadiusMm, platformCentre - platformHalf, 0.0);
        g.platformAnchorsMm[i + 1] =
            onCircle(p.platformRadiusMm, platformCentre - units::degToRad(120.0) + platformHalf, 0.0);
    }
    for (std::size_t i = 0; i < 6; ++i) {
        const Eigen::Vector3d radial =
            Eigen::Vector3d(g.baseAnchorsMm[i].x(), g.baseAnchorsMm[i].y(), 0.0).normalized();
        g.crankAxes[i] = radial.cross(Eigen::Vector3d::UnitZ());
    }
    if (p.mechanism == Mechanism::Rus) {
        if (!(p.rusCrankMm > 0.0 && p.rusRodMm > 0.0 && p.rusMinDeg < p.rusMaxDeg)) {
            throw UsageError("6-RUS: crank and rod must be positive and the angle range non-empty");
        }
        g.crankMm = p.rusCrankMm;
        g.rodMm = p.rusRodMm;
        g.jointMin.setConstant(units::degToRad(p.rusMinDeg));
        g.jointMax.setConstant(units::degToRad(p.rusMaxDeg));
    } else {
        // Provisional range, so that the home pose can be solved for its leg length.
        g.jointMin.setConstant(0.0);
        g.jointMax.setConstant(1e9);
    }
    if (p.mechanism == Mechanism::Rus) {
        // The branch whose home crank angle lies nearer the middle of the angle range.
        const double middle = 0.5 * (g.jointMin[0] + g.jointMax[0]);
        const auto distance = [&](int branch) {
            Geometry trial = g;
            trial.rusBranch = branch;
            const IkResult ik = Kinematics(trial).inverse(trial.homeProbe());
            return ik.status == IkStatus::Ok ? std::abs(ik.joints[0] - middle)
                                             : std::numeric_limits<double>::max();
        };
        g.rusBranch = distance(-1) < distance(1) ? -1 : 1;
    }
    const Kinematics provisional(g);
    const IkResult home = provisional.inverse(g.homeProbe());
    if (home.status != IkStatus::Ok) {
        throw UsageError("mechanism: the home pose is unreachable (leg " +
                         std::to_string(home.failedLeg + 1) + ")");
    }
    if (p.mechanism == Mechanism::Ups) {
        const double length = home.joints[0];
        g.jointMin.setConstant(p.upsMinLengthMm > 0.0 ? p.upsMinLengthMm
                                                      : length - GeometryParams::kUpsDefaultStrokeMm);
        g.jointMax.setConstant(p.upsMaxLengthMm > 0.0 ? p.upsMaxLengthMm
                                                      : length + GeometryParams::kUpsDefaultStrokeMm);
        if (!(g.jointMin[0] > 0.0 && g.jointMin[0] < g.jointMax[0])) {
            throw UsageError("6-UPS: the leg length range must be positive and non-empty");
        }
    }
    if (!Kinematics(g).withinJointRange(home.joints)) {
        throw UsageError("mechanism: the home pose needs joint values outside the actuator range");
    }
    return g;
}

Geometry geometryFromConfig(const config::Config& c) {
    GeometryParams p;
    p.mechanism = c.getString("motion.mechanism") == "rus" ? Mechanism::Rus : Mechanism::Ups;
    p.baseRadiusMm = c.getNumber("motion.base_radius_mm");
    p.platformRadiusMm = c.getNumber("motion.platform_radius_mm");
    p.basePairHalfDeg = c.getNumber("motion.base_pair_half_deg");
    p.platformPairHalfDeg = c.getNumber("motion.platform_pair_half_deg");
    p.homeHeightMm = c.getNumber("motion.home_height_mm");
    p.upsMinLengthMm = c.getOptionalNumber("motion.ups.min_length_mm").value_or(0.0);
    p.upsMaxLengthMm = c.getOptionalNumber("motion.ups.max_length_mm").value_or(0.0);
    p.rusCrankMm = c.getNumber("motion.rus.crank_mm");
    p.rusRodMm = c.getNumber("motion.rus.rod_mm");
    p.rusMinDeg = c.getNumber("motion.rus.min_deg");
    p.rusMaxDeg = c.getNumber("motion.rus.max_deg");
    const std::string tool = c.getString("motion.tool");
    const auto toolValues = parseSixNumbers(tool);
    if (!toolValues) {  // the schema checks this already; a schema without that check still fails closed
        throw ConfigError("motion.tool", tool, "x,y,z,rx,ry,rz in mm and degrees", "configuration");
    }
    p.platformToProbe = poseFromMmDeg(*toolValues);
    p.maxCondition = c.getNumber("motion.max_condition");
    try {
        return makeGeometry(p);
    } catch (const UsageError& e) {
        throw ConfigError("motion", c.effective().at("motion").dump(), e.what(), "configuration");
    }
}

}  // namespace sonopilot::motion
