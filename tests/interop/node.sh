#!/bin/sh
# The node's DDS tests (tests/it/node.rs), including interop with rclpy on FastDDS, inside a
# private network namespace whose only interface is lo (docs/design.md §DDS: DDS traffic never
# leaves loopback). Needs root. The rclpy peers and the Cyclone DDS security peer need
# tests/interop/setup.sh to have run first (it also builds the Python classes of msg/ with
# tests/interop/build_msgs.sh).
set -eu
cd "$(dirname "$0")/../.."
export RUST_LOG="${RUST_LOG:-error}"
export GEARBOX_MSGS_PREFIX="${GEARBOX_MSGS_PREFIX:-$HOME/.cache/gearbox_monitor/msgs}"
export GEARBOX_RCLPY_PYTHON="${GEARBOX_RCLPY_PYTHON:-${GEARBOX_ROS_VENV:-$HOME/.cache/gearbox_monitor/ros-venv}/bin/python}"
# The Cyclone DDS peer with DDS Security (tests/it/node/security.rs), from setup.sh's venv.
export GEARBOX_CYCLONE_SEC_PYTHON="${GEARBOX_CYCLONE_SEC_PYTHON:-${GEARBOX_CYCLONE_SEC_VENV:-$HOME/.cache/gearbox_monitor/cyclone-sec-venv}/bin/python}"
cargo test --release --test it --no-run
exec unshare --net sh -c '
  ip link set lo up
  ip link set lo multicast on
  ip route add 224.0.0.0/4 dev lo 2>/dev/null || true
  exec cargo test --release --test it node:: -- --ignored --test-threads=4 "$@"' sh "$@"
