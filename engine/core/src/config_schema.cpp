// The schema of Sonopilot's configuration. docs/configuration.md documents these keys; a unit test checks
// that the document and this table agree. Add a key here only together with the code that reads it.

#include "sonopilot/core/config.hpp"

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
               .defaultValue = "socketcan",
               .choices = {"socketcan"},
               .description = "Robot drive bus. socketcan: CANopen drives on a raw SocketCAN interface."});
        s.add({.key = "devices.robot.can_interface",
               .type = T::String,
               .defaultValue = "can0",
               .description = "SocketCAN network interface of the drives."});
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
        return s;
    }();
    return schema;
}

}  // namespace sonopilot::config
