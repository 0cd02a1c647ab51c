#!/usr/bin/env bash
# Installs what is missing, builds the release preset and runs the main job on the default set-up: the version,
# the self-check in which every device backend reports its status, then the autonomous probe sequence,
# headless, on a small default cohort of virtual patients.
set -euo pipefail
cd "$(dirname "$0")/.."

bash scripts/install-deps.sh
cmake --preset release
cmake --build --preset release
build/release/app/sonopilot --version
build/release/app/sonopilot selfcheck
build/release/app/sonopilot scan --headless --count 5
