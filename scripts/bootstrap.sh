#!/usr/bin/env bash
# One command from a fresh Debian 12 machine to results:
#   scripts/bootstrap.sh demo   install what is missing, build, run the main job (plots in out/)
#   scripts/bootstrap.sh test   install what is missing, build, run the whole test suite
#   scripts/bootstrap.sh build  install what is missing and build
#   scripts/bootstrap.sh sanitize [quick]  the whole suite under ASan+UBSan (build-asan),
#                               then the threaded parts (kernel, LCM, shell) under TSan
#                               (build-tsan); quick: the threaded parts under ASan+UBSan
#                               only (build-asan-quick, what CI runs)
#   scripts/bootstrap.sh fuzz [seconds]  build the libFuzzer targets (build-fuzz, clang) and
#                               run each for that long (default 60) on its corpus
# Environment: BUILD_DIR (default build), JOBS (default nproc), CMAKE_ARGS (extra options);
# ASAN_BUILD_DIR, TSAN_BUILD_DIR, FUZZ_BUILD_DIR.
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
# Only for `fuzz`: libFuzzer is clang's (its runtime is in libclang-rt-14-dev). The
# sanitizer runtimes `sanitize` uses come with g++ (build-essential).
fuzz_packages=(clang-14 libclang-rt-14-dev)

install_missing() {
  local missing=()
  for p in "${packages[@]}" "$@"; do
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

# configure_and_build <dir> <cmake options...> [-- targets...]
configure_and_build() {
  local dir="$1"; shift
  local options=() targets=()
  while [ $# -gt 0 ] && [ "$1" != "--" ]; do options+=("$1"); shift; done
  [ $# -gt 0 ] && shift && targets=("$@")
  echo "== configuring and building in $dir ($jobs jobs)"
  # shellcheck disable=SC2086
  # the configure log inside the build folder: nothing written into the checkout's root
  mkdir -p "$dir"
  cmake -S . -B "$dir" "${options[@]}" ${CMAKE_ARGS:-} > "$dir/configure.log" 2>&1 \
    || { cat "$dir/configure.log"; exit 1; }
  if [ ${#targets[@]} -eq 0 ]; then
    cmake --build "$dir" -j "$jobs"
  else
    cmake --build "$dir" -j "$jobs" --target "${targets[@]}"
  fi
}

build() {
  configure_and_build "$build_dir" -DCMAKE_BUILD_TYPE=Release
}

# The build of the threaded parts only: the kernel (tracer writer, background runs, paced
# scheduler), LCM (receive, writer and player threads) and the shell, with std, the only
# entity family their tests load.
threaded_parts=(-DSOTVSA_ENTITY_FAMILIES=std
  "-DSOTVSA_SKIP_TEST_MODULES=package;std;plugins;dynamics;vsa;tasks;sot;compliance;simulation;scenarios;fuzz")
# Under TSan (5-15 times slower) a run paced at 10 kHz cannot keep its pace, so the test
# that checks the measured rate of one (lcm.RoundTrip.GraphStatusOfARealTimeRunDecodes,
# > 2 kHz) is left to the plain and ASan runs; it is about speed, not about threads.
# The shell's two Ctrl-C-at-the-prompt tests are left out too: the shell takes SIGINT only
# inside pselect(), which GCC 12's libtsan does not intercept, so TSan defers the signal
# to a point where the shell blocks it and never delivers it (the Ctrl-C is lost, in the
# TSan build only); the plain and ASan runs test them.
threaded_tests=(-L '^(kernel|lcm|shell|support)$'
  -E 'TwoProcess|lcm_spy|GraphStatusOfARealTimeRun|Shell.CompletionOffersOnlyNamesThatWorkAndThePlugins|Shell.CtrlCAtThePrompt')
# CI's ASan+UBSan run: the same parts, with the out-of-tree plugin (the Eigen check across
# the plugin boundary) and the fuzz corpus replays of the LCM and Lua targets.
quick_parts=(-DSOTVSA_ENTITY_FAMILIES=std
  "-DSOTVSA_SKIP_TEST_MODULES=std;plugins;dynamics;vsa;tasks;sot;compliance;simulation;scenarios")
quick_tests=(-L '^(kernel|lcm|shell|support|package|fuzz)$' -E 'TwoProcess|lcm_spy')

# sanitized_run <label> <build dir> <sanitizers> <options array> <tests array>: builds the
# tree with the sanitizers and those CMake options, runs the tests the ctest arguments
# select, prints how long each took; its status is ctest's.
sanitized_run() {
  local label="$1" dir="$2" sanitizers="$3" t0 t1 t2 rc=0
  local -n run_options="$4" run_tests="$5"
  t0=$(date +%s)
  configure_and_build "$dir" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DSOTVSA_SANITIZE="$sanitizers" \
    -DSOTVSA_BUILD_BENCHMARKS=OFF "${run_options[@]}"
  t1=$(date +%s)
  echo "== $label: tests"
  ctest --test-dir "$dir" --output-on-failure -j "$jobs" --timeout 1800 "${run_tests[@]}" || rc=$?
  t2=$(date +%s)
  echo "== sanitize: $label build $((t1 - t0)) s, tests $((t2 - t1)) s$([ $rc -eq 0 ] || echo ', FAILED')"
  return $rc
}

# sanitize [all|quick]: all = the whole suite under ASan+UBSan, then the threaded parts
# under TSan; quick (CI) = the threaded parts (and the package and fuzz-replay tests) under
# ASan+UBSan. The multicast tests
# (network namespaces, lcm-spy under Xvfb) are left to the plain and full ASan runs.
sanitize() {
  local scope="${1:-all}" asan_dir="${ASAN_BUILD_DIR:-build-asan}" tsan_dir="${TSAN_BUILD_DIR:-build-tsan}"
  local asan_scope=() asan_tests=() asan_rc=0 tsan_rc=0
  # A report fails the test (UB stops the program, -fno-sanitize-recover; ASan, LSan and
  # TSan exit non-zero), with a stack to read.
  export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1}"
  export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1}"
  export TSAN_OPTIONS="${TSAN_OPTIONS:-second_deadlock_stack=1}"
  case "$scope" in
    all) ;;
    quick) asan_dir="${ASAN_BUILD_DIR:-build-asan-quick}"; asan_scope=("${quick_parts[@]}"); asan_tests=("${quick_tests[@]}") ;;
    *) echo "usage: $0 sanitize [all|quick]" >&2; exit 2 ;;
  esac
  # A failure here still runs TSan (the long run reports both); the status says either.
  sanitized_run "ASan+UBSan ($scope)" "$asan_dir" address,undefined asan_scope asan_tests || asan_rc=$?
  [ "$scope" = quick ] && return $asan_rc
  sanitized_run "TSan (kernel, LCM and shell)" "$tsan_dir" thread threaded_parts threaded_tests || tsan_rc=$?
  [ $asan_rc -eq 0 ] && [ $tsan_rc -eq 0 ]
}

fuzz() {
  local fuzz_dir="${FUZZ_BUILD_DIR:-build-fuzz}" seconds="${1:-60}"
  configure_and_build "$fuzz_dir" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER=clang++-14 \
    -DSOTVSA_FUZZ=ON -DSOTVSA_BUILD_TESTS=OFF -DSOTVSA_BUILD_BENCHMARKS=OFF "-DSOTVSA_ENTITY_FAMILIES=std;dynamics" \
    -- sotvsa_fuzz_targets
  "$here/tests/fuzz/run.sh" "$fuzz_dir/fuzz" "$seconds"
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
  sanitize)
    install_missing
    sanitize "${2:-all}"
    ;;
  fuzz)
    install_missing "${fuzz_packages[@]}"
    fuzz "${2:-60}"
    ;;
  *)
    echo "usage: $0 demo|test|build|sanitize|fuzz [seconds]" >&2
    exit 2
    ;;
esac
