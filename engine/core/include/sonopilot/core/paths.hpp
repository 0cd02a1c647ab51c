#pragma once
// Per-user directories, following the XDG base directory specification.

#include <filesystem>

namespace sonopilot {

/// Where session logs and other state go: $XDG_STATE_HOME/sonopilot, else $HOME/.local/state/sonopilot, else
/// ./sonopilot-state when neither variable is set.
[[nodiscard]] std::filesystem::path stateDirectory();

}  // namespace sonopilot
