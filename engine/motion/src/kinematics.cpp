#include "sonopilot/motion/kinematics.hpp"

#include <cmath>
#include <limits>

#include <Eigen/Eigenvalues>
#include <Eigen/LU>

#include "sonopilot/core/units.hpp"

namespace sonopilot::motion {
namespace {

constexpr double kPi = units::kPi;

double wrapAngle(double a) {
    while (a > kPi) {
        a -= 2.0 * kPi;
    }
    while (a <= -kPi) {
        a += 2.0 * kPi;
    }
    return a;
}

}  // namespace

bool isFinite(const Eigen::Isometry3d& pose) {
    return pose.matrix().allFinite();
}

Eigen::Isometry3d applyTwist(const Eigen::Isometry3d& pose, const Twist& twist) {
    Eigen::Isometry3d out = pose;
    out.translation() += twist.head<3>();
    const Eigen::Vector3d w = twist.tail<3>();
    const double angle = w.norm();
    if (angle > 0.0) {
        out.linear() = Eigen::AngleAxisd(angle, w / angle).toRotationMatrix() * pose.linear();
    }
    return out;
}

Twist twistBetween(const Eigen::Isometry3d& from, const Eigen::Isometry3d& to) {
    Twist t;
    t.head<3>() = to.translation() - from.translation();
    const Eigen::AngleAxisd delta(to.linear() * from.linear().transpose());
    t.tail<3>() = delta.axis() * delta.angle();
    return t;
}

Kinematics::Kinematics(Geometry geometry) : geometry_(std::move(geometry)) {
    const Eigen::Isometry3d probeFromPlatform = geometry_.platformToProbe.inverse();
    for (std::size_t i = 0; i < 6; ++i) {
        probeAnchorsMm_[i] = probeFromPlatform * geometry_.platformAnchorsMm[i];
        const Eigen::Vector3d a = geometry_.baseAnchorsMm[i];
        crankRadial_[i] = Eigen::Vector3d(a.x(), a.y(), 0.0).normalized();
        crankNormal_[i] = Eigen::Vector3d::UnitZ();
    }
}

bool Kinematics::withinJointRange(const Joints& joints) const {
    return joints.allFinite() && (joints.array() >= geometry_.jointMin.array()).all() &&
           (joints.array() <= geometry_.jointMax.array()).all();
}

IkResult Kinematics::inverse(const Eigen::Isometry3d& probe) const {
    IkResult r;
    if (!isFinite(probe)) {
        r.status = IkStatus::NonFinite;
        return r;
    }
    for (std::size_t i = 0; i < 6; ++i) {
        const Eigen::Vector3d anchor = probe * probeAnchorsMm_[i];
        const Eigen::Vector3d d = anchor - geometry_.baseAnchorsMm[i];
        if (geometry_.mechanism == Mechanism::Ups) {
            r.joints[static_cast<Eigen::Index>(i)] = d.norm();
            continue;
        }
        // Crank tip c = a + h (cos t e_r + sin t e_z) at rod length l from the anchor:
        // A cos t + B sin t = C with A = 2h d.e_r, B = 2h d.e_z, C = |d|^2 + h^2 - l^2.
        const double h = geometry_.crankMm;
        const double l = geometry_.rodMm;
        const double a = 2.0 * h * d.dot(crankRadial_[i]);
        const double b = 2.0 * h * d.dot(crankNormal_[i]);
        const double c = d.squaredNorm() + h * h - l * l;
        const double rho = std::hypot(a, b);
        if (!(rho > 0.0) || std::abs(c) > rho) {
            r.status = IkStatus::Unreachable;
            r.failedLeg = static_cast<int>(i);
            return r;
        }
        const double phi = std::atan2(b, a);
        const double spread = std::acos(c / rho);
        // The mechanism is assembled in one branch (Geometry::rusBranch) and stays in it.
        r.joints[static_cast<Eigen::Index>(i)] = wrapAngle(phi + geometry_.rusBranch * spread);
    }
    r.status = IkStatus::Ok;
    return r;
}

std::optional<Jacobian> Kinematics::jacobian(const Eigen::Isometry3d& probe) const {
    const IkResult ik = inverse(probe);
    if (ik.status != IkStatus::Ok) {
        return std::nullopt;
    }
    return jacobian(probe, ik.joints);
}

std::optional<Jacobian> Kinematics::jacobian(const Eigen::Isometry3d& probe, const Joints& joints) const {
    Jacobian j;
    for (std::size_t i = 0; i < 6; ++i) {
        const auto row = static_cast<Eigen::Index>(i);
        const Eigen::Vector3d arm = probe.linear() * probeAnchorsMm_[i];  // tip to anchor, base frame
        const Eigen::Vector3d anchor = probe.translation() + arm;
        if (geometry_.mechanism == Mechanism::Ups) {
            const Eigen::Vector3d u = (anchor - geometry_.baseAnchorsMm[i]) / joints[row];
            j.block<1, 3>(row, 0) = u.transpose();
            j.block<1, 3>(row, 3) = arm.cross(u).transpose();
            continue;
        }
        const double t = joints[row];
        const double h = geometry_.crankMm;
        const Eigen::Vector3d crankTip =
            geometry_.baseAnchorsMm[i] + h * (std::cos(t) * crankRadial_[i] + std::sin(t) * crankNormal_[i]);
        const Eigen::Vector3d tangent = h * (-std::sin(t) * crankRadial_[i] + std::cos(t) * crankNormal_[i]);
        const Eigen::Vector3d rod = anchor - crankTip;
        const double transmission = rod.dot(tangent);
        // The rod in line with the crank's motion: a rotation of the crank no longer moves the rod's end.
        if (std::abs(transmission) < 1e-9 * geometry_.rodMm * h) {
            return std::nullopt;
        }
        j.block<1, 3>(row, 0) = rod.transpose() / transmission;
        j.block<1, 3>(row, 3) = arm.cross(rod).transpose() / transmission;
    }
    return j;
}

double Kinematics::condition(const Eigen::Isometry3d& probe) const {
    const IkResult ik = inverse(probe);
    return ik.status == IkStatus::Ok ? condition(probe, ik.joints) : std::numeric_limits<double>::infinity();
}

double Kinematics::condition(const Eigen::Isometry3d& probe, const Joints& joints) const {
    const auto j = jacobian(probe, joints);
    if (!j) {
        return std::numeric_limits<double>::infinity();
    }
    Jacobian scaled = *j;
    scaled.rightCols<3>() /= geometry_.characteristicLengthMm;
    // The singular values' ratio, from the eigenvalues of J^T J (their squares; ascending): a symmetric 6 x 6
    // solve, several times cheaper than the SVD on every command, and exact enough far beyond
    // motion.max_condition (a relative 1e-16 of the largest squared value bounds conditions near 1e8).
    const Eigen::SelfAdjointEigenSolver<Jacobian> eigen(scaled.transpose() * scaled, Eigen::EigenvaluesOnly);
    const auto& squared = eigen.eigenvalues();
    if (!(squared[0] > 0.0)) {
        return std::numeric_limits<double>::infinity();
    }
    return std::sqrt(squared[5] / squared[0]);
}

FkResult Kinematics::newton(const Joints& joints, const Eigen::Isometry3d& start, double toleranceJoint,
                            int maxIterations) const {
    FkResult r;
    Eigen::Isometry3d x = start;
    IkResult ik = inverse(x);
    if (ik.status != IkStatus::Ok) {
        r.status = FkStatus::Singular;
        r.probe = x;
        return r;
    }
    for (int it = 0; it <= maxIterations; ++it) {
        r.iterations = it;
        const Joints error = joints - ik.joints;
        r.residual = error.cwiseAbs().maxCoeff();
        r.probe = x;
        if (r.residual < toleranceJoint) {
            r.status = FkStatus::Ok;
            return r;
        }
        const auto j = jacobian(x, ik.joints);
        if (!j) {
            r.status = FkStatus::Singular;
            return r;
        }
        const Eigen::FullPivLU<Jacobian> lu(*j);
        const Twist step = lu.solve(error);
        if (!lu.isInvertible() || !step.allFinite()) {
            r.status = FkStatus::Singular;
            return r;
        }
        // Damped: halve the step until the pose stays assembled and the error shrinks.
        double scale = 1.0;
        bool improved = false;
        for (int halving = 0; halving < 20 && !improved; ++halving, scale *= 0.5) {
            const Eigen::Isometry3d trial = applyTwist(x, scale * step);
            const IkResult trialIk = inverse(trial);
            if (trialIk.status == IkStatus::Ok && (joints - trialIk.joints).norm() < error.norm()) {
                x = trial;
                ik = trialIk;
                improved = true;
            }
        }
        if (!improved) {
            r.status = FkStatus::NotConverged;
            return r;
        }
    }
    r.status = FkStatus::NotConverged;
    return r;
}

FkResult Kinematics::forward(const Joints& joints, const std::optional<Eigen::Isometry3d>& guess,
                             double toleranceJoint, int maxIterations) const {
    if (!joints.allFinite() || (guess && !isFinite(*guess))) {
        return {.status = FkStatus::NonFinite};
    }
    const Eigen::Isometry3d start = guess.value_or(home());
    const IkResult startIk = inverse(start);
    if (startIk.status != IkStatus::Ok) {
        return {.status = FkStatus::Singular, .probe = start};
    }
    // A parallel mechanism has several forward solutions (assembly modes). Newton from far away can land on
    // another one, so the joints are walked from the guess's to the target in steps of at most 5% of the
    // actuator range, solving at each: the solution is followed continuously along the guess's assembly mode.
    const Joints range = geometry_.jointMax - geometry_.jointMin;
    const double steps = ((joints - startIk.joints).cwiseAbs().array() / (0.05 * range.array())).maxCoeff();
    const int n = std::max(1, static_cast<int>(std::ceil(steps)));
    FkResult r{.status = FkStatus::Ok, .probe = start};
    int iterations = 0;
    for (int k = 1; k <= n && r.status == FkStatus::Ok; ++k) {
        const Joints qk = startIk.joints + (joints - startIk.joints) * (static_cast<double>(k) / n);
        r = newton(qk, r.probe, k == n ? toleranceJoint : 1e-6, maxIterations);
        iterations += r.iterations;
    }
    r.iterations = iterations;
    return r;
}

}  // namespace sonopilot::motion
