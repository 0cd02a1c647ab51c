#pragma once
// B-mode image formation for the virtual patient: a convolution model (docs/virtual-patient.md).
//
// Along every beam line (ProbeSpec::lineSpacingMm apart, a whole number of pixel columns) and for every pixel
// column's scatterers around it: the tissue there (in the undeformed neck, so speckle moves with the tissue),
// a complex scatterer drawn from a hash of its position with the tissue's echogenicity, plus specular echoes
// of the CCA's interfaces weighted by the angle between beam and interface normal; shadowing behind air and
// bone; then a complex Gaussian point-spread function (axial pulse, lateral beam, at every pixel), the
// envelope, round-trip attenuation less time-gain compensation, gain, electronic noise and log compression to
// 8 bits.

#include <cstdint>
#include <vector>

#include <opencv2/core/mat.hpp>

#include "sonopilot/sim/anatomy.hpp"
#include "sonopilot/sim/point_spread.hpp"
#include "sonopilot/sim/probe.hpp"

namespace sonopilot::sim {

struct RenderedFrame {
    cv::Mat grey;        ///< CV_8UC1, probe.width x probe.height: what the scanner displays
    cv::Mat envelope;    ///< CV_32FC1: the linear envelope before log compression (for speckle statistics)
    cv::Rect imageArea;  ///< where the B-mode image lies in the frame (square pixels of ProbeSpec::pixelMm)
    double contactFraction = 0.0;  ///< of the array in contact with the skin (through the gel)
    double indentationMm = 0.0;    ///< of the face centre below the undeformed skin
    double planeOffsetMm = 0.0;    ///< distance of the image plane from the CCA's axis, at the image centre
    double axisAcrossMm = 0.0;     ///< the same, signed: where the axis lies along the probe's y (elevation)
    double planeAngleRad = 0.0;    ///< angle between the CCA's axis and the image plane
    /// Where the centre beam passes the CCA's axis, in the image: mm below the face, the probe's press
    /// applied (the tissue above the artery is squashed and the artery moves down with it). NaN where the
    /// beam runs along the axis.
    double ccaDepthMm = 0.0;
    double ccaLumenRadiusMm = 0.0;  ///< the artery's lumen radius (compressed as the press leaves it)

    /// Whether a lumen an analysis measured `depthMm` below the face in this frame is the CCA: the image
    /// plane passes within 2 mm of the artery's axis, and the depth is the artery's in the image (ccaDepthMm,
    /// with the press's deformation), to within its lumen radius or 2 mm. The scan's judge of the held
    /// vessel.
    [[nodiscard]] bool showsCcaAt(double depthMm) const;
};

class BModeRenderer {
public:
    explicit BModeRenderer(ProbeSpec spec = {});
    [[nodiscard]] const ProbeSpec& spec() const noexcept { return spec_; }

    /// Renders the frame the probe at `pose` sees of `subject` at time `tS`. The result stays valid until the
    /// next call; its grey pixels may be kept beyond it (a copy of the cv::Mat header shares them, and the
    /// next call then renders into fresh ones). Deterministic: the same subject, pose and time give the same
    /// pixels.
    const RenderedFrame& render(const Subject& subject, const ProbePose& pose, double tS);

    /// Receive gain set on the scanner over the subject's preset (`gain_db` and the built-in TGC): an overall
    /// gain and a TGC slope in dB per cm of depth. It amplifies the electronic noise with the echoes (the
    /// noise is 60 dB below white at the preset, whatever the preset's gain: the model's noise is the
    /// display's floor there), so more gain cannot show tissue that lies below the noise.
    void setReceiveGain(double gainDb, double tgcDbPerCm) {
        receiveGainDb_ = gainDb;
        receiveTgcDbPerCm_ = tgcDbPerCm;
    }
    /// The transmit centre frequency, within the probe's band (ProbeSpec::minFrequencyMhz to its preset;
    /// UsageError outside it or where not finite). A lower one attenuates less (round-trip attenuation is
    /// proportional to it) but resolves less (both resolutions grow with the wavelength) and scatters less
    /// (diffuse backscatter amplitude as f^0.6, intensity as f^1.2, as soft tissue's; specular echoes of the
    /// vessel's interfaces do not depend on it).
    void setFrequency(double frequencyMhz);
    [[nodiscard]] double frequencyMhz() const noexcept { return frequencyMhz_; }

private:
    ProbeSpec spec_;
    double frequencyMhz_;
    float diffuseScale_ = 1.0F;  // diffuse backscatter at frequencyMhz_ against the preset's
    double receiveGainDb_ = 0.0;
    double receiveTgcDbPerCm_ = 0.0;
    RenderedFrame frame_;
    detail::PointSpread psf_;  // the complex field, written a beam at a time and blurred
    std::vector<float> rowGain_;
    std::vector<float> receiveGain_;  // per row: the receive gain set on the scanner, for the noise
    std::vector<double> rowDepth_;    // per row: its depth below the face (mm)

    std::vector<double> beamDepth_;     // per beam line: each sample's undeformed depth
    std::vector<float> beamAmp_;        // its scattering amplitude (gain, attenuation and shadow applied)
    std::vector<float> beamSpec_;       // its coherent (specular) echo
    std::vector<double> beamRc2_;       // near the artery: its squared radius from the artery's axis
    std::vector<float> noise_;          // the electronic noise table, complex values interleaved
    std::vector<std::int32_t> logLut_;  // grey levels indexed by a float's top 17 bits, lutFirst_ to lutLast_
    std::int32_t lutFirst_ = 0;
    std::int32_t lutLast_ = 0;
};

}  // namespace sonopilot::sim
