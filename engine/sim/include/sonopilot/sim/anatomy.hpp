#pragma once
// The neck of one subject at one instant, in the patient frame (x lateral, towards the scanned side; y along
// the neck, towards the head; z anterior, out of the skin; mm). Structures are quadrics, so that along a beam
// line every one of them is a quadratic in depth: cheap to evaluate for every pixel.

#include <Eigen/Geometry>

#include "sonopilot/sim/probe.hpp"
#include "sonopilot/sim/subject.hpp"

namespace sonopilot::sim {

/// A tube (the CCA, the IJV, the trachea) or ellipsoid, in a frame whose origin is its centre: q(p) < 1
/// inside.
struct Quadric {
    Eigen::Vector3d centre = Eigen::Vector3d::Zero();
    Eigen::Matrix3d shape = Eigen::Matrix3d::Zero();  ///< q(p) = (p - c)^T shape (p - c)
    /// Coefficients of q(origin + t * dir) = a t^2 + b t + c.
    struct Line {
        double a;
        double b;
        double c;
    };
    [[nodiscard]] Line alongLine(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir) const;
};

/// Tube of elliptical cross-section around an axis: semi-axes `across` (in the plane of the axis and
/// `acrossDir`) and `up` (the remaining direction).
[[nodiscard]] Quadric tube(const Eigen::Vector3d& centre, const Eigen::Vector3d& axis,
                           const Eigen::Vector3d& acrossDir, double across, double up);
[[nodiscard]] Quadric ellipsoid(const Eigen::Vector3d& centre, const Eigen::Vector3d& semiAxes);

inline constexpr double kTracheaWallMm = 2.0;  ///< the trachea's cartilage wall, outside its air

struct Anatomy {
    double neckRadiusMm = 58.0;
    Eigen::Vector3d neckAxisPoint{0.0, 0.0, -58.0};  ///< the neck is a cylinder along y through this point
    Eigen::Vector3d ccaCentre = Eigen::Vector3d::Zero();
    Eigen::Vector3d ccaAxis = Eigen::Vector3d::UnitY();
    double ccaLumenRadiusMm = 3.15;  ///< at this instant (pulsation)
    double imtMm = 0.6;
    double adventitiaMm = 0.5;
    Quadric ijv;
    double ijvWallMm = 0.25;
    Quadric thyroid;
    Quadric trachea;
    double tracheaWallMm = kTracheaWallMm;
    double boneDepthMm = 40.0;  ///< the vertebral surface, below the skin at the midline
    std::vector<Quadric> gaps;  ///< the confounders: dark gaps with no wall
    double skinMm = 1.8;
    double fatMm = 4.0;
    double muscleMm = 7.0;
};

/// The subject's neck at time t (s): pulsation, breathing and motion events applied; `indentationMm` is the
/// probe's indentation above the CCA (it compresses the IJV far more than the artery, see
/// docs/virtual-patient.md).
[[nodiscard]] Anatomy anatomyAt(const Subject& s, double tS, double indentationMm);

/// The neck's rigid motion at time t in the patient frame: breathing and the subject's motion events (the
/// same motion the B-mode and the RGB-D scene show).
[[nodiscard]] Eigen::Isometry3d neckMotionAt(const Subject& s, double tS);

/// IJV diameter (along the compression) and CCA diameter under indentation: the soft-tissue model's vessel
/// part.
[[nodiscard]] double ijvCompressedDiameterMm(const Subject& s, double indentationMm);
[[nodiscard]] double ccaCompressedDiameterMm(const Subject& s, double indentationMm);

/// The probe over the CCA's start position, normal to the skin, its array along the neck: `lateralOffsetMm`
/// from the artery (positive away from the midline), `heightMm` above the skin (negative: pressed in).
[[nodiscard]] ProbePose probeOverCca(const Subject& s, double lateralOffsetMm, double heightMm);
/// The `lateralOffsetMm` of probeOverCca (across the patient frame, x) of the skin point `alongSkinMm` from
/// the one over the CCA, along the skin away from the midline. On a flat neck the two agree; round a small
/// neck's side they do not (10 mm along the skin, the artery 50 degrees round a 46 mm neck, is 5.6 mm
/// across). Past the neck's side: its side.
[[nodiscard]] double lateralOffsetAlongSkinMm(const Subject& s, double alongSkinMm);

/// The trachea: an air-filled tube along the neck at the midline, inside a cartilage wall
/// (Anatomy::tracheaWallMm). Its centre lies tracheaCentreDepthMm below the skin at the midline.
inline constexpr double kTracheaAirRadiusMm = 9.0;
[[nodiscard]] double tracheaCentreDepthMm(const Subject& s);

/// The least `cca_lateral_mm` for which the beam normal to the skin over the artery passes `clearanceMm`
/// lateral of the trachea's air column, and the artery's lumen lies `clearanceMm` outside the trachea's
/// cartilage wall. The beam points at the neck's axis, so it passes the trachea's centre at (r - t) lateral
/// / r (r the neck's radius, t the trachea's depth), and the artery lies on it: in a small neck a deep
/// artery drawn close to the midline would lie over the air, or against it, or in it, which no neck has
/// (the thyroid lobe lies between them).
[[nodiscard]] double minCcaLateralMm(const Subject& s, double clearanceMm);

/// Depth of a point below the neck's (undeformed) skin: negative outside.
[[nodiscard]] double skinDepthMm(const Anatomy& a, const Eigen::Vector3d& p);

}  // namespace sonopilot::sim
