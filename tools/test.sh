#!/usr/bin/env bash
# Builds everything in Release and runs the whole test suite.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
test_packages=(chromium)
source "$root/tools/deps.sh"
cd "$root/build"
ctest --output-on-failure --parallel "$(nproc)" --timeout 600
