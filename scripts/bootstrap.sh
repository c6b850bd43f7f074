#!/usr/bin/env bash
# One command from a fresh Debian 12 machine to results:
#   scripts/bootstrap.sh demo   install what is missing, build, run the main job (plots in out/)
#   scripts/bootstrap.sh test   install what is missing, build, run the whole test suite
#   scripts/bootstrap.sh build  install what is missing and build
# Environment: BUILD_DIR (default build), JOBS (default nproc), CMAKE_ARGS (extra options).
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$here"
what="${1:-demo}"
build_dir="${BUILD_DIR:-build}"
jobs="${JOBS:-$(nproc)}"

# Debian packages the build, the tests and the plots need.
packages=(
  build-essential cmake pkg-config ccache git
  libeigen3-dev libboost-dev liblua5.4-dev libreadline-dev liburdfdom-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  liblcm-dev liblcm-java liblcm-bin libglib2.0-dev default-jdk-headless openjdk-17-jre libjchart2d-java
  graphviz python3-matplotlib xvfb xauth imagemagick xdotool iproute2
)

install_missing() {
  local missing=()
  for p in "${packages[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
  done
  [ ${#missing[@]} -eq 0 ] && return 0
  echo "== installing: ${missing[*]}"
  local sudo=""
  if [ "$(id -u)" -ne 0 ]; then
    command -v sudo > /dev/null || { echo "run as root, or install sudo, to install: ${missing[*]}" >&2; exit 1; }
    sudo="sudo"
  fi
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}"
}

# ccache keyed on paths relative to the checkout, so a fresh clone (CI) reuses the cache
# of earlier builds of the same sources.
export CCACHE_BASEDIR="$here" CCACHE_NOHASHDIR=true

build() {
  echo "== configuring and building in $build_dir ($jobs jobs)"
  # shellcheck disable=SC2086
  cmake -S . -B "$build_dir" -DCMAKE_BUILD_TYPE=Release ${CMAKE_ARGS:-} > "$build_dir.configure.log" 2>&1 \
    || { cat "$build_dir.configure.log"; exit 1; }
  cmake --build "$build_dir" -j "$jobs"
}

case "$what" in
  demo)
    install_missing
    build
    echo "== running the main job"
    "$build_dir/bin/sotvsa" scripts/main.lua
    ;;
  test)
    install_missing
    build
    echo "== running the test suite"
    ctest --test-dir "$build_dir" --output-on-failure -j "$jobs" --timeout 600
    ;;
  build)
    install_missing
    build
    ;;
  *)
    echo "usage: $0 demo|test|build" >&2
    exit 2
    ;;
esac
