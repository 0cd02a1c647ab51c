#include "sonopilot/sim/tissue_contact.hpp"

#include <algorithm>

namespace sonopilot::sim {

double TissueContact::staticForceN(double indentationMm) const {
    const double d = std::max(0.0, indentationMm);
    return params_.linearNPerMm * d + params_.quadraticNPerMm2 * d * d;
}

const TissueContact::State& TissueContact::update(double indentationMm, const Eigen::Vector2d& tangentialMm,
                                                  double dtS) {
    const double rate = dtS > 0.0 ? (indentationMm - lastIndentationMm_) / dtS : 0.0;
    lastIndentationMm_ = indentationMm;
    if (indentationMm <= 0.0) {  // lifted off: no force, and the skin springs back under the probe
        state_ = State{};
        touching_ = false;
        return state_;
    }
    if (!touching_) {  // first touch: the skin sticks where it meets the probe
        anchorMm_ = tangentialMm;
        touching_ = true;
    }
    // Viscous damping adds to the force while pressing in and subtracts while letting go; tissue cannot pull.
    state_.normalForceN = std::max(0.0, staticForceN(indentationMm) + params_.dampingNsPerMm * rate);
    // Stick until the shear reaches the friction limit, then slide along with the probe (a play operator).
    Eigen::Vector2d shear = tangentialMm - anchorMm_;
    const double limitMm = params_.friction * state_.normalForceN / params_.shearStiffnessNPerMm;
    state_.sliding = shear.norm() > limitMm;
    if (state_.sliding) {
        shear *= limitMm / shear.norm();
        anchorMm_ = tangentialMm - shear;
    }
    state_.skinDragMm = shear;
    state_.shearForceN = -params_.shearStiffnessNPerMm * shear;
    return state_;
}

}  // namespace sonopilot::sim
