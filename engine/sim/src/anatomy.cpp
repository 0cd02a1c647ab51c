#include "sonopilot/sim/anatomy.hpp"

#include <algorithm>
#include <cmath>

#include <Eigen/Geometry>

namespace sonopilot::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;

double rad(double deg) {
    return deg * kPi / 180.0;
}

// The CCA's diameter over one heartbeat: a quick systolic rise and a slower fall, 0 at diastole, 1 at peak.
double pulseShape(double phase) {
    if (phase < 0.15) {
        const double x = phase / 0.15;
        return x * x * (3.0 - 2.0 * x);
    }
    return std::exp(-(phase - 0.15) / 0.18);
}

// Rigid motion of the whole neck at time t: breathing lifts it anteriorly; each event (a head turn, a
// swallow) moves it about the neck axis, ramping in over half a second and then staying.
Eigen::Isometry3d neckMotion(const Subject& s, const Eigen::Vector3d& pivot, double t) {
    Eigen::Isometry3d m = Eigen::Isometry3d::Identity();
    for (const auto& e : s.motion.events) {
        const double k = std::clamp((t - e.tS) / 0.5, 0.0, 1.0);
        if (k <= 0.0) {
            continue;
        }
        const double ramp = k * k * (3.0 - 2.0 * k);
        Eigen::Isometry3d step = Eigen::Isometry3d::Identity();
        step.translate(Eigen::Vector3d(e.translationMm[0], e.translationMm[1], e.translationMm[2]) * ramp);
        step.translate(pivot);
        step.rotate(Eigen::AngleAxisd(rad(e.rotationDeg[2]) * ramp, Eigen::Vector3d::UnitZ()) *
                    Eigen::AngleAxisd(rad(e.rotationDeg[1]) * ramp, Eigen::Vector3d::UnitY()) *
                    Eigen::AngleAxisd(rad(e.rotationDeg[0]) * ramp, Eigen::Vector3d::UnitX()));
        step.translate(-pivot);
        m = step * m;
    }
    if (s.motion.breathingMm > 0.0) {
        const double lift =
            s.motion.breathingMm * 0.5 * (1.0 - std::cos(2.0 * kPi * t / s.motion.breathingS));
        m.pretranslate(Eigen::Vector3d(0.0, 0.0, lift));
    }
    return m;
}

Quadric moved(const Quadric& q, const Eigen::Isometry3d& m) {
    Quadric out;
    out.centre = m * q.centre;
    out.shape = m.linear() * q.shape * m.linear().transpose();
    return out;
}

}  // namespace

Quadric::Line Quadric::alongLine(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir) const {
    const Eigen::Vector3d o = origin - centre;
    const Eigen::Vector3d so = shape * o;
    return {dir.dot(shape * dir), 2.0 * dir.dot(so), o.dot(so)};
}

Quadric tube(const Eigen::Vector3d& centre, const Eigen::Vector3d& axis, const Eigen::Vector3d& acrossDir,
             double across, double up) {
    const Eigen::Vector3d u = axis.normalized();
    const Eigen::Vector3d e1 = (acrossDir - acrossDir.dot(u) * u).normalized();
    const Eigen::Vector3d e2 = u.cross(e1);
    Quadric q;
    q.centre = centre;
    q.shape = e1 * e1.transpose() / (across * across) + e2 * e2.transpose() / (up * up);
    return q;
}

Quadric ellipsoid(const Eigen::Vector3d& centre, const Eigen::Vector3d& semiAxes) {
    Quadric q;
    q.centre = centre;
    q.shape = semiAxes.cwiseProduct(semiAxes).cwiseInverse().asDiagonal();
    return q;
}

double ijvCompressedDiameterMm(const Subject& s, double indentationMm) {
    // The vein's low pressure gives way: its diameter along the compression halves at ijv_collapse_mm.
    return s.ijvDiameterMm / (1.0 + std::max(0.0, indentationMm) / s.ijvCollapseMm);
}

double ccaCompressedDiameterMm(const Subject& s, double indentationMm) {
    // Arterial pressure resists: about 1.2% of the diameter per mm of indentation (8% at the 7 mm IJV test).
    return s.ccaDiameterMm * std::max(0.5, 1.0 - 0.012 * std::max(0.0, indentationMm));
}

double skinDepthMm(const Anatomy& a, const Eigen::Vector3d& p) {
    const double dx = p.x() - a.neckAxisPoint.x();
    const double dz = p.z() - a.neckAxisPoint.z();
    return a.neckRadiusMm - std::sqrt(dx * dx + dz * dz);
}

Eigen::Isometry3d neckMotionAt(const Subject& s, double tS) {
    return neckMotion(s, Eigen::Vector3d(0.0, 0.0, -s.neckRadiusMm), tS);
}

double tracheaCentreDepthMm(const Subject& s) {
    return s.skinMm + s.fatMm + 14.0;
}

double minCcaLateralMm(const Subject& s, double clearanceMm) {
    const double r = s.neckRadiusMm;
    const double fromAxis = r - tracheaCentreDepthMm(s);  // the trachea's centre from the neck's axis
    if (fromAxis <= 0.0) {
        return r;
    }
    // The beam over the artery, along the skin's inward normal at x = r sin t, passes the trachea's centre
    // at fromAxis sin t.
    const double beam = (kTracheaAirRadiusMm + clearanceMm) * r / fromAxis;
    // The artery's centre lies on that normal at r - depth from the neck's axis, fromAxis from the
    // trachea's centre's direction by the angle t: the centres stand sqrt(a^2 + f^2 - 2 a f cos t) apart,
    // which must reach the air's radius, the trachea's wall, the lumen's radius and the clearance.
    const double a = r - s.ccaDepthMm;
    const double apart = kTracheaAirRadiusMm + kTracheaWallMm + 0.5 * s.ccaDiameterMm + clearanceMm;
    double artery = r;
    if (a > 0.0) {
        const double cosT = (a * a + fromAxis * fromAxis - apart * apart) / (2.0 * a * fromAxis);
        artery = cosT >= 1.0 ? 0.0 : (cosT <= -1.0 ? r : r * std::sqrt(1.0 - cosT * cosT));
    }
    return std::min(r, std::max(beam, artery));
}

ProbePose probeOverCca(const Subject& s, double lateralOffsetMm, double heightMm) {
    const double r = s.neckRadiusMm;
    const double x = s.ccaLateralMm + lateralOffsetMm;
    const double tilt = std::asin(std::clamp(x / r, -1.0, 1.0));  // the skin's normal leans laterally
    const double surface = r + heightMm;
    return ProbePose::fromMmDeg(surface * std::sin(tilt), 0.0, -r + surface * std::cos(tilt), 0.0,
                                tilt * 180.0 / kPi, 0.0);
}

double lateralOffsetAlongSkinMm(const Subject& s, double alongSkinMm) {
    const double r = s.neckRadiusMm;
    const double at = std::asin(std::clamp(s.ccaLateralMm / r, -1.0, 1.0));
    return r * std::sin(std::min(at + alongSkinMm / r, 0.5 * kPi)) - s.ccaLateralMm;
}

Anatomy anatomyAt(const Subject& s, double tS, double indentationMm) {
    Anatomy a;
    const double r = s.neckRadiusMm;
    a.neckRadiusMm = r;
    a.skinMm = s.skinMm;
    a.fatMm = s.fatMm;
    a.muscleMm = s.muscleMm;
    a.imtMm = s.imtMm;
    const Eigen::Vector3d pivot(0.0, 0.0, -r);

    // The CCA at cca_depth_mm below the skin point at its lateral position, along the skin's inward normal (a
    // sonographer's probe stands normal to the skin), along the neck, tilted by yaw (about z) and pitch
    // (about x).
    const double xc = s.ccaLateralMm;
    const double skinZ = -r + std::sqrt(std::max(0.0, r * r - xc * xc));
    const Eigen::Vector3d outward = Eigen::Vector3d(xc, 0.0, skinZ + r) / r;
    const Eigen::Vector3d ccaCentre = Eigen::Vector3d(xc, 0.0, skinZ) - s.ccaDepthMm * outward;
    const Eigen::Vector3d ccaAxis =
        (Eigen::AngleAxisd(rad(s.ccaYawDeg), Eigen::Vector3d::UnitZ()) *
         Eigen::AngleAxisd(rad(s.ccaPitchDeg), Eigen::Vector3d::UnitX()) * Eigen::Vector3d::UnitY());
    const double heartPeriod = 60.0 / s.heartRateBpm;
    const double phase = std::fmod(tS, heartPeriod) / heartPeriod;
    const double diameter =
        ccaCompressedDiameterMm(s, indentationMm) * (1.0 + 0.01 * s.pulsePct * pulseShape(phase));
    a.ccaLumenRadiusMm = 0.5 * diameter;

    // The IJV, offset laterally (away from the midline) and anteriorly, parallel to the CCA, flattened by the
    // probe.
    const Eigen::Vector3d ijvCentre = ccaCentre + Eigen::Vector3d(s.ijvLateralMm, 0.0, s.ijvAnteriorMm);
    const double ijvUp = 0.5 * ijvCompressedDiameterMm(s, indentationMm);
    const double ijvAcross =
        0.5 * s.ijvDiameterMm * (1.0 + 0.3 * (1.0 - ijvUp / (0.5 * s.ijvDiameterMm + 1e-9)));
    Quadric ijv =
        tube(ijvCentre, ccaAxis, Eigen::Vector3d::UnitX(), std::max(0.05, ijvAcross), std::max(0.05, ijvUp));
    // The thyroid lobe, medial to the CCA; the trachea at the midline; the prevertebral bone deep to the
    // artery.
    Quadric thyroid = ellipsoid(Eigen::Vector3d(xc - 0.5 * diameter - 9.0, 0.0, ccaCentre.z() + 3.0),
                                Eigen::Vector3d(7.0, 22.0, 8.0));
    Quadric trachea = tube(Eigen::Vector3d(0.0, 0.0, -tracheaCentreDepthMm(s)), Eigen::Vector3d::UnitY(),
                           Eigen::Vector3d::UnitX(), kTracheaAirRadiusMm, kTracheaAirRadiusMm);
    a.boneDepthMm = std::max(s.ccaDepthMm + 0.5 * diameter + 9.0, 30.0);

    const Eigen::Isometry3d m = neckMotion(s, pivot, tS);
    a.neckAxisPoint = m * pivot;
    a.ccaCentre = m * ccaCentre;
    a.ccaAxis = m.linear() * ccaAxis;
    a.ijv = moved(ijv, m);
    a.thyroid = moved(thyroid, m);
    a.trachea = moved(trachea, m);
    for (const auto& c : s.confounders) {
        const Eigen::Vector3d centre = Eigen::Vector3d(xc + c.lateralMm, 0.0, skinZ) - c.depthMm * outward;
        a.gaps.push_back(moved(
            ellipsoid(centre, Eigen::Vector3d(0.5 * c.heightMm, 0.5 * c.lengthMm, 0.5 * c.heightMm)), m));
    }
    return a;
}

}  // namespace sonopilot::sim
