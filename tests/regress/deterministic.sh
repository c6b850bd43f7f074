#!/usr/bin/env bash
# Runs three scenarios twice each and requires bit-identical traces and figures: the
# single-actuator pulse train (scalar MPCs), the balance with the compliance stage
# (robot dynamics, SOT, compliance, the lockstep MPC bank, the simulator) and the jump
# on VSAs with landing compliance (contacts made and broken, the phases' switches).
#   deterministic.sh <sotvsa> <scratch_dir>
set -euo pipefail
sotvsa="$1"
dir="$2"
rm -rf "$dir"
mkdir -p "$dir"
run() {  # run <tag> <script> <args...>: into $dir/<tag>
  local tag="$1"; shift
  local script="$1"; shift
  "$sotvsa" "$script" "$dir/$tag" "$@" > "$dir/$tag.log" 2>&1 || { cat "$dir/$tag.log"; exit 1; }
}
# The wall-clock figures aside: timing rows of a metrics file, *solve_us columns of a trace.
results_only() {
  case "$1" in
    *.metrics.csv) grep -v ',timing,' "$1" ;;
    *) awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) keep[i] = ($i !~ /solve_us/) }
                { line = ""; for (i = 1; i <= NF; i++) if (keep[i]) line = line (line == "" ? "" : ",") $i; print line }' "$1" ;;
  esac
}
same() {  # same <file>: identical in both runs
  local a="$dir/first/$1.results" b="$dir/second/$1.results"
  results_only "$dir/first/$1" > "$a"
  results_only "$dir/second/$1" > "$b"
  if ! cmp -s "$a" "$b"; then
    echo "FAIL: $1 differs between two identical runs:"; cmp "$a" "$b" || true; exit 1
  fi
  echo "ok: $1 identical ($(wc -l < "$a") lines)"
}
for tag in first second; do
  run "$tag" scripts/vsa/single_actuator.lua A2
  run "$tag" scripts/wholebody/balance.lua 0.5 40 compliance
  run "$tag" scripts/wholebody/jump.lua actuators=vsa compliance
done
same vsa_A2.csv
same vsa_A2.metrics.csv
same balance.csv
same balance.metrics.csv
same jump.csv
same jump_force.csv
same jump.metrics.csv
