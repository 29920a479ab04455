#!/usr/bin/env bash
# Installs the Debian 12 packages prtbake needs (python3 for a test that patches an EXR header),
# only those missing, then configures and builds
# in Release into build/. Sourced by demo.sh and test.sh.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
packages=(cmake ninja-build ccache g++ libembree-dev libcgal-dev libglm-dev libdraco-dev draco
  libopenexr-dev libimath-dev openexr libtbb-dev libcli11-dev nlohmann-json3-dev libzstd-dev
  libgtest-dev libbenchmark-dev libpng-dev pkg-config clang libclang-rt-14-dev libeigen3-dev libstb-dev python3
  libopenmpi-dev openmpi-bin)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
# Node.js and npm run the glTF validator in the tests. A machine may have them from elsewhere
# (e.g. NodeSource's nodejs, which conflicts with Debian's npm), so look for the commands.
command -v node >/dev/null && command -v npm >/dev/null || missing+=(nodejs npm)
# test.sh adds what only the tests need (a browser for the viewer's page).
for p in ${test_packages[@]+"${test_packages[@]}"}; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  echo "installing: ${missing[*]}" >&2
  sudo=""
  [ "$(id -u)" -eq 0 ] || sudo="sudo"
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}" >&2
fi
# The web viewer's packages (tools/viewer: three, draco3d, puppeteer-core), exactly as locked.
viewer="$root/tools/viewer"
if [ ! -f "$viewer/node_modules/.package-lock.json" ] || [ "$viewer/package-lock.json" -nt "$viewer/node_modules/.package-lock.json" ]; then
  echo "installing the viewer's npm packages" >&2
  npm ci --prefix "$viewer" --no-audit --no-fund --loglevel=error >&2
fi
generator=()
command -v ninja >/dev/null && generator=(-G Ninja)
if [ ! -f "$root/build/CMakeCache.txt" ]; then
  cmake -S "$root" -B "$root/build" "${generator[@]}" -DCMAKE_BUILD_TYPE=Release >&2
fi
cmake --build "$root/build" --parallel "$(nproc)" >&2
