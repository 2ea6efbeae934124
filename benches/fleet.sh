#!/bin/sh
# The fleet benchmark (issue 13, docs/fleet.md): N `gearbox_monitor run` processes, one per gearbox
# namespace, fed at 100 Hz (the first at 1 kHz) by examples/fleet for a measured duration, one
# node SIGKILLed half-way and restarted. Everything that starts DDS runs inside a private network
# namespace whose only interface is lo. Needs root (unshare).
#
#   bash benches/fleet.sh [seconds] [nodes] [more examples/fleet arguments]   # defaults 600 s, 20 nodes
#
# Writes the JSON document to out/fleet/fleet-<nodes>x<seconds>s-<UTC time>.json (named on the last
# line) and the table beside it (.txt); the nodes' logs go to out/fleet/logs/.
set -eu
cd "$(dirname "$0")/.."
SECS="${1:-600}"
NODES="${2:-20}"
[ $# -ge 2 ] && shift 2 || shift $#
export RUST_LOG="${RUST_LOG:-error}"
# GEARBOX_FLEET_BIN=DIR: use DIR/fleet and DIR/gearbox_monitor as they are (no build).
if [ -n "${GEARBOX_FLEET_BIN:-}" ]; then
  BIN="$GEARBOX_FLEET_BIN"; NODEBIN="$GEARBOX_FLEET_BIN"
else
  cargo build --release --bin gearbox_monitor --example fleet
  BIN=target/release/examples; NODEBIN=target/release
fi
OUT=out/fleet
mkdir -p "$OUT/logs"
NAME="$OUT/fleet-${NODES}x${SECS}s-$(date -u +%Y%m%dT%H%M%SZ)"
unshare --net sh -c '
  ip link set lo up
  ip link set lo multicast on
  ip route add 224.0.0.0/4 dev lo 2>/dev/null || true
  exec "$@"' sh \
  "$BIN/fleet" --bin "$NODEBIN/gearbox_monitor" --nodes "$NODES" --secs "$SECS" --domain 93 \
  --out "$OUT/logs" --json "$NAME.json" "$@" >/dev/null 2>"$NAME.txt" || { cat "$NAME.txt"; exit 1; }
cat "$NAME.txt"
echo "fleet: JSON in $NAME.json"
