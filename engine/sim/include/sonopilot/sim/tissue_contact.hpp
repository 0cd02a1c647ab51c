#pragma once
// The probe-on-neck contact: normal force from indentation, and the skin's friction.
//
// Normal force: a stiffening soft-tissue curve, F = k1 d + k2 d^2 (d: indentation, mm), plus viscous damping
// c dd/dt, so pressing in takes more force than letting go: the force-indentation loop is a hysteresis loop.
// Friction: the skin under the probe sticks to it and shears until the shear force reaches mu F, then slides
// (a play operator). While it sticks, the tissue under the probe is dragged along with it, so after a scan
// and return the probe stands at a different place over the tissue than where it started: the positional
// hysteresis the seed paper reports ("returning to the exact recorded position is not effective").

#include <Eigen/Core>

namespace sonopilot::sim {

struct TissueContactParams {
    double linearNPerMm =
        0.35;  ///< k1: about 4 N at 5 mm and 7.5 N at 7 mm with k2, typical of neck scanning
    double quadraticNPerMm2 = 0.10;     ///< k2: soft tissue stiffens as it is compressed
    double dampingNsPerMm = 0.08;       ///< c
    double friction = 0.25;             ///< mu, probe on gel-covered skin
    double shearStiffnessNPerMm = 0.6;  ///< skin's tangential stiffness before it slides
};

class TissueContact {
public:
    explicit TissueContact(TissueContactParams params = {}) : params_(params) {}

    struct State {
        double normalForceN = 0.0;
        Eigen::Vector2d shearForceN = Eigen::Vector2d::Zero();  ///< on the probe, in the skin's tangent plane
        Eigen::Vector2d skinDragMm =
            Eigen::Vector2d::Zero();  ///< how far the skin under the probe is dragged
        bool sliding = false;
    };

    /// Advances by dt (s > 0): the probe's indentation (mm, negative when lifted off) and its position along
    /// the skin's tangent plane (mm, any fixed origin).
    const State& update(double indentationMm, const Eigen::Vector2d& tangentialMm, double dtS);
    [[nodiscard]] const State& state() const noexcept { return state_; }
    /// The elastic part of the curve alone (no damping): the static force at an indentation.
    [[nodiscard]] double staticForceN(double indentationMm) const;

private:
    TissueContactParams params_;
    State state_;
    double lastIndentationMm_ = 0.0;
    Eigen::Vector2d anchorMm_ =
        Eigen::Vector2d::Zero();  // where the skin rests relative to the probe's frame
    bool touching_ = false;
};

}  // namespace sonopilot::sim
