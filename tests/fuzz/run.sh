#!/usr/bin/env bash
# usage: tests/fuzz/run.sh <folder of fuzz programs> [seconds per target]
# Runs each libFuzzer target for a bounded time on a copy of its committed seed corpus
# (new inputs go to <folder>/corpus/<target>, not into the repository), and prints the
# executions and coverage each reached. A crash leaves its input in <folder>/crashes/ and
# makes the script exit non-zero: replay it with `<target> <file>`, then add it to the
# target's regression test.
set -uo pipefail
bin="$1"; seconds="${2:-60}"
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
mkdir -p "$bin/crashes"
declare -A max_len=([fuzz_lcm_messages]=4096 [fuzz_urdf]=16384 [fuzz_lua_values]=2048)
status=0
summary=()
for target in fuzz_lcm_messages fuzz_urdf fuzz_lua_values; do
  [ -x "$bin/$target" ] || { echo "== $target: not built, skipped"; continue; }
  work="$bin/corpus/$target"
  mkdir -p "$work"
  cp -n "$here/corpus/$target"/* "$work"/ 2>/dev/null || true
  echo "== $target for ${seconds} s"
  log="$bin/$target.log"
  # -rss_limit_mb: a memory bomb is a finding; LSan off: each input's leaks are not.
  ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=0}" "$bin/$target" "$work" -max_total_time="$seconds" \
    -max_len="${max_len[$target]}" -rss_limit_mb=2048 -timeout=10 -print_final_stats=1 \
    -artifact_prefix="$bin/crashes/$target-" > "$log" 2>&1
  rc=$?
  execs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$')
  last=$(grep -E '^#[0-9]+' "$log" | tail -1)
  cov=$(echo "$last" | grep -o 'cov: [0-9]*' | grep -o '[0-9]*')
  ft=$(echo "$last" | grep -o 'ft: [0-9]*' | grep -o '[0-9]*')
  corp=$(echo "$last" | grep -o 'corp: [0-9]*' | grep -o '[0-9]*')
  line="$target: ${execs:-?} executions in ${seconds} s, coverage ${cov:-?} edges, ${ft:-?} features, corpus ${corp:-?}"
  if [ $rc -ne 0 ]; then
    line="$line: FOUND A CRASH (exit $rc), see $log and $bin/crashes/"
    grep -E 'ERROR|SUMMARY|fuzz_[a-z_]+:' "$log" | head -5
    status=1
  fi
  summary+=("$line")
done
echo "== fuzz summary"
printf '%s\n' "${summary[@]}"
exit $status
