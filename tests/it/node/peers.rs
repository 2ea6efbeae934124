//! What a peer of the node under test reads: everything available now, a late joiner's
//! receipts, a value of `/diagnostics`.

use super::*;

/// A transient-local subscription of `topic` (one of our types, `ty`) made now, on its own
/// Context (a late joiner), and everything it receives within `wait`.
pub fn late_joiner_of<M: serde::de::DeserializeOwned + 'static>(
    domain: u16,
    topic: &str,
    ty: &str,
    wait: Duration,
) -> Vec<M> {
    let name = format!("late{}_{domain}", topic.replace('/', "_"));
    let (_ctx, mut node) = peer_node(domain, &name);
    // A deep reader history: whatever the writer holds arrives.
    let qos = host::latched_qos().history(ros2_client::qos::History::KeepLast { depth: 100 });
    let t = node
        .create_topic(&Name::parse(topic).unwrap(), types::ours(ty), &qos)
        .unwrap();
    let s: Subscription<M> = node.create_subscription(&t, Some(qos)).unwrap();
    let t0 = Instant::now();
    let mut got = Vec::new();
    while t0.elapsed() < wait {
        got.extend(drain(&s));
        std::thread::sleep(Duration::from_millis(20));
    }
    got
}

/// Everything available now.
pub fn drain<M: serde::de::DeserializeOwned + 'static>(s: &Subscription<M>) -> Vec<M> {
    let mut v = Vec::new();
    while let Ok(Some((m, _))) = s.take() {
        v.push(m);
    }
    v
}

pub fn value<'a>(d: &'a DiagnosticArray, status: &str, key: &str) -> &'a str {
    let s = d
        .status
        .iter()
        .find(|s| s.name.ends_with(status))
        .unwrap_or_else(|| panic!("no status {status}"));
    &s.values
        .iter()
        .find(|kv| kv.key == key)
        .unwrap_or_else(|| panic!("no key {key} in {status}"))
        .value
}
