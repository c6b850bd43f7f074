#!/usr/bin/env bash
# The two-process deployment over real UDP multicast, confined to a private network
# namespace that this script creates and always deletes: process A (joint_stage.lua)
# and process B (references.lua) both run under `ip netns exec`, so no multicast leaves
# the namespace's loopback.
#
#   scripts/lcm/two_process.sh OUT_DIR [SECONDS]     (root; SOTVSA=path/to/sotvsa)
#
# Writes OUT_DIR/joint_stage.csv, OUT_DIR/references.csv and the two logs. Exits 77
# (skipped) when a namespace cannot be made here (not root, no CAP_SYS_ADMIN, no ip).
set -uo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
cd "$here"
out="${1:?usage: two_process.sh OUT_DIR [SECONDS]}"
seconds="${2:-0.4}"
sotvsa="${SOTVSA:-$here/build/bin/sotvsa}"
url="udpm://239.255.76.67:7667?ttl=0"
mkdir -p "$out"

source "$here/scripts/lcm/netns.sh"
netns_create || exit 77
trap netns_delete EXIT

# Real-time priority (SCHED_FIFO) where allowed, as a deployment would run them: on a
# loaded machine it keeps both processes' ticks on time. RT_PRIO= (empty) runs without.
rt_prio="${RT_PRIO-20}"
rt=()
if [ -n "$rt_prio" ] && chrt -f "$rt_prio" true 2> /dev/null; then rt=(chrt -f "$rt_prio"); fi

# A first, for longer: it holds its safe references until B's arrive, and is still
# running when B stops.
a_seconds=$(awk -v s="$seconds" 'BEGIN { print s + 0.6 }')
ip netns exec "$NETNS" env LCM_DEFAULT_URL="$url" "${rt[@]}" "$sotvsa" scripts/lcm/joint_stage.lua \
  "$out/joint_stage.csv" "$a_seconds" > "$out/joint_stage.log" 2>&1 &
a_pid=$!
sleep 0.3
ip netns exec "$NETNS" env LCM_DEFAULT_URL="$url" "${rt[@]}" "$sotvsa" scripts/lcm/references.lua \
  "$out/references.csv" "$seconds" > "$out/references.log" 2>&1
b_rc=$?
wait "$a_pid"
a_rc=$?
echo "real-time priority: ${rt[*]:-none}"
cat "$out/joint_stage.log" "$out/references.log"
[ "$a_rc" -eq 0 ] && [ "$b_rc" -eq 0 ]
