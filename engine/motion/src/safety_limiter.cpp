#include "sonopilot/motion/safety_limiter.hpp"

#include <algorithm>
#include <array>
#include <cmath>

namespace sonopilot::motion {
namespace {

constexpr double kRateTolerance =
    1e-9;  // relative, for the verification of rates computed from the same state

struct RateFlags {
    bool speed = false;
    bool accel = false;
    bool jerk = false;
};

// Gains of the rate limiter's linear range near the target (1/s): the last few mm are approached
// exponentially with a 0.1 s time constant, and the velocity loop inside is four times faster, which keeps
// the cascade free of overshoot.
constexpr double kPositionGain = 10.0;
constexpr double kVelocityGain = 40.0;

Eigen::Vector3d clampNorm(const Eigen::Vector3d& v, double limit) {
    const double n = v.norm();
    return n > limit ? Eigen::Vector3d(v * (limit / n)) : v;
}

// One group of the rate limiter (translation, or the rotation vector), a vector cascade in discrete time:
// - the velocity reference points at the target, no faster than it could brake at half the acceleration limit
//   with the jerk-limited ramps into it, and linearly (kPositionGain |d|) near it;
// - the acceleration reference points at that velocity, no larger than can be ramped back to zero at the jerk
//   limit in steps of J dt without overshooting (a^2 / (2 J) + a dt / 2 <= |e|, exact for the discrete ramp),
//   and linearly (kVelocityGain |e|) near it;
// - the acceleration moves at most J dt per cycle, and stays within A (projection onto the ball, which never
//   lengthens the step).
// Moving as a vector keeps a static target's path straight, so the path between two points inside the
// (convex) workspace, cone and indentation limits stays inside them. The state is the setpoint's position,
// velocity and acceleration as finite differences, so what is limited here is exactly what a drive sees.
void stepGroup(const Eigen::Vector3d& target, Eigen::Vector3d& x, Eigen::Vector3d& v, Eigen::Vector3d& a,
               const RateLimits& lim, double dt, RateFlags& f) {
    const Eigen::Vector3d d = target - x;
    const double dn = d.norm();
    const Eigen::Vector3d dir = dn > 0.0 ? Eigen::Vector3d(d / dn) : Eigen::Vector3d::Zero();
    const double brake = 0.5 * lim.accel;
    const double rampMm = v.norm() * std::max(0.0, a.dot(dir)) / lim.jerk;
    const double room = std::max(0.0, dn - rampMm);
    const double k = brake / (2.0 * lim.jerk);
    const double vBrake = brake * (std::sqrt(k * k + 2.0 * room / brake) - k);
    f.speed = f.speed || dn / dt > lim.speed;
    const Eigen::Vector3d vRef = dir * std::min({lim.speed, vBrake, kPositionGain * dn});
    const Eigen::Vector3d e = vRef - v;
    const double en = e.norm();
    const double ramp = lim.jerk * (std::sqrt(0.25 * dt * dt + 2.0 * en / lim.jerk) - 0.5 * dt);
    f.accel = f.accel || en / dt > lim.accel;
    const Eigen::Vector3d aRef =
        en > 0.0 ? Eigen::Vector3d(e * (std::min({lim.accel, ramp, kVelocityGain * en}) / en))
                 : Eigen::Vector3d::Zero();
    const Eigen::Vector3d da = aRef - a;
    if (da.norm() > lim.jerk * dt * (1.0 + 1e-9)) {
        f.jerk = true;
    }
    const Eigen::Vector3d aNew = clampNorm(a + clampNorm(da, lim.jerk * dt), lim.accel);
    v = clampNorm(v + aNew * dt, lim.speed);
    x += v * dt;
    a = aNew;
}

bool rateWithin(double value, double limit) {
    return std::abs(value) <= limit * (1.0 + kRateTolerance) + 1e-12;
}

bool isRotation(const Eigen::Matrix3d& r) {
    return (r.transpose() * r - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() < 1e-6 &&
           r.determinant() > 0.0;
}

}  // namespace

std::string reasonsText(std::uint32_t reasons) {
    static constexpr std::array<std::pair<Reason, const char*>, 18> kNames{{
        {Reason::NotInitialised, "not initialised"},
        {Reason::NonFinite, "non-finite value"},
        {Reason::InvalidPose, "invalid rotation"},
        {Reason::BadClock, "clock did not advance"},
        {Reason::StaleClock, "stale clock"},
        {Reason::Workspace, "workspace"},
        {Reason::Orientation, "orientation cone"},
        {Reason::Indentation, "indentation"},
        {Reason::Speed, "speed"},
        {Reason::Acceleration, "acceleration"},
        {Reason::Jerk, "jerk"},
        {Reason::Unreachable, "unreachable"},
        {Reason::JointRange, "actuator range"},
        {Reason::JointRate, "actuator rate"},
        {Reason::Singular, "near singularity"},
        {Reason::ActuatorOutOfRange, "actuator out of range"},
        {Reason::Force, "contact force"},
        {Reason::Hold, "hold"},
    }};
    std::string text;
    for (const auto& [reason, name] : kNames) {
        if ((reasons & bit(reason)) != 0) {
            text += text.empty() ? "" : ", ";
            text += name;
        }
    }
    return text.empty() ? "none" : text;
}

SafetyLimiter::SafetyLimiter(Kinematics kinematics, SafetyLimits limits)
    : kinematics_(std::move(kinematics)), limits_(limits), home_(kinematics_.home()) {}

Twist SafetyLimiter::coordinates(const Eigen::Isometry3d& pose) const {
    return twistBetween(home_, pose);
}

Eigen::Isometry3d SafetyLimiter::poseAt(const Twist& coordinates) const {
    return applyTwist(home_, coordinates);
}

Eigen::Isometry3d SafetyLimiter::clampedTarget(const Eigen::Isometry3d& target) const {
    Twist x = coordinates(target);
    (void)clampTarget(x);
    return poseAt(x);
}

void SafetyLimiter::toRest() {
    v_.setZero();
    a_.setZero();
    qd_.setZero();
    qdd_.setZero();
}

bool SafetyLimiter::reset(const Eigen::Isometry3d& pose, double tS) {
    initialised_ = false;
    if (!isFinite(pose) || !std::isfinite(tS) || !isRotation(pose.linear())) {
        return false;
    }
    const Twist x = coordinates(pose);
    const IkResult ik = kinematics_.inverse(pose);
    if (ik.status != IkStatus::Ok) {
        return false;
    }
    toRest();  // verified as a pose at rest, against a rest state
    LimiterInput in;
    in.tS = tS;
    if (verify(x, pose, ik.joints, Twist::Zero(), Twist::Zero(), Joints::Zero(), Joints::Zero(), in, 1.0) !=
        0) {
        return false;
    }
    x_ = x;
    setpoint_ = poseAt(x);
    q_ = ik.joints;
    lastT_ = tS;
    initialised_ = true;
    return true;
}

LimiterOutput SafetyLimiter::reject(std::uint32_t failed, std::uint32_t limitedBy) {
    toRest();
    return {.verdict = Verdict::Rejected,
            .reasons = failed | limitedBy,
            .rejectedFor = failed,
            .setpoint = setpoint_,
            .joints = q_};
}

LimiterOutput SafetyLimiter::hold(double tS) {
    if (!initialised_) {
        return {.verdict = Verdict::Rejected,
                .reasons = bit(Reason::NotInitialised),
                .rejectedFor = bit(Reason::NotInitialised)};
    }
    if (std::isfinite(tS) && tS > lastT_) {
        lastT_ = tS;
    }
    toRest();
    return {.verdict = Verdict::Limited, .reasons = bit(Reason::Hold), .setpoint = setpoint_, .joints = q_};
}

std::uint32_t SafetyLimiter::clampTarget(Twist& x) const {
    std::uint32_t reasons = 0;
    const double box = limits_.workspaceHalfMm - limits_.marginMm;
    const double cone = limits_.coneRad - limits_.marginRad;
    const auto clampBox = [&] {
        for (int i = 0; i < 3; ++i) {
            if (std::abs(x[i]) > box) {
                x[i] = std::clamp(x[i], -box, box);
                reasons |= bit(Reason::Workspace);
            }
        }
    };
    clampBox();
    if (contact_) {
        // The box and the half-space above the deepest allowed plane are both convex and both hold the
        // current setpoint, so alternating projections converge into their intersection.
        const double deepest = limits_.maxIndentationMm - limits_.marginMm;
        for (int pass = 0; pass < 100; ++pass) {
            const Eigen::Vector3d tip = home_.translation() + x.head<3>();
            const double excess = contact_->depthMm(tip) - deepest;
            if (excess <= 1e-9) {
                break;
            }
            x.head<3>() += contact_->outwardNormal * (excess + 1e-9);
            reasons |= bit(Reason::Indentation);
            clampBox();
        }
    }
    const double angle = x.tail<3>().norm();
    if (angle > cone) {
        x.tail<3>() *= cone / angle;
        reasons |= bit(Reason::Orientation);
    }
    return reasons;
}

std::uint32_t SafetyLimiter::verify(const Twist& x, const Eigen::Isometry3d& pose, const Joints& q,
                                    const Twist& v, const Twist& a, const Joints& qd, const Joints& qdd,
                                    const LimiterInput& in, double dtS) const {
    std::uint32_t bad = 0;
    if (!x.allFinite() || !q.allFinite() || !isFinite(pose)) {
        return bit(Reason::NonFinite);
    }
    if ((x.head<3>().array().abs() > limits_.workspaceHalfMm).any()) {
        bad |= bit(Reason::Workspace);
    }
    if (x.tail<3>().norm() > limits_.coneRad) {
        bad |= bit(Reason::Orientation);
    }
    if (contact_ && contact_->depthMm(pose.translation()) > limits_.maxIndentationMm) {
        bad |= bit(Reason::Indentation);
    }
    if (!kinematics_.withinJointRange(q)) {
        bad |= bit(Reason::JointRange);
    }
    if (!(kinematics_.condition(pose, q) <= kinematics_.geometry().maxCondition)) {
        bad |= bit(Reason::Singular);
    }
    for (const int group : {0, 3}) {
        const RateLimits& lim = group == 0 ? limits_.translation : limits_.rotation;
        const double j = (a.segment<3>(group) - a_.segment<3>(group)).norm() / dtS;
        bad |= (rateWithin(v.segment<3>(group).norm(), lim.speed) ? 0U : bit(Reason::Speed)) |
               (rateWithin(a.segment<3>(group).norm(), lim.accel) ? 0U : bit(Reason::Acceleration)) |
               (rateWithin(j, lim.jerk) ? 0U : bit(Reason::Jerk));
    }
    for (int i = 0; i < 6; ++i) {
        const double qddd = (qdd[i] - qdd_[i]) / dtS;
        if (!rateWithin(qd[i], limits_.joint.speed) || !rateWithin(qdd[i], limits_.joint.accel) ||
            !rateWithin(qddd, limits_.joint.jerk)) {
            bad |= bit(Reason::JointRate);
        }
    }
    if (in.measured) {
        const Geometry& g = kinematics_.geometry();
        for (int i = 0; i < 6; ++i) {
            const double m = (*in.measured)[i];
            const bool above = m > g.jointMax[i];
            const bool below = m < g.jointMin[i];
            // Beyond the range, only motion back into it: the commanded actuator must step inwards, and lie
            // on the inner side of the measurement.
            if ((above && !(q[i] < m && q[i] < q_[i])) || (below && !(q[i] > m && q[i] > q_[i]))) {
                bad |= bit(Reason::ActuatorOutOfRange);
            }
        }
    }
    if (in.forceN && *in.forceN > limits_.maxForceN) {
        // Over the force limit, only motion that relieves it: out of the skin along the contact normal, or
        // back along the beam where no contact plane is known.
        const Eigen::Vector3d step = pose.translation() - setpoint_.translation();
        const Eigen::Vector3d out =
            contact_ ? contact_->outwardNormal : Eigen::Vector3d(-setpoint_.linear().col(2));
        if (!(step.dot(out) > 0.0)) {
            bad |= bit(Reason::Force);
        }
    }
    return bad;
}

LimiterOutput SafetyLimiter::limit(const LimiterInput& in) {
    if (!initialised_) {
        return {.verdict = Verdict::Rejected,
                .reasons = bit(Reason::NotInitialised),
                .rejectedFor = bit(Reason::NotInitialised)};
    }
    if (!std::isfinite(in.tS) || !(in.tS >= lastT_ + limits_.minCycleGapS)) {
        return reject(bit(Reason::BadClock));
    }
    const double dt = in.tS - lastT_;
    lastT_ = in.tS;
    if (dt > limits_.maxCycleGapS) {
        return reject(bit(Reason::StaleClock));
    }
    if (!isFinite(in.target) || (in.measured && !in.measured->allFinite()) ||
        (in.forceN && !std::isfinite(*in.forceN))) {
        return reject(bit(Reason::NonFinite));
    }
    if (!isRotation(in.target.linear())) {
        return reject(bit(Reason::InvalidPose));
    }
    Twist target = coordinates(in.target);
    std::uint32_t reasons = clampTarget(target);

    Twist x = x_;
    Twist v = v_;
    Twist a = a_;
    for (const int group : {0, 3}) {
        RateFlags f;
        Eigen::Vector3d xg = x.segment<3>(group);
        Eigen::Vector3d vg = v.segment<3>(group);
        Eigen::Vector3d ag = a.segment<3>(group);
        stepGroup(target.segment<3>(group), xg, vg, ag, group == 0 ? limits_.translation : limits_.rotation,
                  dt, f);
        x.segment<3>(group) = xg;
        v.segment<3>(group) = vg;
        a.segment<3>(group) = ag;
        reasons |= (f.speed ? bit(Reason::Speed) : 0U) | (f.accel ? bit(Reason::Acceleration) : 0U) |
                   (f.jerk ? bit(Reason::Jerk) : 0U);
    }
    const Eigen::Isometry3d pose = poseAt(x);
    const IkResult ik = kinematics_.inverse(pose);
    if (ik.status != IkStatus::Ok) {
        return reject(bit(Reason::Unreachable), reasons);
    }
    const Joints qd = (ik.joints - q_) / dt;
    const Joints qdd = (qd - qd_) / dt;
    const std::uint32_t bad = verify(x, pose, ik.joints, v, a, qd, qdd, in, dt);
    if (bad != 0) {
        return reject(bad, reasons);
    }
    x_ = x;
    v_ = v;
    a_ = a;
    q_ = ik.joints;
    qd_ = qd;
    qdd_ = qdd;
    setpoint_ = pose;
    const bool atTarget = (x - target).head<3>().cwiseAbs().maxCoeff() < 1e-6 &&
                          (x - target).tail<3>().cwiseAbs().maxCoeff() < 1e-8;
    const Verdict verdict = (reasons == 0 && atTarget) ? Verdict::Passed : Verdict::Limited;
    return {.verdict = verdict, .reasons = reasons, .setpoint = pose, .joints = ik.joints};
}

}  // namespace sonopilot::motion
