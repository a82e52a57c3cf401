#!/usr/bin/env bash
# Installs the Debian 12 packages crvios needs, when any is missing, then
# configures and builds the project into build/ (or $CRVIOS_BUILD_DIR).
# Idempotent: a second run installs nothing and rebuilds only what changed.
#
#   scripts/setup.sh [extra cmake args...]
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)

packages=(build-essential cmake ninja-build pkg-config
  libeigen3-dev libopencv-dev libceres-dev libsuitesparse-dev
  libboost-dev libboost-filesystem-dev nlohmann-json3-dev doctest-dev
  libcli11-dev libyaml-cpp-dev ccache python3 python3-numpy python3-matplotlib python3-jsonschema stress-ng
  parallel)  # GNU parallel: scripts/crvios_sweep.py and its test (Slurm: scripts/sweep/README.md)

# scripts/test.sh adds the sanitizer build's compiler.
read -r -a extra_packages <<< "${CRVIOS_EXTRA_PACKAGES:-}"
packages+=("${extra_packages[@]}")

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  echo "crvios setup: installing ${missing[*]}"
  sudo_cmd=()
  [ "$(id -u)" -eq 0 ] || sudo_cmd=(sudo)
  "${sudo_cmd[@]}" apt-get update -qq
  DEBIAN_FRONTEND=noninteractive "${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

build="${CRVIOS_BUILD_DIR:-$root/build}"
generator=()
[ -f "$build/CMakeCache.txt" ] || generator=(-G Ninja)
# With ccache, a second clone on the same machine (CI after a developer's
# session) or a branch switch recompiles only what changed: paths are hashed
# relative to the source tree, so clones in other folders share the cache.
# On a new machine the cache is cold and this costs nothing measurable.
launcher=()
if command -v ccache > /dev/null; then
  export CCACHE_BASEDIR="$root" CCACHE_NOHASHDIR=1
  launcher=(-DCMAKE_C_COMPILER_LAUNCHER=ccache -DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
fi
cmake -S "$root" -B "$build" "${generator[@]}" "${launcher[@]}" -DCMAKE_BUILD_TYPE=RelWithDebInfo "$@" >/dev/null
cmake --build "$build" -j "$(nproc)"
