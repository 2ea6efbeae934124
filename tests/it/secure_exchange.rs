//! DDS Security data exchange under sros2's encrypting governance: BLOCKED, not run by CI or
//! tests/interop/node.sh. The same matrix passes under `--protection none`
//! (tests/it/node/security.rs). Here both sides authenticate and pass access control (RustDDS logs
//! "Access control check passed for authenticated participant …"), but with ros2-client 0.12.1 /
//! RustDDS 0.15.1 no user data flows: payloads fail to decode ("The ring crypto library gives
//! 'Unspecified' error", tens of thousands a minute). Tried: sros2's governance; RTPS, discovery,
//! liveliness and metadata protection NONE with data ENCRYPT or SIGN; every kind SIGN; loopback
//! with and without multicast. Only every kind NONE lets data through. Run by hand:
//! `unshare --net sh -c 'ip link set lo up; exec cargo test --release --test it secure_exchange
//! -- --ignored'`. README §DDS Security.

use crate::node::security::exchange_matrix;

#[test]
#[ignore = "blocked: no user data flows between RustDDS 0.15.1 participants under an encrypting governance (see the module doc)"]
fn only_enrolled_participants_exchange_under_sros2s_encrypting_governance() {
    exchange_matrix(77, "encrypt");
}
