#include "sonopilot/sim/probe.hpp"

#include <cmath>

namespace sonopilot::sim {

ProbePose ProbePose::fromMmDeg(double x, double y, double z, double rxDeg, double ryDeg, double rzDeg) {
    constexpr double kDeg = 3.14159265358979323846 / 180.0;
    // Reference: probe x (the array) along patient +y, probe z (the beam) along patient -z, probe y = z x x.
    Eigen::Matrix3d reference;
    reference.col(0) = Eigen::Vector3d::UnitY();
    reference.col(2) = -Eigen::Vector3d::UnitZ();
    reference.col(1) = reference.col(2).cross(reference.col(0));
    ProbePose p;
    p.patientFromProbe.linear() = (Eigen::AngleAxisd(rxDeg * kDeg, Eigen::Vector3d::UnitX()) *
                                   Eigen::AngleAxisd(ryDeg * kDeg, Eigen::Vector3d::UnitY()) *
                                   Eigen::AngleAxisd(rzDeg * kDeg, Eigen::Vector3d::UnitZ()))
                                      .toRotationMatrix() *
                                  reference;
    p.patientFromProbe.translation() = Eigen::Vector3d(x, y, z);
    return p;
}

}  // namespace sonopilot::sim
