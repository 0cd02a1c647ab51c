#!/usr/bin/env bash
# Installs what is missing, builds with a CMake preset (default: dev, warnings as errors) and runs the test suite
# through ctest under xvfb-run. With `asan`, it builds and runs the engine tests under AddressSanitizer and
# UndefinedBehaviorSanitizer.
set -euo pipefail
cd "$(dirname "$0")/.."
preset=${1:-dev}

bash scripts/install-deps.sh
cmake --preset "$preset"
if [[ $preset == asan ]]; then
  cmake --build --preset asan --target engine-tests
else
  cmake --build --preset "$preset"
  cmake --build --preset "$preset" --target format-check
fi
xvfb-run -a -s "-screen 0 1280x1024x24" ctest --preset "$preset" -j "$(nproc)"
