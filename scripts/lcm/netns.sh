# Sourced: a private network namespace for multicast tests (never on a shared network).
#   netns_create   makes $NETNS with lo up and 224.0.0.0/4 routed on lo; fails (with a
#                  message on stderr) where namespaces cannot be made
#   netns_delete   removes it (call from an EXIT trap so that it goes even on failure)
NETNS="${NETNS:-sotvsa-test-$$}"

netns_create() {
  if ! command -v ip > /dev/null; then
    echo "skipped: 'ip' (iproute2) is not installed, cannot make a network namespace" >&2
    return 1
  fi
  if ! ip netns add "$NETNS" 2> /dev/null; then
    echo "skipped: cannot create network namespace $NETNS (needs root / CAP_SYS_ADMIN)" >&2
    return 1
  fi
  if ! ip -n "$NETNS" link set lo up || ! ip -n "$NETNS" route add 224.0.0.0/4 dev lo; then
    echo "skipped: cannot set up loopback multicast in $NETNS" >&2
    ip netns del "$NETNS" 2> /dev/null
    return 1
  fi
}

netns_delete() {
  ip netns del "$NETNS" 2> /dev/null || true
}
