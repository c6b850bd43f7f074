#!/bin/sh
# The jump on 30 VSAs with its landing compliance, on its rate groups, its fast tick bounded
# (max_passes=2, as live), gives the same traces bit for bit run as fast as possible and
# paced with the groups inline and the MPC bank shared with a helper thread (always), and paced with the groups on their threads (when
# that run had no overrun: on this VM it seldom has, it says "reproducible: false" and
# there is nothing to compare); and its ticks take no page fault.
#   jump_live_identical.sh <sotvsa> <scratch dir>
set -eu
sotvsa="$1"; dir="$2"
rm -rf "$dir"; mkdir -p "$dir/fast" "$dir/paced"
"$sotvsa" scripts/wholebody/jump.lua "$dir/fast" actuators=vsa compliance max_passes=2 > "$dir/fast.log" 2>&1 \
  || { cat "$dir/fast.log"; exit 1; }
# Paced with the groups inline: never late, so always compared (the pacing, and a helper
# thread taking some of the bank's lane groups in some ticks: who solves which must not matter).
mkdir -p "$dir/paced_inline"
"$sotvsa" scripts/wholebody/jump.lua "$dir/paced_inline" actuators=vsa compliance live=1 max_passes=2 threads=0 helpers=1 \
  > "$dir/paced_inline.log" 2>&1 || { cat "$dir/paced_inline.log"; exit 1; }
grep -q "^reproducible: true" "$dir/paced_inline.log" || { cat "$dir/paced_inline.log"; echo "inline groups were late"; exit 1; }
for f in jump.csv jump_force.csv; do
  cmp "$dir/fast/$f" "$dir/paced_inline/$f" || { echo "fast and paced (groups inline) $f differ"; exit 1; }
done
grep -q "helpers did" "$dir/paced_inline.log" || { cat "$dir/paced_inline.log"; echo "no work was shared"; exit 1; }
echo "fast and paced (groups inline, a helper) jump traces are identical"
# Paced with the groups on their threads: compared when it had no overrun.
paced_status=0
"$sotvsa" scripts/wholebody/jump.lua "$dir/paced" actuators=vsa compliance live=1 max_passes=2 > "$dir/paced.log" 2>&1 || paced_status=$?
cat "$dir/paced.log"
grep -q "^reproducible: " "$dir/paced.log" || { echo "the paced run printed no reproducibility line"; exit 1; }
# Memory locked (root), its stack touched before the first tick: no page fault in a tick,
# late or not (whatever else the machine runs).
if ! grep -q "cannot lock the process's memory" "$dir/paced.log"; then
  grep -q "in its ticks: 0)" "$dir/paced.log" || { echo "page faults in the paced run's ticks"; exit 1; }
fi
if grep -q "^reproducible: true" "$dir/paced.log"; then
  [ "$paced_status" -eq 0 ] || { echo "the paced run failed (status $paced_status) without being late"; exit 1; }
  for f in jump.csv jump_force.csv; do
    cmp "$dir/fast/$f" "$dir/paced/$f" || { echo "fast and paced $f differ"; exit 1; }
  done
  echo "fast and paced jump traces are identical"
else
  echo "the paced run had overruns (loaded machine): not compared"
fi
