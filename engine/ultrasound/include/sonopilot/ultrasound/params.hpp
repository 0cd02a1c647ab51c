#pragma once
// Parameters of the B-mode analysis (000_612ffe8cb7f007b5.txt, section III). Lengths are in millimetres and
// are turned into pixels with the frame's spacing; where the spacing is unknown, with `assumedDepthMm` over
// the image area's height. Paper values are noted; where the paper gives none, the value and the reason are
// given here.

namespace sonopilot::ultrasound {

struct AnalysisParams {
    // --- image area
    // -------------------------------------------------------------------------------------------
    /// Fraction of a column's (row's) pixels that must be above the background and textured (differ from
    /// their neighbour two pixels on) for it to be inside the image area. Text, scales and calipers are
    /// sparse; speckle is dense, though the dark lumen and deep shadow lower a column's share.
    double areaColumnFraction = 0.10;
    double areaRowFraction = 0.20;

    // --- CCA longitudinal section (eq. 1, 2)
    // ------------------------------------------------------------------
    int columnStepPx = 10;   ///< paper: vertical lines every 10 px
    double smoothMm = 0.25;  ///< half-size of the smoothing box before sampling (paper: "a smoothing filter")
    double minRunMm = 1.5;   ///< min L: shorter dark runs are speckle, not lumen
    double gapMm = 0.5;      ///< paper's "gap": bottoms of neighbouring lines closer than this are grouped
    int growthSteps = 30;    ///< paper: the threshold grows 30 times
    /// The growth threshold never passes lumen + this fraction of (wall - lumen). The paper adds one grey
    /// level a step, which on bright-gain images carries the contour through the intima into the media; a cap
    /// relative to the image's own lumen and wall levels makes the growth gain-independent and stops it at
    /// the intima.
    double growthCapFraction = 0.35;
    double clearPenaltyFraction = 0.20;  ///< paper: clear section when penalty < 20% of the width
    /// A longitudinal section spans much of the width; a transverse vessel is a short blob.
    double minCoverageFraction = 0.45;
    double minDiameterMm = 2.5;
    double maxDiameterMm = 14.0;
    /// Along a longitudinal section the walls are nearly parallel: the diameter's interquartile spread over
    /// its median stays low. An oval (a transverse vein, a flattened gap) narrows to nothing at both ends.
    double maxDiameterVariation = 0.30;
    /// Intensity check outside the contour (the paper's cure for Fig. 8b): the band beyond each wall must be
    /// this many times brighter than the lumen (means over 1 mm bands).
    double minWallToLumenRatio = 2.0;
    /// ...and brighter than the typical tissue at its depth (the frame's median column mean, or less where
    /// the image darkens with depth): vessel walls are echogenic, while the tissue around a non-vessel dark
    /// gap is ordinary.
    double minWallContrast = 1.10;
    /// A followed vessel (BModeAnalyzer::setFollowDepth) is the valid lumen centred within this of the
    /// followed depth, or within this fraction of its diameter where that is more: a frame's motion (the
    /// press, the breath) moves a vessel by far less, and stacked vessels lie a diameter or more apart.
    double followToleranceMm = 1.5;
    double followToleranceFraction = 0.3;

    // --- LI / MA interfaces (eq. 3)
    // ---------------------------------------------------------------------------
    double wallSearchAboveMm = 1.6;   ///< ROI starts this far on the lumen side of the contour (a faint
                                      ///< intima can fall inside the thresholded lumen)
    double wallSearchBeyondMm = 2.2;  ///< and ends this far into the wall (LI lies at most ~0.4 mm beyond
                                      ///< the contour, MA at most maxImt beyond LI)
    double minImtMm = 0.25;           ///< the two interfaces are at least this far apart
    double maxImtMm = 1.8;
    int minContinuousPx = 15;  ///< continuity length threshold (paper gives no value)
    /// The second interface is kept only where its gradient is at least this fraction of the first's.
    double secondPeakFraction = 0.18;
    /// On the lumen side the background is the flat, dark lumen, so a fainter intima edge is still real.
    double lumenSidePeakFraction = 0.07;
    /// LI must also stand this many times above the mean gradient of the lumen-most strip of the window (the
    /// lumen's speckle), so that a display mapping that lifts dark pixels does not put LI inside the lumen.
    double lumenNoiseFactor = 5.0;
    double lumenNoiseStripMm = 0.5;

    // --- skin contact (eq. 4) and partial contact
    // -------------------------------------------------------------
    /// Contact when the mean inter-frame increase per pixel (grey levels) passes this: relative to image
    /// size, since eq. 4's raw sum grows with the pixel count.
    double contactMeanDiff = 6.0;
    /// Tissue is visible when this fraction of the area is above the noise floor.
    double tissueFraction = 0.35;
    /// A dark edge band: columns darker than this fraction of the median column mean, from an edge inward.
    double edgeDarkFraction = 0.35;
    double minEdgeBandFraction = 0.08;  ///< of the width

    // --- fallback spacing
    // -------------------------------------------------------------------------------------
    double assumedDepthMm =
        35.0;  ///< used only to size windows when no spacing is given; mm outputs stay null
};

}  // namespace sonopilot::ultrasound
