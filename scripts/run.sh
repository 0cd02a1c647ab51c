#!/usr/bin/env bash
# Installs what is missing, builds the release preset and runs the main job on the default set-up: the version,
# then the self-check in which every device backend reports its status.
set -euo pipefail
cd "$(dirname "$0")/.."

bash scripts/install-deps.sh
cmake --preset release
cmake --build --preset release
build/release/app/sonopilot --version
build/release/app/sonopilot selfcheck
