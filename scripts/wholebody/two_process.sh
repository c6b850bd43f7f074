#!/usr/bin/env bash
# The balance controller as two processes over LCM (scripts/wholebody/two_process.lua):
# the robot (simulator + joint stage, 10 kHz) and the controller (whole-body stage, 1 kHz),
# over real UDP multicast confined to a private network namespace that this script
# creates and always deletes; then the same balance in one process and the comparison.
#
#   scripts/wholebody/two_process.sh OUT_DIR [SECONDS] [compliance] [check]
#       (root; SOTVSA=path/to/sotvsa; RT_PRIO= (empty) runs without real-time priority)
#
# Writes OUT_DIR/robot.csv, controller.csv, reference.csv, their logs and metrics, and
# OUT_DIR/two_process.metrics.csv (the comparison). `check` makes the comparison assert its
# tolerances. Exits 77 (skipped) when a namespace cannot be made here, or with `check`
# when real-time priority is refused.
set -uo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
cd "$here"
out="${1:?usage: two_process.sh OUT_DIR [SECONDS] [compliance] [check]}"
seconds="${2:-1.0}"
shift $(($# < 2 ? $# : 2))
mode=() check=()
for a in "$@"; do
  case "$a" in
    compliance) mode=(compliance) ;;
    check) check=(check) ;;
    *) echo "two_process.sh: unknown argument '$a' (compliance, check)" >&2; exit 2 ;;
  esac
done
sotvsa="${SOTVSA:-$here/build/bin/sotvsa}"
url="udpm://239.255.76.67:7667?ttl=0"
mkdir -p "$out"
rm -f "$out/switch_tick"

# Real-time priority (SCHED_FIFO), as a deployment would run them. `check` needs it: its
# tolerances assume both processes on time (references every ~1 ms in the robot's time);
# without it, on a loaded machine, the robot's late ticks and their catch-up bunch the
# references in its time and its torque tracking RMS moved +6 to +15 % (docs/realtime.md).
# It skips where SCHED_FIFO is refused, unless RT_PRIO= (empty) asks to run without.
rt_prio="${RT_PRIO-20}"
rt=()
if [ -n "$rt_prio" ]; then
  if chrt -f "$rt_prio" true 2> /dev/null; then
    rt=(chrt -f "$rt_prio")
  elif [ ${#check[@]} -gt 0 ]; then
    echo "skipped: SCHED_FIFO $rt_prio is refused here (no CAP_SYS_NICE); the comparison's tolerances assume" \
         "both processes on time (RT_PRIO= runs and checks without it)" >&2
    exit 77
  fi
fi

source "$here/scripts/lcm/netns.sh"
netns_create || exit 77
trap netns_delete EXIT

run_in_ns() { ip netns exec "$NETNS" env LCM_DEFAULT_URL="$url" "${rt[@]}" "$sotvsa" "$@"; }
# The controller first: it waits for the robot's state; the robot holds on its joint PD
# until the controller echoes one.
run_in_ns scripts/wholebody/two_process.lua controller "$out" "$seconds" "${mode[@]}" > "$out/controller.log" 2>&1 &
b_pid=$!
run_in_ns scripts/wholebody/two_process.lua robot "$out" "$seconds" "${mode[@]}" > "$out/robot.log" 2>&1
a_rc=$?
[ "$a_rc" -eq 0 ] || kill "$b_pid" 2> /dev/null  # it would wait for the robot
wait "$b_pid"
b_rc=$?
echo "real-time priority: ${rt[*]:-none}"
cat "$out/robot.log" "$out/controller.log"
[ "$a_rc" -eq 0 ] && [ "$b_rc" -eq 0 ] || { echo "two_process.sh: robot exit $a_rc, controller exit $b_rc" >&2; exit 1; }
# The same balance in one process (no network), settled as long, and the comparison.
"$sotvsa" scripts/wholebody/two_process.lua reference "$out" "$seconds" "${mode[@]}" > "$out/reference.log" 2>&1 \
  || { cat "$out/reference.log"; exit 1; }
cat "$out/reference.log"
"$sotvsa" scripts/wholebody/two_process.lua compare "$out" "${check[@]}"
