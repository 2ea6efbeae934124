#!/bin/sh
# A flapping alarm for DURATION seconds (default 600): the alarm topic's publisher count in rmw's
# graph and the node's memory (benches/latched_soak.py), inside a loopback-only network namespace.
#   bash benches/latched_soak.sh [DURATION]
# GEARBOX_BIN: another binary to soak (e.g. an older build, to compare). Needs root, a release build and the venv of tests/interop/setup.sh.
set -eu
cd "$(dirname "$0")/.."
DURATION="${1:-600}"
PY="${GEARBOX_RCLPY_PYTHON:-${GEARBOX_ROS_VENV:-$HOME/.cache/gearbox_monitor/ros-venv}/bin/python}"
PREFIX="${GEARBOX_MSGS_PREFIX:-$HOME/.cache/gearbox_monitor/msgs}"
export RUST_LOG="${RUST_LOG:-error}" RMW_IMPLEMENTATION=rmw_fastrtps_cpp
export PYTHONPATH="$(echo "$PREFIX"/lib/python3*/site-packages)" LD_LIBRARY_PATH="$PREFIX/lib"
BIN="${GEARBOX_BIN:-target/release/gearbox_monitor}"
[ -n "${GEARBOX_BIN:-}" ] || cargo build --release --bin gearbox_monitor
exec unshare --net sh -c '
  ip link set lo up; ip link set lo multicast on; ip route add 224.0.0.0/4 dev lo
  "$3" run --ros-args -p alarm.on_delay:=0.0 -p alarm.off_delay:=0.0 \
    -p alarm.latching:=false >/dev/null 2>&1 &
  NODE=$!
  "$1" benches/latched_soak.py --pid "$NODE" --duration "$2"
  kill "$NODE"' sh "$PY" "$DURATION" "$BIN"
