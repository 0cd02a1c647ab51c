#pragma once
// The receiver's electronic noise in the displayed image, as the scanner's gain lifts it over the preset.

namespace sonopilot::ultrasound {

/// One pixel in five of complex Gaussian noise lies this far above its rms level per component (P(|n| > r) =
/// e^(-r^2/2) with r = 1.79): where the preset's display floor sits, so that the preset shows the noise
/// black.
inline constexpr double kNoiseTailDb = 5.1;

/// A lift of `liftAtFaceDb` at the face and `liftDbPerMm` more per millimetre of depth (gain and TGC over the
/// preset): at the preset the noise lies at the display's floor, black, and a lift raises it as it raises the
/// echoes. The TGC lifts the deep rows more, so a lumen 10 mm deep shows less noise than one 40 mm deep.
struct ReceiverNoise {
    double liftAtFaceDb = 0.0;
    double liftDbPerMm = 0.0;
    double dynamicRangeDb = 60.0;  ///< the display's log compression (AutoGainParams::dynamicRangeDb)
    double displayGamma = 1.8;     ///< and its gamma

    /// The mean grey level of the noise `depthMm` below the face: what a lumen there shows; 0 where the lift
    /// leaves the noise below the display's floor.
    [[nodiscard]] double meanGreyAt(double depthMm) const;
    /// The grey level one pixel in five of the noise passes there (the floor of visible tissue).
    [[nodiscard]] double tailGreyAt(double depthMm) const;

    friend bool operator==(const ReceiverNoise&, const ReceiverNoise&) = default;
};

}  // namespace sonopilot::ultrasound
