#include "sonopilot/sequence/params.hpp"

#include "sonopilot/core/config.hpp"
#include "sonopilot/core/errors.hpp"

namespace sonopilot::sequence {

SequenceParams sequenceParamsFromConfig(const config::Config& c) {
    SequenceParams p;
    const auto n = [&](const char* key) { return c.getNumber(key); };
    const auto i = [&](const char* key) { return static_cast<int>(c.getInt(key)); };
    p.approachSpeedMmS = n("sequence.approach_speed_mm_s");
    p.moveSpeedMmS = n("sequence.move_speed_mm_s");
    p.maxContactTravelMm = n("sequence.max_contact_travel_mm");
    p.scanIndentationMm = n("sequence.scan_indentation_mm");
    p.surfaceUpMm = n("sequence.surface_up_mm");
    p.surfaceForwardMm = n("sequence.surface_forward_mm");
    p.surfaceSteps = i("sequence.surface_steps");
    p.surfaceGainRadPerMm = n("sequence.surface_gain_rad_per_mm");
    p.forwardSign = c.getString("sequence.forward") == "+y" ? 1.0 : -1.0;
    p.partialContactRateDegS = n("sequence.partial_contact_rate_deg_s");
    p.scanSpeedMmS = n("sequence.scan_speed_mm_s");
    p.yawStepDeg = n("sequence.search_yaw_step_deg");
    p.maxSearchAngles = i("sequence.max_search_angles");
    p.deepSearchDepthMm = n("sequence.deep_search_depth_mm");
    p.ijvPressMm = n("sequence.ijv_press_mm");
    p.maxPressForceN = n("sequence.max_press_force_n");
    p.contactForceN = n("sequence.contact_force_n");
    p.noContactForceN = n("sequence.no_contact_force_n");
    p.maxPathDropMm = n("sequence.max_path_drop_mm");
    p.lostSearchReachMm = n("sequence.lost_search_reach_mm");
    p.pathOverscanMm = n("sequence.path_overscan_mm");
    p.ijvLightForceN = n("sequence.ijv_light_force_n");
    p.maxCcaDiameterMm = n("sequence.max_cca_diameter_mm");
    p.ijvChangeThreshold = n("sequence.ijv_change_threshold");
    p.maxIjvAttempts = i("sequence.max_ijv_attempts");
    p.ijvFallbackMaxChange = n("sequence.ijv_fallback_max_change");
    p.ijvExclusionMm = n("sequence.ijv_exclusion_mm");
    p.intimaRangeMm = n("sequence.intima_range_mm");
    p.intimaSpeedMmS = n("sequence.intima_speed_mm_s");
    p.intimaRunUpMm = n("sequence.intima_run_up_mm");
    p.intimaRangeDeg = n("sequence.intima_range_deg");
    p.intimaSpeedDegS = n("sequence.intima_speed_deg_s");
    p.intimaStopFraction = n("sequence.intima_stop_fraction");
    p.holdFraction = n("sequence.hold_fraction");
    p.maxIntimaAttempts = i("sequence.max_intima_attempts");
    p.holdLowFrames = i("sequence.hold_low_frames");
    p.lostCcaFrames = i("sequence.lost_cca_frames");
    p.breathFollowGainMmSPerN = n("sequence.breath_follow_gain_mm_s_per_n");
    p.holdMovedDepthMm = n("sequence.hold_moved_depth_mm");
    p.holdSlidMm = n("sequence.hold_slid_mm");
    p.maxResultAgeS = n("sequence.max_result_age_ms") / 1000.0;
    p.streamTimeoutS = n("sequence.stream_timeout_ms") / 1000.0;
    p.stateTimeoutS = n("sequence.state_timeout_s");
    p.timeBudgetS = n("sequence.time_budget_s");
    p.retractHeightMm = n("sequence.retract_height_mm");
    p.retractSpeedMmS = n("sequence.retract_speed_mm_s");
    if (p.holdFraction >= p.intimaStopFraction) {
        throw ConfigError("sequence.hold_fraction", std::to_string(p.holdFraction),
                          "below sequence.intima_stop_fraction (" + std::to_string(p.intimaStopFraction) +
                              "), or the hold restarts the search it just ended",
                          "effective configuration");
    }
    if (p.maxPressForceN >= c.getNumber("safety.max_force_n")) {
        throw ConfigError("sequence.max_press_force_n", std::to_string(p.maxPressForceN),
                          "below safety.max_force_n (" + std::to_string(c.getNumber("safety.max_force_n")) +
                              "), or the IJV press runs into the limiter",
                          "effective configuration");
    }
    if (p.contactForceN >= p.maxPressForceN) {
        throw ConfigError("sequence.contact_force_n", std::to_string(p.contactForceN),
                          "below sequence.max_press_force_n (" + std::to_string(p.maxPressForceN) + ")",
                          "effective configuration");
    }
    if (p.noContactForceN >= p.contactForceN) {
        throw ConfigError("sequence.no_contact_force_n", std::to_string(p.noContactForceN),
                          "below sequence.contact_force_n (" + std::to_string(p.contactForceN) + ")",
                          "effective configuration");
    }
    if (p.ijvLightForceN >= p.maxPressForceN) {
        throw ConfigError("sequence.ijv_light_force_n", std::to_string(p.ijvLightForceN),
                          "below sequence.max_press_force_n (" + std::to_string(p.maxPressForceN) +
                              "), or the IJV press has no room",
                          "effective configuration");
    }
    if (p.streamTimeoutS <= p.maxResultAgeS) {
        throw ConfigError("sequence.stream_timeout_ms", std::to_string(p.streamTimeoutS * 1000.0),
                          "above sequence.max_result_age_ms", "effective configuration");
    }
    return p;
}

}  // namespace sonopilot::sequence
