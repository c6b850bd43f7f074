#!/usr/bin/env bash
# lcm-spy, started by scripts/lcm-spy inside a private network namespace under Xvfb,
# watching scripts/lcm/spy_demo.lua publish one channel of each sotvsa type over UDP
# multicast; takes screenshots of the channel list and of one decoded message.
#
#   scripts/lcm/spy_screenshot.sh OUT_DIR      (root; SOTVSA=path/to/sotvsa, BUILD_DIR=...)
#
# Writes OUT_DIR/lcm_spy_channels.png and OUT_DIR/lcm_spy_joint_state.png. Needs xvfb,
# imagemagick (import) and xdotool; exits 77 where a namespace cannot be made.
set -uo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
cd "$here"
out="$(mkdir -p "${1:?usage: spy_screenshot.sh OUT_DIR}" && cd "$1" && pwd)"
export SOTVSA="${SOTVSA:-$here/build/bin/sotvsa}"
export LCM_DEFAULT_URL="udpm://239.255.76.67:7667?ttl=0"
export OUT="$out"
for tool in xvfb-run xauth import xdotool java; do
  command -v "$tool" > /dev/null || { echo "skipped: $tool is not installed" >&2; exit 77; }
done
# A headless JRE cannot open lcm-spy's window.
java_home="$(dirname "$(dirname "$(readlink -f "$(command -v java)")")")"
if [ ! -e "$java_home/lib/libawt_xawt.so" ]; then
  echo "skipped: the Java runtime at $java_home is headless (install openjdk-17-jre)" >&2
  exit 77
fi

source "$here/scripts/lcm/netns.sh"
netns_create || exit 77
trap netns_delete EXIT

# Everything below runs inside the namespace, on a private X display.
ip netns exec "$NETNS" xvfb-run -a -s "-screen 0 1280x900x24" bash -c '
  "$SOTVSA" scripts/lcm/spy_demo.lua 30 > "$OUT/spy_demo.log" 2>&1 &
  demo=$!
  scripts/lcm-spy > "$OUT/lcm_spy.log" 2>&1 &
  spy=$!
  # Wait for the window and for a few seconds of traffic.
  for _ in $(seq 1 60); do
    win=$(xdotool search --name "LCM Spy" 2> /dev/null | head -1)
    [ -n "$win" ] && break
    sleep 0.5
  done
  sleep 6
  import -window root "$OUT/lcm_spy_channels.png"
  # Open the joint state channel: double-click its row (the table is sorted by channel
  # name; SOTVSA_JOINT_STATE is the third row, 16 px each below a 19 px header, with the
  # undecorated window at the top left of the screen).
  if [ -n "$win" ]; then
    xdotool windowmove "$win" 0 0
    sleep 1
    xdotool mousemove 200 59 click --repeat 2 --delay 80 1
    sleep 3
    import -window root "$OUT/lcm_spy_joint_state.png"
  fi
  kill "$spy" "$demo" 2> /dev/null
  wait 2> /dev/null
  if [ -z "$win" ]; then echo "lcm-spy opened no window; see $OUT/lcm_spy.log" >&2; exit 1; fi
'
rc=$?
ls -l "$out"/lcm_spy_*.png
exit $rc
