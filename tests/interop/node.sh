#!/bin/sh
# The node's DDS tests (tests/it/node.rs) inside a private network namespace whose only interface
# is lo (DESIGN §5: DDS traffic must never leave loopback). Needs root (or user namespaces).
set -eu
cd "$(dirname "$0")/../.."
export RUST_LOG="${RUST_LOG:-error}"
cargo test --release --test it --no-run
exec unshare --net sh -c 'ip link set lo up; exec cargo test --release --test it node:: -- --ignored --test-threads=4 "$@"' sh "$@"
