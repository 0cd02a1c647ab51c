#pragma once
// The simulated linear-array probe and its pose in the patient frame.

#include <algorithm>
#include <cmath>

#include <Eigen/Geometry>
#include <opencv2/core/types.hpp>

namespace sonopilot::sim {

struct ProbeSpec {
    double frequencyMhz = 13.0;  ///< the seed paper's probe: the preset's centre frequency
    /// The lowest centre frequency the array's band allows (a 13 MHz linear array's -6 dB band reaches down
    /// to some 6-7 MHz), that a scanner's penetration preset uses for deep or attenuating necks.
    double minFrequencyMhz = 7.5;
    double apertureMm = 38.0;  ///< array length: the image's width
    double depthMm = 40.0;     ///< imaging depth: the image's height
    /// The depths the virtual scanner offers: a linear array's presets run from some 20 mm (thyroid,
    /// superficial) to 60 mm.
    static constexpr double kMinDepthMm = 20.0;
    static constexpr double kMaxDepthMm = 60.0;
    int width =
        640;  ///< the captured frame; the image area inside it keeps square pixels, as a scanner shows it
    int height = 480;
    /// At the preset frequency; both scale with the wavelength, 1 / f (a pulse of as many cycles, a beam of
    /// the same aperture and focus).
    double axialResolutionMm = 0.25;  ///< a 2-cycle pulse at 13 MHz (wavelength 1540 m/s / 13 MHz = 0.118 mm)
    double lateralResolutionMm = 0.45;  ///< beam width at focus for a 38 mm, 13 MHz array
    /// Beam lines are this far apart, or the nearest whole number of pixels to it: a linear array forms
    /// some 128-256 lines over its aperture (190 over 38 mm here), fewer than the display has columns, and
    /// the scanner interpolates between them. Within half the lateral resolution at the preset, so the
    /// beam's profile is sampled well enough to interpolate.
    double lineSpacingMm = 0.2;
    double dynamicRangeDb = 60.0;
    double gelMm = 0.3;  ///< coupling gel: the face still images through a gap up to this wide
    /// Whether a transmit frequency lies in the probe's band, minFrequencyMhz to the preset (to within 1e-9).
    [[nodiscard]] bool inBand(double mhz) const {
        return std::isfinite(mhz) && mhz >= minFrequencyMhz - 1e-9 && mhz <= frequencyMhz + 1e-9;
    }
    /// Square pixels: the depth fills the frame's height, and the aperture takes the width that follows.
    [[nodiscard]] double pixelMm() const { return depthMm / height; }
    [[nodiscard]] int imageColumns() const {
        return std::min(width, static_cast<int>(std::lround(apertureMm / pixelMm())));
    }
    /// Image columns from one beam line to the next (at least 1).
    [[nodiscard]] int pixelsPerLine() const {
        return std::max(1, static_cast<int>(std::lround(lineSpacingMm / pixelMm())));
    }
    /// Where the image lies in the frame: centred, black on either side.
    [[nodiscard]] cv::Rect imageArea() const {
        return {(width - imageColumns()) / 2, 0, imageColumns(), height};
    }
};

/// Probe pose in the patient frame: origin at the centre of the array face; x along the array (image x), z
/// along the beam into tissue (image y), y = z × x (the elevation, the slice's normal).
struct ProbePose {
    Eigen::Isometry3d patientFromProbe = Eigen::Isometry3d::Identity();

    /// From mm and degrees: position of the face centre, then rotations rx, ry, rz (applied z, then y, then
    /// x, about the patient axes), starting from the reference orientation: array along the neck (+y), beam
    /// posterior (-z), so that a longitudinal section of a vessel along the neck is the default view.
    [[nodiscard]] static ProbePose fromMmDeg(double x, double y, double z, double rxDeg, double ryDeg,
                                             double rzDeg);
};

}  // namespace sonopilot::sim
