#!/usr/bin/env bash
# Installs the Debian 12 packages ecoflight needs (only the missing ones), then configures and
# builds into ./build. Sourced by run.sh and test.sh; safe to run on its own.
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
BUILD_DIR=${ECOFLIGHT_BUILD_DIR:-$ROOT/build}

PACKAGES=(
  gcc g++ cmake ninja-build pkg-config git
  libeigen3-dev libspdlog-dev libfmt-dev libyaml-cpp-dev libcli11-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  libfastrtps-dev libfastcdr-dev fastddsgen fastdds-tools
  coinor-libipopt-dev libsundials-dev
  cyclonedds-dev cyclonedds-tools
  procps python3-matplotlib
  nlohmann-json3-dev  # JSON: the Foxglove bridge and the subscriber tools' tests (docs/tooling.md)
  libboost-dev        # Boost.Beast (header-only): the Foxglove bridge's WebSocket and HTTP server
)

"$ROOT/scripts/apt-install.sh" "the build" "${PACKAGES[@]}"

if [ ! -f "$BUILD_DIR/CMakeCache.txt" ]; then
  cmake -S "$ROOT" -B "$BUILD_DIR" -G Ninja -DCMAKE_BUILD_TYPE=Release >&2
fi
cmake --build "$BUILD_DIR" --parallel "$(nproc)" >&2
