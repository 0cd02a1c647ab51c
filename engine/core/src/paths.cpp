#include "sonopilot/core/paths.hpp"

#include <cstdlib>

namespace sonopilot {

std::filesystem::path stateDirectory() {
    if (const char* xdg = std::getenv("XDG_STATE_HOME"); xdg != nullptr && *xdg != '\0') {
        return std::filesystem::path(xdg) / "sonopilot";
    }
    if (const char* home = std::getenv("HOME"); home != nullptr && *home != '\0') {
        return std::filesystem::path(home) / ".local" / "state" / "sonopilot";
    }
    return std::filesystem::current_path() / "sonopilot-state";
}

}  // namespace sonopilot
