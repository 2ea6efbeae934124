#!/bin/sh
# Two sites and a central site over Zenoh (docs/design.md §Sites): `gearbox_monitor uplink` at
# each site, a router with user/password authentication and access control between them, a WAN
# that is delayed and cut (tests/net/sites.py); before that, the router's access control alone
# (tests/net/zenoh_acl.py) and the uplink's unit tests. Not in CI: the `zenoh` feature adds a
# second build of ~10 minutes on a 2-core machine. Needs root, iproute2, nftables, ethtool, and the
# venv of tests/interop/setup.sh (rclpy, eclipse-zenoh).
set -eu
cd "$(dirname "$0")/../.."
PY="${GEARBOX_RCLPY_PYTHON:-${GEARBOX_ROS_VENV:-$HOME/.cache/gearbox_monitor/ros-venv}/bin/python}"
export RUST_LOG="${RUST_LOG:-error}"
cargo build --release --features zenoh --bin gearbox_monitor
# The uplink's own tests (rmw_zenoh's attachment) and the CLI's; the key layout is tested in CI.
cargo test --release --features zenoh --lib uplink
BIN_DIR=$(mktemp -d)
cp target/release/gearbox_monitor "$BIN_DIR/"
unshare --net sh -c "ip link set lo up; exec $PY tests/net/zenoh_acl.py"
python3 tests/net/sites.py --bin "$BIN_DIR/gearbox_monitor" --python "$PY" --cut 15 --short 3 --delay 0.025
rm -rf "$BIN_DIR"
