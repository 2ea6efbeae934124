#!/bin/sh
# The fleet check for CI (issue 13, docs/fleet.md): 5 `gearbox_monitor run` processes in one
# private network namespace whose only interface is lo, one fed at 1 kHz and four at 100 Hz for
# 20 s after start-up, the third SIGKILLed half-way and restarted. Fails (exit 1) when a node never
# answers, a node that was not killed loses a sample after discovery, the killed node does not
# answer again, a process's RSS grows by more than 25 % + 16 MiB, a prediction is out of range,
# the driver falls behind, or the other nodes' median latency in the kill window exceeds 3× their
# median outside it + 10 ms. About 30 s; bounded at 90 s. Needs root (unshare).
set -eu
cd "$(dirname "$0")/../.."
export RUST_LOG="${RUST_LOG:-error}"
# GEARBOX_FLEET_BIN=DIR: use DIR/fleet and DIR/gearbox_monitor as they are (no build).
if [ -n "${GEARBOX_FLEET_BIN:-}" ]; then
  BIN="$GEARBOX_FLEET_BIN"; NODEBIN="$GEARBOX_FLEET_BIN"
else
  cargo build --release --bin gearbox_monitor --example fleet
  BIN=target/release/examples; NODEBIN=target/release
fi
OUT="${TMPDIR:-/tmp}/gearbox_fleet_ci.$$"
mkdir -p "$OUT"
rc=0
timeout -s KILL 90 unshare --net sh -c '
  ip link set lo up
  ip link set lo multicast on
  ip route add 224.0.0.0/4 dev lo 2>/dev/null || true
  exec "$@"' sh \
  "$BIN/fleet" --bin "$NODEBIN/gearbox_monitor" --nodes 5 --fast 1 --secs 20 --kill 3 --domain 94 \
  --warmup-timeout 40 --out "$OUT" --json "$OUT/fleet.json" --check >/dev/null || rc=$?
if [ "$rc" -ne 0 ]; then
  echo "fleet check failed (rc $rc); node logs:" >&2
  tail -n 5 "$OUT"/*.log >&2 || true
  exit 1
fi
rm -rf "$OUT"
