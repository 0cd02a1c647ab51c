#pragma once
// The probe sequence's distances, speeds, thresholds and timeouts (`sequence.*` in config). Defaults are the
// seed paper's values where it gives one (b = 10 mm, c = 7.5 mm, three surface steps, the 7 mm press, 80% and
// 50% of the best intima score); the others are our choices, each named as such in docs/sequence.md.

namespace sonopilot::config {
class Config;
}

namespace sonopilot::sequence {

struct SequenceParams {
    // Contact and the surface path (Fig. 5b)
    double approachSpeedMmS = 6.0;        ///< moving down towards the skin
    double moveSpeedMmS = 15.0;           ///< up and forward moves off the skin
    double maxContactTravelMm = 30.0;     ///< down this far with no contact: give up
    double scanIndentationMm = 2.0;       ///< pressed in below first contact while imaging
    double surfaceUpMm = 10.0;            ///< b
    double surfaceForwardMm = 7.5;        ///< c
    int surfaceSteps = 3;                 ///< three steps: four surface points
    double surfaceGainRadPerMm = 0.1;     ///< k in e = k (b - d); below the geometric 1/c = 0.133
    double forwardSign = -1.0;            ///< forward is probe -y (towards the neck's midline) or +y
    double partialContactRateDegS = 4.0;  ///< rotation towards a dark edge band
    // CCA search (Fig. 6a)
    double scanSpeedMmS = 3.0;
    double yawStepDeg = 10.0;  ///< further search angles: +step, -step, +2 step, ...
    int maxSearchAngles = 5;
    double deepSearchDepthMm = 50.0;  ///< imaging depth after an angle without the CCA (0: the preset's)
    // IJV test
    double ijvPressMm = 7.0;
    double maxPressForceN = 9.0;  ///< no harder: the IJV press stops here, and every state backs off above it
    double contactForceN = 2.0;   ///< a force this high says skin contact too, where the image does not
    double noContactForceN = 0.1;     ///< CCA search: a measured force under this is off the skin
    double maxPathDropMm = 4.0;       ///< and the path is lowered along the beam by this at most
    double pathOverscanMm = 4.0;      ///< every search scans this far past the path's end
    double lostSearchReachMm = 10.0;  ///< a lost artery is searched at least this far either side of it
    double ijvLightForceN = 2.0;      ///< the IJV test measures the vessel no harder pressed than this
    double maxCcaDiameterMm = 12.0;   ///< a lumen wider than this at its widest is not the CCA (0: off)
    double ijvChangeThreshold = 0.2;  ///< relative diameter change that marks the compressible IJV
    int maxIjvAttempts = 3;
    /// The search angles (or, before a first hold, nearly all the time budget) used up, the rejected vessel
    /// that changed least is taken for the CCA where it changed by less than this (0: never)
    double ijvFallbackMaxChange = 0.3;
    double ijvExclusionMm = 4.0;  ///< path length either side of a rejected IJV not searched again
    // Intima search (Fig. 6b) and hold
    double intimaRangeMm = 2.5;  ///< y scan: +-this about where the CCA was found
    double intimaSpeedMmS = 2.0;
    double intimaRunUpMm = 2.0;   ///< the last y scans begin this far before the range
    double intimaRangeDeg = 6.0;  ///< z rotation scan
    double intimaSpeedDegS = 4.0;
    double intimaStopFraction = 0.8;  ///< stop on the way back at this fraction of the best score
    double holdFraction = 0.5;        ///< hold while the score stays at or above this fraction
    int maxIntimaAttempts = 3;
    int holdLowFrames = 30;  ///< consecutive frames below the hold fraction that restart the intima search
    int lostCcaFrames = 10;  ///< consecutive frames without the CCA that restart the CCA search
    double breathFollowGainMmSPerN = 15.0;  ///< intima search and hold: follow the neck's breath (0: off)
    double holdMovedDepthMm = 1.0;  ///< hold: the lumen's depth moving this far in a second, beyond what the
                                    ///< contact force explains, searches again
    double holdSlidMm = 1.0;        ///< hold: the tissue sliding this far along the array in a second too
    // Feedback freshness, timeouts, stop
    double maxResultAgeS = 0.25;    ///< older analysis results are not used
    double streamTimeoutS = 0.5;    ///< no usable frame for this long: the stream is lost
    double stateTimeoutS = 40.0;    ///< any state but holding and paused
    double timeBudgetS = 120.0;     ///< from Start to holding
    double retractHeightMm = 20.0;  ///< above the skin contact, along the probe axis
    double retractSpeedMmS = 10.0;
};

/// Reads `sequence.*`. Throws ConfigError for values the schema allows but that do not fit together.
[[nodiscard]] SequenceParams sequenceParamsFromConfig(const config::Config& config);

}  // namespace sonopilot::sequence
