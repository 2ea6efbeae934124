//! DDS Security data exchange under sros2's encrypting governance: OPEN, not run by CI or
//! tests/interop/node.sh. The same matrix passes under `--protection none`
//! (tests/it/node/security.rs). Here both sides authenticate and pass access control (RustDDS logs
//! "Access control check passed for authenticated participant …"), but no user data flows: the
//! node's participant fails to decode the payloads it receives ("The ring crypto library gives
//! 'Unspecified' error", tens of thousands a minute), also with the node in this process. Tried:
//! sros2's governance; RTPS, discovery, liveliness and metadata protection NONE with data ENCRYPT
//! or SIGN; every kind SIGN; loopback with and without multicast. Only every kind NONE lets data
//! through. Two bare ros2-client participants do exchange under `encrypt` (by hand: also with a
//! service server, a latched writer, a reader and writer on one topic, rosout, a spinner, either
//! creation order), so the trigger is something else the node's participant does. Run by hand:
//! `unshare --net sh -c 'ip link set lo up; exec cargo test --release --test it secure_exchange
//! -- --ignored'`. README §DDS Security.

use crate::node::security::exchange_matrix;

#[test]
#[ignore = "open: no data reaches the node under an encrypting governance (see the module doc)"]
fn only_enrolled_participants_exchange_under_sros2s_encrypting_governance() {
    exchange_matrix(77, "encrypt");
}
