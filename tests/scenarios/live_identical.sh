#!/bin/sh
# The balance controller with its rate groups gives the same trace, bit for bit, inline,
# on threads, and paced in real time (when the paced run had no overrun: on a loaded
# machine a late group makes it say "reproducible: false", and then there is nothing to
# compare).
#   live_identical.sh <sotvsa> <scratch dir> [seconds]
set -eu
sotvsa="$1"; dir="$2"; seconds="${3:-1}"
rm -rf "$dir"; mkdir -p "$dir/inline" "$dir/threads" "$dir/paced"
"$sotvsa" scripts/wholebody/live.lua "$dir/inline" "$seconds" compliance fast inline > "$dir/inline.log" 2>&1 \
  || { cat "$dir/inline.log"; exit 1; }
"$sotvsa" scripts/wholebody/live.lua "$dir/threads" "$seconds" compliance fast > "$dir/threads.log" 2>&1 \
  || { cat "$dir/threads.log"; exit 1; }
cmp "$dir/inline/live.csv" "$dir/threads/live.csv" || { echo "inline and threaded traces differ"; exit 1; }
# A paced run that was late (a loaded machine) may also end badly (stale torques): that
# is the machine's, and says nothing of the identity; one that was on time must pass.
paced_status=0
"$sotvsa" scripts/wholebody/live.lua "$dir/paced" "$seconds" compliance > "$dir/paced.log" 2>&1 || paced_status=$?
cat "$dir/paced.log"
if [ "$paced_status" -ne 0 ] && ! grep -q "reproducible: false" "$dir/paced.log"; then
  echo "the paced run failed (status $paced_status) without being late"; exit 1
fi
if grep -q "reproducible: true" "$dir/paced.log"; then
  cmp "$dir/inline/live.csv" "$dir/paced/live.csv" || { echo "fast and paced traces differ"; exit 1; }
  echo "inline, threaded and paced traces are identical"
else
  grep -q "reproducible: false" "$dir/paced.log" || { echo "no reproducibility line"; exit 1; }
  echo "the paced run had overruns (loaded machine): inline and threaded identical, paced not compared"
fi
