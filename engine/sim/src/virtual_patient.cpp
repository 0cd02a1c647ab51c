#include "sonopilot/sim/virtual_patient.hpp"

#include <algorithm>
#include <cmath>

#include "sonopilot/core/errors.hpp"
#include "sonopilot/sim/anatomy.hpp"

namespace sonopilot::sim {
namespace {

motion::Joints toJoints(const devices::JointArray& a) {
    return Eigen::Map<const motion::Joints>(a.data());
}

constexpr int kFaceSamples = 9;  // points along the array at which the face's depth below the skin is taken
// How much of the skin's drag the imaged tissue (the artery, some 10-30 mm deep) follows. The seed paper
// reports the effect, not its size; half the skin's drag is our choice, so that a scan and return ends about
// 1 mm from where it began over the artery at the press of a scan (some 5 N).
constexpr double kDragAtDepth = 0.5;

}  // namespace

VirtualPatient::VirtualPatient(Subject subject, const motion::Geometry& geometry, Placement placement,
                               TissueContactParams tissue)
    : subject_(std::move(subject)), placement_(placement), kinematics_(geometry), tissue_(tissue) {
    const ProbePose home = probeOverCca(subject_, placement.homeLateralMm, placement.homeHeightMm);
    baseFromPatient_ = kinematics_.home() * home.patientFromProbe.inverse();
    lastProbeInBase_ = kinematics_.home();
    const ProbePose start = probeOverCca(subject_, placement.startLateralMm, placement.startHeightMm);
    if (!motion::isFinite(baseFromPatient_)) {
        throw UsageError("the virtual patient's placement does not give a finite robot pose");
    }
    contact_.probe = start;
    contact_.imaging = start;
}

devices::JointArray VirtualPatient::homeJoints() const {
    const auto ik = kinematics_.inverse(kinematics_.home());
    devices::JointArray a{};
    Eigen::Map<motion::Joints>(a.data()) = ik.joints;
    return a;
}

devices::JointArray VirtualPatient::startJoints() const {
    const auto ik = kinematics_.inverse(
        inBase(probeOverCca(subject_, placement_.startLateralMm, placement_.startHeightMm)));
    if (ik.status != motion::IkStatus::Ok) {
        throw UsageError("the virtual patient's Start pose is out of the robot's reach");
    }
    devices::JointArray a{};
    Eigen::Map<motion::Joints>(a.data()) = ik.joints;
    return a;
}

Eigen::Isometry3d VirtualPatient::inBase(const ProbePose& probe) const {
    return baseFromPatient_ * probe.patientFromProbe;
}

const ProbeContact& VirtualPatient::update(const devices::JointArray& joints, double tS) {
    const auto fk = kinematics_.forward(toJoints(joints), lastProbeInBase_);
    if (fk.status != motion::FkStatus::Ok) {
        return contact_;
    }
    lastProbeInBase_ = fk.probe;
    contact_.probe.patientFromProbe = baseFromPatient_.inverse() * fk.probe;
    contact_.tS = tS;

    // The face's depth below the moving skin, sampled along the array. The skin is the neck's cylinder moved
    // by breathing and motion events; the vessels are not needed, so their quadrics are not built every
    // cycle.
    Anatomy skin;
    skin.neckRadiusMm = subject_.neckRadiusMm;
    skin.neckAxisPoint = neckMotionAt(subject_, tS) * Eigen::Vector3d(0.0, 0.0, -subject_.neckRadiusMm);
    const Eigen::Isometry3d& p = contact_.probe.patientFromProbe;
    const double aperture = ProbeSpec{}.apertureMm;
    double depthSum = 0.0;
    int touching = 0;
    for (int k = 0; k < kFaceSamples; ++k) {
        const double x = aperture * (static_cast<double>(k) / (kFaceSamples - 1) - 0.5);
        const double depth = skinDepthMm(skin, p * Eigen::Vector3d(x, 0.0, 0.0));
        depthSum += std::max(0.0, depth);
        touching += depth > -ProbeSpec{}.gelMm ? 1 : 0;
    }
    contact_.contactFraction = static_cast<double>(touching) / kFaceSamples;
    const double indentation = depthSum / kFaceSamples;
    contact_.indentationMm = touching > 0 ? indentation : skinDepthMm(skin, p.translation());

    // The skin's tangent plane at the face: along the neck, and around it.
    const Eigen::Vector3d c = p.translation() - skin.neckAxisPoint;
    const Eigen::Vector2d tangential(c.y(), skin.neckRadiusMm * std::atan2(c.x(), c.z()));
    const double dt = lastS_ >= 0.0 ? std::max(1e-6, tS - lastS_) : 1e-3;
    lastS_ = tS;
    const TissueContact::State& tissue = tissue_.update(contact_.indentationMm, tangential, dt);
    contact_.forceN = tissue.normalForceN;
    maxForceN_ = std::max(maxForceN_, contact_.forceN);
    maxIndentationMm_ = std::max(maxIndentationMm_, contact_.indentationMm);

    // While the skin sticks to the probe it drags the tissue under it along: the image sees the probe
    // displaced over the tissue by less than the probe moved (the seed paper's positional hysteresis).
    const double theta = std::atan2(c.x(), c.z());
    const Eigen::Vector3d around(std::cos(theta), 0.0, -std::sin(theta));
    contact_.imaging = contact_.probe;
    contact_.imaging.patientFromProbe.pretranslate(
        -kDragAtDepth * (tissue.skinDragMm.x() * Eigen::Vector3d::UnitY() + tissue.skinDragMm.y() * around));
    poseFeed_.publish(contact_.imaging);
    return contact_;
}

CoupledRobot::CoupledRobot(std::unique_ptr<devices::RobotDrives> drives,
                           std::shared_ptr<VirtualPatient> patient)
    : drives_(std::move(drives)), patient_(std::move(patient)) {
    if (!drives_ || !patient_) {
        throw UsageError("a coupled robot needs its drives and its patient");
    }
}

devices::RobotFeedback CoupledRobot::read(double nowS) {
    devices::RobotFeedback fb = drives_->read(nowS);
    if (fb.jointsValid) {
        fb.contactForceN = patient_->update(fb.joints, nowS).forceN;
    }
    return fb;
}

}  // namespace sonopilot::sim
