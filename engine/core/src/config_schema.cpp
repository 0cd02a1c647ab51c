// The schema of Sonopilot's configuration. docs/configuration.md documents these keys; a unit test checks
// that the document and this table agree. Add a key here only together with the code that reads it.

#include "sonopilot/core/config.hpp"
#include "sonopilot/core/parse.hpp"

namespace sonopilot::config {
namespace {

// "auto", or four unsigned integers separated by commas.
bool isRoiText(std::string_view text) {
    if (text == "auto") {
        return true;
    }
    int numbers = 0;
    bool inNumber = false;
    for (const char c : text) {
        if (c >= '0' && c <= '9') {
            numbers += inNumber ? 0 : 1;
            inNumber = true;
        } else if (c == ',' && inNumber) {
            inNumber = false;
        } else {
            return false;
        }
    }
    return inNumber && numbers == 4;
}

KeySpec number(std::string key, double value, double lo, double hi, std::string description) {
    return {.key = std::move(key),
            .type = ValueType::Number,
            .defaultValue = value,
            .min = lo,
            .max = hi,
            .description = std::move(description)};
}

KeySpec integer(std::string key, long long value, long long lo, long long hi, std::string description) {
    return {.key = std::move(key),
            .type = ValueType::Integer,
            .defaultValue = value,
            .min = static_cast<double>(lo),
            .max = static_cast<double>(hi),
            .description = std::move(description)};
}

// The probe sequence (docs/sequence.md). "Paper" marks the seed paper's values.
void addSequenceKeys(Schema& s) {
    s.add(number("sequence.approach_speed_mm_s", 6.0, 0.5, 20.0, "Speed moving down towards the skin."));
    s.add(number("sequence.move_speed_mm_s", 15.0, 0.5, 30.0,
                 "Speed of the up and forward moves off the skin."));
    s.add(number("sequence.max_contact_travel_mm", 30.0, 5.0, 50.0,
                 "Travel down without skin contact before the sequence gives up."));
    s.add(number("sequence.scan_indentation_mm", 2.0, 0.0, 6.0,
                 "Press below first contact while imaging (coupling)."));
    s.add(number("sequence.surface_up_mm", 10.0, 2.0, 20.0,
                 "Surface path: b, the lift before each step (paper)."));
    s.add(number("sequence.surface_forward_mm", 7.5, 2.0, 15.0,
                 "Surface path: c, the step along the skin (paper)."));
    s.add(integer("sequence.surface_steps", 3, 1, 7,
                  "Surface path: steps, giving steps + 1 points (paper: 3)."));
    s.add(number("sequence.surface_gain_rad_per_mm", 0.1, 0.0, 0.2,
                 "Surface path: k in e = k(b - d), below the geometric 1/c."));
    s.add({.key = "sequence.forward",
           .type = ValueType::Choice,
           .defaultValue = "-y",
           .choices = {"-y", "+y"},
           .description = "Direction of the surface path in the probe frame (towards the neck's midline)."});
    s.add(number("sequence.partial_contact_rate_deg_s", 4.0, 0.0, 20.0,
                 "Rotation towards a dark edge band (partial contact), about probe y."));
    s.add(number("sequence.scan_speed_mm_s", 3.0, 0.5, 15.0, "CCA search: speed along the surface path."));
    s.add(number("sequence.search_yaw_step_deg", 10.0, 1.0, 20.0,
                 "CCA search: step between search angles about the beam (0, +step, -step, ...)."));
    s.add(integer("sequence.max_search_angles", 5, 1, 9, "CCA search: angles tried before giving up."));
    s.add(
        number("sequence.deep_search_depth_mm", 50.0, 0.0, 100.0,
               "CCA search: after an angle without the CCA, the scanner is asked to image this deep for the "
               "rest of the run, in case the artery lies at the bottom of the preset's depth or below it "
               "(our addition; 0 keeps the preset's depth)."));
    s.add(number("sequence.ijv_press_mm", 7.0, 1.0, 9.0,
                 "IJV test: press until the face is this far below the skin (paper: 7 mm)."));
    s.add(
        number("sequence.max_press_force_n", 9.0, 1.0, 20.0,
               "The sequence presses no harder: the IJV press stops here, and any state backs off while the "
               "force is above it (the patient moving into the probe). Below safety.max_force_n."));
    s.add(
        number("sequence.contact_force_n", 2.0, 0.2, 20.0,
               "Contact and surface path: a contact force this high also says skin contact, where the image "
               "does not (a dim image, gel missing). Below sequence.max_press_force_n."));
    s.add(number("sequence.no_contact_force_n", 0.1, 0.01, 2.0,
                 "CCA search: a measured contact force under this says the probe is off the skin (the neck "
                 "moved away from the recorded path), and the path is lowered (our addition). Below "
                 "sequence.contact_force_n."));
    s.add(number("sequence.max_path_drop_mm", 4.0, 0.0, 10.0,
                 "CCA search: the path is lowered along the beam by this at most where the probe is off the "
                 "skin (our addition; 0: never lowered)."));
    s.add(number("sequence.path_overscan_mm", 4.0, 0.0, 15.0,
                 "CCA search: every scan along the path goes this far past its end (the last surface point, "
                 "nearest the midline), along its tangent, for an artery just beyond it (our addition; 0: "
                 "the path alone)."));
    s.add(number("sequence.lost_search_reach_mm", 10.0, 0.0, 30.0,
                 "CCA search after the artery was lost (a head turn carries it round the neck): the search "
                 "reaches at least this far either side of where it was, past the path's ends along their "
                 "tangents where needed (our addition; 0: the path alone)."));
    s.add(number("sequence.ijv_light_force_n", 2.0, 0.1, 20.0,
                 "IJV test: where the force measures more, the probe first lifts until it is this light, so "
                 "that the vein is measured before it is squashed and the press has room below "
                 "sequence.max_press_force_n (a dim image finds the skin late, by force)."));
    s.add(
        number("sequence.max_cca_diameter_mm", 12.0, 0.0, 30.0,
               "CCA search: a lumen measured wider than this at its widest is not the CCA (adults' CCA is "
               "6.1-6.5 +- 1 mm, Krejza 2006; the measured chord runs to some 15% over it): the IJV, or the "
               "IJV and the CCA in one band. It is passed over without the IJV test (our addition; 0: "
               "off)."));
    s.add(number("sequence.ijv_change_threshold", 0.2, 0.05, 0.9,
                 "IJV test: relative diameter change under the press that marks the IJV (the paper gives "
                 "none; ours: on the virtual patients the artery changed by under 20% in 92 of 95 held "
                 "runs, and the veins that 30% took for the artery by 12-29%)."));
    s.add(integer(
        "sequence.max_ijv_attempts", 3, 1, 8,
        "IJV test: rejected vessels before the sequence gives up (the paper's robot got trapped here)."));
    s.add(number(
        "sequence.ijv_fallback_max_change", 0.3, 0.0, 0.9,
        "IJV test: once the search angles are used up without a CCA (or, before a first hold, all but "
        "40 s of the time budget), the vessel not taken for the CCA (rejected as the IJV, or measured on "
        "its band) that changed least under the press is gone back to and taken for the CCA, if it changed "
        "by less than this; once per Start (our addition: the IJV collapses, an artery pressed off its "
        "axis narrows by the tissue's slide; 0: never)."));
    s.add(number("sequence.ijv_exclusion_mm", 4.0, 0.0, 15.0,
                 "IJV test: path length either side of a rejected IJV that is not searched again."));
    s.add(number("sequence.intima_range_mm", 2.5, 0.5, 8.0, "Intima search: y scan range either side."));
    s.add(number("sequence.intima_speed_mm_s", 2.0, 0.2, 5.0, "Intima search: y scan speed."));
    s.add(number("sequence.intima_run_up_mm", 2.0, 0.0, 5.0,
                 "Intima search: the last y scans, and the approach to their peak, begin this far before "
                 "the range, so that the skin's drag has turned with the probe within it."));
    s.add(
        number("sequence.intima_range_deg", 6.0, 1.0, 15.0, "Intima search: z rotation range either side."));
    s.add(number("sequence.intima_speed_deg_s", 4.0, 0.5, 10.0, "Intima search: z rotation speed."));
    s.add(number("sequence.intima_stop_fraction", 0.8, 0.3, 1.0,
                 "Intima search: stop on the way back at this fraction of the best score (paper: 80%)."));
    s.add(number("sequence.hold_fraction", 0.5, 0.1, 0.95,
                 "Hold while the intima score stays at or above this fraction of the best (paper: 50%)."));
    s.add(integer("sequence.max_intima_attempts", 3, 1, 10,
                  "Intima search: sweeps without success before the CCA search runs again."));
    s.add(integer("sequence.hold_low_frames", 30, 1, 200,
                  "Hold: consecutive frames below the hold fraction that restart the intima search (about "
                  "1.5 s at 20 frames/s: longer than a breath's dip, shorter than a head turn's loss)."));
    s.add(integer("sequence.lost_cca_frames", 10, 1, 200,
                  "Hold: consecutive frames without the CCA that restart the CCA search."));
    s.add(number("sequence.breath_follow_gain_mm_s_per_n", 15.0, 0.0, 100.0,
                 "Intima search and hold: speed along the patient's anterior per newton of contact force "
                 "above the search's first, so that the probe rides the breath with the neck (our "
                 "addition; 0 holds the pose still, as the seed paper does)."));
    s.add(number("sequence.hold_moved_depth_mm", 1.0, 0.0, 5.0,
                 "Hold: the followed lumen's depth in the image moving this far within a second, beyond what "
                 "the contact force's change explains (the breath's swing of the indentation), says the "
                 "patient moved (a head turn, a shift): the intima search runs again (our addition; 0: "
                 "off)."));
    s.add(number("sequence.hold_slid_mm", 1.0, 0.0, 20.0,
                 "Hold: the tissue sliding this far along the array within a second (the image's speckle "
                 "against the frame before) says the neck moved along itself (a swallow), which carries an "
                 "artery at an angle to the neck across the image plane: the intima search runs again (our "
                 "addition; 0: off)."));
    s.add(number("sequence.max_result_age_ms", 250.0, 20.0, 2000.0,
                 "Analysis results older than this (frame to use) are not used."));
    s.add(number("sequence.stream_timeout_ms", 500.0, 50.0, 10000.0,
                 "No usable B-mode frame for this long: the stream is lost, the probe retracts."));
    s.add(number("sequence.state_timeout_s", 40.0, 1.0, 600.0,
                 "Timeout of each state but holding and paused."));
    s.add(number("sequence.time_budget_s", 120.0, 5.0, 3600.0, "From Start to holding."));
    s.add(number("sequence.retract_height_mm", 20.0, 2.0, 25.0,
                 "Stop and faults: retract this far above the skin."));
    s.add(number("sequence.retract_speed_mm_s", 10.0, 1.0, 30.0, "Stop and faults: retract speed."));
}

void addMotionKeys(Schema& s) {
    s.add({.key = "motion.mechanism",
           .type = ValueType::Choice,
           .defaultValue = "ups",
           .choices = {"ups", "rus"},
           .description =
               "Parallel mechanism of the probe holder. ups: 6-UPS (Stewart-Gough, linear legs); rus: "
               "6-RUS (rotary cranks and rods)."});
    s.add(number("motion.base_radius_mm", 90.0, 10.0, 500.0, "Radius of the base anchors' circle."));
    s.add(number(
        "motion.platform_radius_mm", 45.0, 10.0, 500.0,
        "Radius of the platform anchors' circle (also the length that scales rotation in the condition "
        "number)."));
    s.add(number("motion.base_pair_half_deg", 20.0, 1.0, 55.0, "Base anchors at 120k +/- this angle."));
    s.add(number("motion.platform_pair_half_deg", 15.0, 1.0, 55.0,
                 "Platform anchors at 60 + 120k +/- this angle."));
    s.add(number("motion.home_height_mm", 150.0, 10.0, 1000.0,
                 "Platform centre below the base centre at home."));
    s.add({.key = "motion.ups.min_length_mm",
           .type = ValueType::Number,
           .defaultValue = nullptr,
           .min = 1.0,
           .max = 2000.0,
           .nullable = true,
           .description = "Shortest 6-UPS leg; null: the home length minus 55 mm."});
    s.add({.key = "motion.ups.max_length_mm",
           .type = ValueType::Number,
           .defaultValue = nullptr,
           .min = 1.0,
           .max = 2000.0,
           .nullable = true,
           .description = "Longest 6-UPS leg; null: the home length plus 55 mm."});
    s.add(number("motion.rus.crank_mm", 60.0, 1.0, 500.0, "6-RUS crank length."));
    s.add(number("motion.rus.rod_mm", 160.0, 1.0, 1000.0, "6-RUS rod length."));
    s.add(number("motion.rus.min_deg", -110.0, -180.0, 180.0,
                 "6-RUS crank angle range, lower end (0: radial)."));
    s.add(number("motion.rus.max_deg", 40.0, -180.0, 180.0, "6-RUS crank angle range, upper end."));
    s.add({.key = "motion.tool",
           .type = ValueType::String,
           .defaultValue = "0,0,-60,180,0,0",
           .accepts = [](std::string_view text) { return parseSixNumbers(text).has_value(); },
           .acceptsHelp = "x,y,z,rx,ry,rz in mm and degrees",
           .description =
               "The tool transform T_platform_probe: the probe tip in the platform frame, rotation "
               "Rx Ry Rz."});
    s.add(number("motion.max_condition", 60.0, 2.0, 1e6,
                 "Singularity limit: the largest Jacobian condition number a setpoint may have."));
}

void addSafetyKeys(Schema& s) {
    // The upper bounds here only keep values sane; the ceilings in engine/motion/limits.hpp are checked when
    // the limiter is built and name the key.
    s.add(number("safety.workspace_mm", 25.0, 0.1, 1000.0,
                 "Workspace box half-size about the home probe position, "
                 "each base axis."));
    s.add(number("safety.cone_deg", 20.0, 0.1, 180.0,
                 "Largest probe rotation away from the home orientation."));
    s.add(number("safety.speed_mm_s", 50.0, 0.01, 1e6, "Probe tip speed limit."));
    s.add(number("safety.accel_mm_s2", 500.0, 0.01, 1e9, "Probe tip acceleration limit."));
    s.add(number("safety.jerk_mm_s3", 20000.0, 0.01, 1e12, "Probe tip jerk limit."));
    s.add(number("safety.angular_speed_deg_s", 30.0, 0.01, 1e6, "Probe rotation speed limit."));
    s.add(number("safety.angular_accel_deg_s2", 300.0, 0.01, 1e9, "Probe angular acceleration limit."));
    s.add(number("safety.angular_jerk_deg_s3", 12000.0, 0.01, 1e12, "Probe angular jerk limit."));
    s.add(number("safety.max_indentation_mm", 10.0, 0.01, 1000.0,
                 "Deepest probe position below first skin contact."));
    s.add(number("safety.max_force_n", 12.0, 0.01, 1000.0,
                 "Contact force above which only motion out of the skin is allowed."));
    s.add(number("safety.max_cycle_gap_ms", 20.0, 0.1, 10000.0,
                 "Longest time between two commands; longer means a stale clock and no motion."));
}

}  // namespace

const Schema& Schema::builtin() {
    static const Schema schema = [] {
        Schema s;
        using T = ValueType;
        s.add({.key = "log.level",
               .type = T::Choice,
               .defaultValue = "info",
               .choices = {"trace", "debug", "info", "warn", "error"},
               .description = "Lowest level logged at all, and written to the session log file."});
        s.add({.key = "log.stderr_level",
               .type = T::Choice,
               .defaultValue = "warn",
               .choices = {"trace", "debug", "info", "warn", "error"},
               .description = "Lowest level also written to stderr (never below log.level)."});
        s.add({.key = "log.file_max_kib",
               .type = T::Integer,
               .defaultValue = 4096,
               .min = 16,
               .max = 1048576,
               .description = "Size at which the session log file is rotated, in KiB."});
        s.add({.key = "log.file_count",
               .type = T::Integer,
               .defaultValue = 5,
               .min = 1,
               .max = 100,
               .description = "Rotated session log files kept (sonopilot.log.1 ... .N)."});
        s.add({.key = "devices.ultrasound.source",
               .type = T::Choice,
               .defaultValue = "sim",
               .choices = {"sim", "folder"},
               .description =
                   "B-mode frame source. sim: the virtual patient of devices.ultrasound.subject; folder: "
                   "replay the images of devices.ultrasound.folder."});
        s.add({.key = "devices.ultrasound.subject",
               .type = T::String,
               .defaultValue = "",
               .description = "Subject or cohort file of the virtual patient (its first subject); empty: the "
                              "built-in default subject."});
        s.add({.key = "devices.ultrasound.folder",
               .type = T::String,
               .defaultValue = "",
               .description =
                   "Folder of PNG/JPEG/BMP/TIFF frames replayed in name order (empty: not configured)."});
        s.add({.key = "devices.ultrasound.loop",
               .type = T::Bool,
               .defaultValue = false,
               .description = "Restart the folder replay from the first frame after the last."});
        s.add({.key = "devices.robot.backend",
               .type = T::Choice,
               .defaultValue = "canopen-sim",
               .choices = {"canopen-sim", "socketcan", "sim"},
               .description =
                   "Robot drives. canopen-sim: the whole CANopen path (master, frames over an in-process "
                   "link, six simulated CiA 402 drives); socketcan: CANopen drives on the SocketCAN "
                   "interface devices.robot.can_interface; sim: the same simulated drives without a "
                   "bus, for fast headless runs."});
        s.add({.key = "devices.robot.can_interface",
               .type = T::String,
               .defaultValue = "can0",
               .description = "SocketCAN network interface of the drives."});
        s.add({.key = "devices.robot.first_node",
               .type = T::Integer,
               .defaultValue = 1,
               .min = 1,
               .max = 122,
               .description =
                   "CANopen node-id of the first drive; the six drives are this and the five after."});
        s.add({.key = "devices.robot.counts_per_unit",
               .type = T::Number,
               .defaultValue = 10000.0,
               .min = 1.0,
               .max = 1e9,
               .description = "Encoder counts per mm of a 6-UPS leg or per rad of a 6-RUS crank."});
        s.add({.key = "devices.robot.drive_heartbeat_ms",
               .type = T::Integer,
               .defaultValue = 20,
               .min = 1,
               .max = 1000,
               .description = "Heartbeat period the master sets in each drive (0x1017)."});
        s.add({.key = "devices.robot.heartbeat_timeout_ms",
               .type = T::Integer,
               .defaultValue = 100,
               .min = 2,
               .max = 200,
               .description =
                   "Master's heartbeat consumer time per drive: a drive silent this long is lost and "
                   "all axes quick-stop. Armed at enable, so a drive that never speaks blocks enabling."});
        s.add({.key = "devices.robot.sdo_timeout_ms",
               .type = T::Integer,
               .defaultValue = 50,
               .min = 1,
               .max = 10000,
               .description = "Time an SDO request waits for its reply."});
        s.add({.key = "devices.robot.bus_off_restart_ms",
               .type = T::Integer,
               .defaultValue = 0,
               .min = 0,
               .max = 600000,
               .description =
                   "Restart the CAN controller this long after bus-off (logged); 0: only the operator "
                   "restarts it. Either way the robot stays disabled until enabled again."});
        s.add({.key = "devices.joystick.backend",
               .type = T::Choice,
               .defaultValue = "sdl",
               .choices = {"sdl"},
               .description = "Operator joystick. sdl: SDL2 game controller or joystick."});
        s.add({.key = "devices.joystick.index",
               .type = T::Integer,
               .defaultValue = 0,
               .min = 0,
               .max = 15,
               .description = "Which connected joystick to use, in SDL's enumeration order."});
        addMotionKeys(s);
        addSafetyKeys(s);
        addSequenceKeys(s);
        s.add({.key = "control.rate_hz",
               .type = T::Number,
               .defaultValue = 200.0,
               .min = 50.0,
               .max = 1000.0,
               .description = "Control loop rate (the seed robot's 5 ms cycle)."});
        s.add({.key = "control.max_missed_cycles",
               .type = T::Integer,
               .defaultValue = 4,
               .min = 1,
               .max = 100,
               .description = "Consecutive missed control deadlines tolerated; one more is a quick stop."});
        s.add({.key = "control.realtime_priority",
               .type = T::Bool,
               .defaultValue = true,
               .description = "Run the control thread at SCHED_FIFO with locked memory where permitted."});
        s.add({.key = "devices.joystick.deadband",
               .type = T::Number,
               .defaultValue = 0.1,
               .min = 0.0,
               .max = 0.9,
               .description = "Joystick axis deadband, as a fraction of full travel; beyond it the travel is "
                              "rescaled from zero."});
        s.add({.key = "devices.joystick.max_speed_mm_s",
               .type = T::Number,
               .defaultValue = 10.0,
               .min = 0.1,
               .max = 50.0,
               .description = "Probe speed at full joystick travel."});
        s.add({.key = "devices.joystick.max_angular_deg_s",
               .type = T::Number,
               .defaultValue = 10.0,
               .min = 0.1,
               .max = 30.0,
               .description = "Probe rotation speed at full joystick travel."});
        s.add({.key = "devices.joystick.deadman_button",
               .type = T::Integer,
               .defaultValue = 0,
               .min = 0,
               .max = 31,
               .description =
                   "Dead-man button of a plain joystick, held for any motion (a game controller uses "
                   "A)."});
        s.add({.key = "ultrasound.roi",
               .type = T::String,
               .defaultValue = "auto",
               .accepts = isRoiText,
               .acceptsHelp = "auto, or x,y,w,h in frame pixels",
               .description = "B-mode image area inside the captured frame: found in each frame, or fixed."});
        s.add({.key = "ultrasound.spacing_mm",
               .type = T::Number,
               .defaultValue = nullptr,
               .min = 0.001,
               .max = 5.0,
               .nullable = true,
               .description =
                   "Pixel spacing of the B-mode image in mm per pixel; null: unknown, mm results are null."});
        s.add({.key = "ultrasound.auto_gain",
               .type = T::Bool,
               .defaultValue = true,
               .description =
                   "Set the scanner's gain and TGC once the probe is on the skin, where the source "
                   "takes them (the virtual scanner does; a frame grabber or replay does not)."});
        s.add(number("ultrasound.auto_gain_target_grey", 60.0, 10.0, 200.0,
                     "Auto gain: grey level of the tissue's 80th percentile at every depth."));
        s.add(number("ultrasound.auto_gain_tolerance_db", 6.0, 0.5, 20.0,
                     "Auto gain: how far from the target either depth may stay untouched (the preset is "
                     "the sonographer's, changed only where the image is clearly too dark or too bright)."));
        s.add(integer(
            "ultrasound.auto_gain_settle_frames", 4, 0, 50,
            "Auto gain: frames of each touch of the skin it does not measure (the face settling in)."));
        s.add(integer("ultrasound.auto_gain_average_frames", 3, 1, 20,
                      "Auto gain: frames whose tissue levels are averaged for each step."));
        s.add(number("ultrasound.auto_gain_max_lift_db", 20.0, 0.0, 40.0,
                     "Auto gain: most gain it adds or takes at any depth, over the scanner's preset (more "
                     "lifts the receiver's noise into the lumen)."));
        s.add({.key = "ultrasound.auto_frequency",
               .type = T::Bool,
               .defaultValue = true,
               .description = "Auto gain: where the tissue at the artery's depths stays at the receiver's "
                              "noise, step the transmit frequency down (a penetration preset), where the "
                              "source offers frequencies (the virtual scanner does)."});
        s.add(number("ultrasound.auto_frequency_noise_margin_db", 4.0, 0.0, 20.0,
                     "Auto frequency: the band where the CCA lies (30-70% of the depth) counts as noise "
                     "while it lies less than this above the noise's level there."));
        s.add(number("ultrasound.auto_frequency_deep_margin_db", 3.0, 0.0, 20.0,
                     "Auto frequency: when a search angle found no artery and the image goes deeper, one "
                     "frequency down where the lower band (55-90% of the depth) lay less than this above the "
                     "noise (0: never)."));
        return s;
    }();
    return schema;
}

}  // namespace sonopilot::config
