#!/usr/bin/env bash
# Every test of gearbox_monitor, exactly as CI runs it. Safe on a fresh machine: it installs what is
# missing first. Anything that starts DDS runs inside a private network namespace whose only
# interface is loopback (DESIGN §5), so no discovery traffic leaves the machine.
set -euo pipefail
cd "$(dirname "$0")/.."
export RUST_LOG="${RUST_LOG:-error}"   # RustDDS is very noisy at warn level

step() { printf '\n==> %s\n' "$*"; }

step "toolchain components"
rustup component add rustfmt clippy >/dev/null 2>&1 || true

step "format and lints"
cargo fmt --all -- --check
cargo clippy --release --all-targets -- -D warnings
cargo clippy --release --no-default-features --all-targets -- -D warnings

step "numerical core without the ROS feature"
cargo test --release --no-default-features

step "everything, with the ROS feature, inside a loopback-only network namespace"
cargo build --release --all-targets
cargo test --release --no-run
unshare --net sh -c 'ip link set lo up; exec cargo test --release --offline'

if [ -x tests/interop/run.sh ]; then
  step "interop with real ROS 2 peers and CDR checks"
  bash tests/interop/run.sh
fi
