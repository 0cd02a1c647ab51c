#pragma once
// Synthetic B-mode frames for the detector's unit tests, with known geometry. They are drawn from a layer
// model (tissue, lumen, intima / media / adventitia) with multiplicative Rayleigh speckle and a blurring
// point-spread function; they are a test fixture, not the virtual patient (engine/sim), which is built from
// physics.

#include <opencv2/core/mat.hpp>

namespace sonopilot::testing {

enum class Vessel { None, Longitudinal, Transverse, Oval, DarkGap };

struct SyntheticSpec {
    cv::Size size{640, 480};
    double spacingMm = 0.06;
    double gain = 1.0;     ///< multiplies the echo amplitude before 8-bit clipping
    double speckle = 1.0;  ///< 0: none, 1: fully developed
    unsigned seed = 1;
    Vessel vessel = Vessel::Longitudinal;
    double depthMm = 14.0;  ///< lumen centre below the top
    double diameterMm = 6.5;
    double imtMm = 0.6;
    bool intima = true;            ///< the intima's bright line (on-axis view); false: one merged wall echo
    bool ijvAbove = false;         ///< a second, thin-walled dark band (the IJV) above the CCA
    double ijvGapMm = 2.4;         ///< between the IJV's lumen and the CCA's: under 1.4 mm, a septum
    double falloffPerMm = 0.0;     ///< the echo falls by this fraction per mm of depth (attenuation the TGC
                                   ///< leaves), down to a fifth of the surface's
    double centreXFraction = 0.5;  ///< for Transverse and Oval: where across the image
    double leftDarkFraction =
        0.0;  ///< an air band (partial contact) at the left edge, as a fraction of width
    double rightDarkFraction = 0.0;
    bool noContact = false;  ///< air: only the probe's noise
};

struct SyntheticFrame {
    cv::Mat grey;       ///< CV_8UC1
    double farLiY = 0;  ///< far-wall lumen-intima row (pixels), for longitudinal vessels
    double farMaY = 0;
    double nearLiY = 0;
};

[[nodiscard]] SyntheticFrame makeFrame(const SyntheticSpec& spec);

}  // namespace sonopilot::testing
