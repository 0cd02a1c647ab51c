#pragma once
// The virtual patient's robot plant: the robot standing beside a subject, and what its probe does to the
// neck.
//
// The operator sets the robot down so that its home pose is over the neck near the CCA (`Placement`); that
// fixes `baseFromPatient`, the patient frame in the robot base frame. From then on the drives' actual joint
// positions (whichever drives: the simulated CANopen path, or the fast bus-less axes) decide the probe:
// forward kinematics gives the probe pose in the base frame, the placement carries it into the patient frame,
// the soft-tissue model gives the contact force from the indentation and the skin's friction, and the B-mode
// source images from that pose, shifted by the drag of the tissue that sticks to the probe. `CoupledRobot`
// joins the two: it is the robot device the engine holds, the drives' own feedback plus the probe holder's
// force reading.
//
// Threads: CoupledRobot::read runs on the control thread; it publishes the probe pose into a latest-value
// slot that the ultrasound source takes on its own thread.

#include <memory>

#include <Eigen/Geometry>

#include "sonopilot/core/latest.hpp"
#include "sonopilot/devices/robot.hpp"
#include "sonopilot/motion/kinematics.hpp"
#include "sonopilot/sim/probe.hpp"
#include "sonopilot/sim/subject.hpp"
#include "sonopilot/sim/tissue_contact.hpp"

namespace sonopilot::sim {

/// Where the operator set the robot down. Its home pose (the centre of its workspace) stands over the neck
/// near the CCA, and the sequence starts from a pose lateral to the artery and above the skin, as the seed
/// paper's operator sets it (10-20 mm lateral, 5-20 mm above). Both are normal to the skin, the array along
/// the neck.
struct Placement {
    double homeLateralMm = 4.0;    ///< from the CCA, away from the midline
    double homeHeightMm = 0.0;     ///< above the skin
    double startLateralMm = 15.0;  ///< the Start pose
    double startHeightMm = 12.0;
};

struct ProbeContact {
    ProbePose probe;               ///< in the patient frame, where the drives put it
    ProbePose imaging;             ///< where it stands over the tissue, less the skin's drag: what it images
    double indentationMm = 0.0;    ///< mean over the array's face of its depth below the skin; <= 0: lifted
    double contactFraction = 0.0;  ///< of the face below the skin
    double forceN = 0.0;           ///< normal contact force, from the tissue model
    double tS = 0.0;
};

class VirtualPatient {
public:
    /// Throws UsageError when the placement puts the home probe where the tissue model cannot be evaluated.
    VirtualPatient(Subject subject, const motion::Geometry& geometry, Placement placement = {},
                   TissueContactParams tissue = {});

    [[nodiscard]] const Subject& subject() const noexcept { return subject_; }
    [[nodiscard]] const Eigen::Isometry3d& baseFromPatient() const noexcept { return baseFromPatient_; }
    [[nodiscard]] const motion::Kinematics& kinematics() const noexcept { return kinematics_; }
    /// The joint positions of the home pose, and of the Start pose the operator jogs the probe to.
    [[nodiscard]] devices::JointArray homeJoints() const;
    [[nodiscard]] devices::JointArray startJoints() const;
    [[nodiscard]] const Placement& placement() const noexcept { return placement_; }
    /// The probe pose in the robot base frame that puts the probe at `probe` in the patient frame.
    [[nodiscard]] Eigen::Isometry3d inBase(const ProbePose& probe) const;

    /// The probe where the joints put it at time tS, and its contact with the (moving) neck. Joints that
    /// cannot be solved leave the last contact.
    const ProbeContact& update(const devices::JointArray& joints, double tS);
    [[nodiscard]] const ProbeContact& contact() const noexcept { return contact_; }
    /// The largest contact force and indentation so far (same thread as update, or after it stopped).
    [[nodiscard]] double maxForceN() const noexcept { return maxForceN_; }
    [[nodiscard]] double maxIndentationMm() const noexcept { return maxIndentationMm_; }
    /// The newest probe pose, for the ultrasound source's thread.
    [[nodiscard]] LatestValue<ProbePose>& poseFeed() noexcept { return poseFeed_; }

private:
    Subject subject_;
    Placement placement_;
    motion::Kinematics kinematics_;
    Eigen::Isometry3d baseFromPatient_;
    Eigen::Isometry3d lastProbeInBase_;
    TissueContact tissue_;
    ProbeContact contact_;
    double lastS_ = -1.0;
    double maxForceN_ = 0.0;
    double maxIndentationMm_ = 0.0;
    LatestValue<ProbePose> poseFeed_;
};

/// The robot device of the virtual set-up: the drives, coupled to the patient. The engine sees the drives'
/// backend name and their feedback, with the contact force filled in as a probe-holder load cell would.
class CoupledRobot final : public devices::RobotDrives {
public:
    CoupledRobot(std::unique_ptr<devices::RobotDrives> drives, std::shared_ptr<VirtualPatient> patient);

    [[nodiscard]] std::string backend() const override { return drives_->backend(); }
    void enable(double nowS) override { drives_->enable(nowS); }
    void quickStop(const std::string& reason, double nowS) override { drives_->quickStop(reason, nowS); }
    [[nodiscard]] devices::RobotFeedback read(double nowS) override;
    [[nodiscard]] devices::WriteStatus write(const devices::JointArray& setpoints, double nowS) override {
        return drives_->write(setpoints, nowS);
    }
    [[nodiscard]] devices::RobotDrives& drives() noexcept { return *drives_; }
    [[nodiscard]] VirtualPatient& patient() noexcept { return *patient_; }

private:
    std::unique_ptr<devices::RobotDrives> drives_;
    std::shared_ptr<VirtualPatient> patient_;
};

}  // namespace sonopilot::sim
