//! The uplink itself: the site's DDS topics in, Zenoh out (docs/design.md §Sites).
//!
//! One DDS reader per forwarded topic of each gearbox ([`Forwarded`]), with the node's QoS (a
//! latched topic's reader is transient-local, so the state in force is sent on start), and one
//! Zenoh publisher per topic on its rmw_zenoh key ([`super::keys`]). As rmw_zenoh does, a
//! transient-local topic gets zenoh-ext's AdvancedPublisher: a cache of its depth that a late or
//! reconnecting subscriber's history query reads, publisher detection (a liveliness token a
//! subscriber can watch for), and sporadic heartbeats by which a subscriber finds a sample it
//! missed; a prediction is a plain reliable publisher that drops under congestion. Each sample
//! carries rmw_zenoh's attachment: the publisher's sequence number, the DDS source timestamp and
//! the DDS writer's GID. The payload is the message's CDR (the same bytes a ROS 2 reader takes).
//!
//! The uplink is its own process: the WAN can be down, slow or refused without the monitors
//! noticing. While Zenoh has no route the samples are dropped (counted by Zenoh, not here); on
//! reconnection a central subscriber's history query fetches each latched topic's state in force.

use std::cell::RefCell;
use std::collections::BTreeMap;
use std::rc::Rc;
use std::time::Duration;

use futures::StreamExt;
use ros2_client::{Context, Node, NodeName, NodeOptions, QosProfile, Subscription};
use serde::de::DeserializeOwned;
use serde::Serialize;
use zenoh::bytes::ZBytes;
use zenoh::liveliness::LivelinessToken;
use zenoh::pubsub::Publisher;
use zenoh::qos::{CongestionControl, Reliability};
use zenoh::Session;
use zenoh_ext::{AdvancedPublisher, AdvancedPublisherBuilderExt, CacheConfig, MissDetectionConfig};

use super::keys::{self, Forwarded, TokenIds, TopicInfo};
use crate::host::{latched_qos, reliable_qos, stamp_now, types};
use crate::interfaces::Interfaces;
use crate::msgs::{AlarmState, Alert, Diagnosis, Prediction};
use crate::telemetry::cdr;

/// rmw_zenoh's heartbeat period for a reliable transient-local publisher (sporadic: sent only
/// after a new sample) [s].
pub const HEARTBEAT_PERIOD: Duration = Duration::from_secs(1);

/// What the uplink carries.
#[derive(Debug, Clone)]
pub struct Uplink {
    /// The site: the first namespace level of its topics at the centre.
    pub site: String,
    /// The domain id in the Zenoh keys.
    pub domain: u16,
    /// The gearbox monitors, by fully qualified node name.
    pub nodes: Vec<String>,
}

/// Why the uplink could not start.
#[derive(Debug, thiserror::Error)]
pub enum UplinkError {
    #[error("zenoh: {0}")]
    Zenoh(String),
    #[error("DDS: {0}")]
    Dds(String),
    #[error("--node `{0}`: not a fully qualified node name (/namespace/name)")]
    Node(String),
}

fn zenoh_err(what: &str) -> impl FnOnce(zenoh::Error) -> UplinkError + '_ {
    move |e| UplinkError::Zenoh(format!("{what}: {e}"))
}

/// Samples of one topic kind, over every gearbox.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize)]
pub struct Counts {
    /// Put on Zenoh (whether or not anyone at the centre was listening) [-].
    pub forwarded: u64,
    /// Taken from DDS but not decodable as the topic's type [-].
    pub undecodable: u64,
    /// Refused by Zenoh's put (a closed session) [-].
    pub failed: u64,
}

/// The Zenoh side of one topic.
enum Out {
    Stream(Publisher<'static>),
    Latched(AdvancedPublisher<'static>),
}

impl Out {
    async fn put(&self, payload: Vec<u8>, attachment: ZBytes) -> zenoh::Result<()> {
        match self {
            Out::Stream(p) => p.put(payload).attachment(attachment).await,
            Out::Latched(p) => p.put(payload).attachment(attachment).await,
        }
    }
}

/// One forwarded topic of one gearbox.
struct Route {
    kind: Forwarded,
    /// The node's topic on the site's DDS.
    dds_topic: String,
    out: Out,
}

/// Runs the uplink until `stop` resolves; the counts by topic kind. Must run on a thread with a
/// `LocalSet` (DDS subscriptions are not `Send`): [`run_local`] provides one.
async fn relay_until(
    uplink: &Uplink,
    ctx: &Context,
    session: &Session,
    on_ready: impl FnOnce(&str),
    stop: impl std::future::Future<Output = ()>,
) -> Result<BTreeMap<&'static str, Counts>, UplinkError> {
    let mut node = ctx
        .new_node(
            NodeName::new("/", "gearbox_uplink").map_err(|e| UplinkError::Dds(format!("{e:?}")))?,
            NodeOptions::new().enable_rosout(false),
        )
        .map_err(|e| UplinkError::Dds(format!("node: {e:?}")))?;
    let zid = session.zid().to_string();
    let mut tokens: Vec<LivelinessToken> = Vec::new();
    let mut routes = Vec::new();
    let mut entity = 0u64;
    for (nid, fqn) in uplink.nodes.iter().enumerate() {
        let (ns, name) = keys::split_fqn(fqn).ok_or_else(|| UplinkError::Node(fqn.clone()))?;
        let central_ns = keys::at_site(&uplink.site, if ns == "/" { "" } else { ns });
        let ids = |entity| TokenIds {
            zid: &zid,
            node: nid as u64,
            entity,
        };
        tokens.push(
            session
                .liveliness()
                .declare_token(keys::node_token(
                    uplink.domain,
                    ids(entity),
                    &central_ns,
                    name,
                ))
                .await
                .map_err(zenoh_err("node token"))?,
        );
        entity += 1;
        for kind in Forwarded::ALL {
            let dds_topic = format!("{fqn}/{}", kind.leaf());
            let topic = keys::at_site(&uplink.site, &dds_topic);
            let dds_type = keys::dds_type(kind.message());
            let hash = Interfaces::known()
                .for_dds_type(&dds_type)
                .map(|i| i.hash.clone())
                .unwrap_or_else(|| "TypeHashNotSupported".into());
            let key = keys::data_key(uplink.domain, &topic, &dds_type, &hash);
            let out = publisher(session, key, kind).await?;
            let info = TopicInfo {
                topic: &topic,
                dds_type: &dds_type,
                hash: &hash,
                qos: kind.qos(),
            };
            let token = keys::publisher_token(uplink.domain, ids(entity), &central_ns, name, info);
            tokens.push(
                session
                    .liveliness()
                    .declare_token(token)
                    .await
                    .map_err(zenoh_err("publisher token"))?,
            );
            entity += 1;
            routes.push(Route {
                kind,
                dds_topic,
                out,
            });
        }
    }
    let counts: Rc<RefCell<BTreeMap<&'static str, Counts>>> = Rc::default();
    let mut tasks = Vec::new();
    for r in routes {
        tasks.push(subscribe(&mut node, r, counts.clone())?);
    }
    on_ready(&zid);
    stop.await;
    for t in tasks {
        t.abort();
    }
    drop(tokens);
    let counts = counts.borrow().clone();
    Ok(counts)
}

async fn publisher(session: &Session, key: String, kind: Forwarded) -> Result<Out, UplinkError> {
    let b = session
        .declare_publisher(key)
        .reliability(Reliability::Reliable)
        .congestion_control(CongestionControl::Drop);
    Ok(if kind.latched() {
        Out::Latched(
            b.cache(CacheConfig::default().max_samples(kind.depth()))
                .sample_miss_detection(
                    MissDetectionConfig::default().sporadic_heartbeat(HEARTBEAT_PERIOD),
                )
                .publisher_detection()
                .await
                .map_err(zenoh_err("advanced publisher"))?,
        )
    } else {
        Out::Stream(b.await.map_err(zenoh_err("publisher"))?)
    })
}

fn subscribe(
    node: &mut Node,
    r: Route,
    counts: Rc<RefCell<BTreeMap<&'static str, Counts>>>,
) -> Result<tokio::task::JoinHandle<()>, UplinkError> {
    let qos = if r.kind.latched() {
        latched_qos()
    } else {
        reliable_qos(r.kind.depth())
    };
    let name =
        crate::host::dds::topic_name(&r.dds_topic).map_err(|e| UplinkError::Dds(e.to_string()))?;
    let topic = node
        .create_topic(&name, types::ours(r.kind.message()), &qos)
        .map_err(|e| UplinkError::Dds(format!("topic {}: {e:?}", r.dds_topic)))?;
    fn spawn<M: DeserializeOwned + Serialize + 'static>(
        node: &mut Node,
        topic: &ros2_client::dds::rustdds::Topic,
        qos: QosProfile,
        r: Route,
        counts: Rc<RefCell<BTreeMap<&'static str, Counts>>>,
    ) -> Result<tokio::task::JoinHandle<()>, UplinkError> {
        let s: Subscription<M> = node
            .create_subscription(topic, Some(qos))
            .map_err(|e| UplinkError::Dds(format!("{}: {e:?}", r.dds_topic)))?;
        Ok(tokio::task::spawn_local(relay(s, r.out, r.kind, counts)))
    }
    match r.kind {
        Forwarded::Prediction => spawn::<Prediction>(node, &topic, qos, r, counts),
        Forwarded::Alarm => spawn::<AlarmState>(node, &topic, qos, r, counts),
        Forwarded::Alert => spawn::<Alert>(node, &topic, qos, r, counts),
        Forwarded::Diagnosis => spawn::<Diagnosis>(node, &topic, qos, r, counts),
    }
}

/// rmw_zenoh's attachment: sequence number, source timestamp [ns], GID, in zenoh-ext's
/// serialization (two little-endian i64, then the 16 bytes after their length).
pub fn attachment(seq: i64, source_ns: i64, gid: [u8; 16]) -> ZBytes {
    zenoh_ext::z_serialize(&(seq, source_ns, gid))
}

async fn relay<M>(
    sub: Subscription<M>,
    out: Out,
    kind: Forwarded,
    counts: Rc<RefCell<BTreeMap<&'static str, Counts>>>,
) where
    M: DeserializeOwned + Serialize + 'static,
{
    let mut seq = 0i64;
    let mut stream = std::pin::pin!(sub.async_stream());
    while let Some(r) = stream.next().await {
        let (msg, info) = match r {
            Ok(v) => v,
            Err(_) => {
                counts
                    .borrow_mut()
                    .entry(kind.leaf())
                    .or_default()
                    .undecodable += 1;
                continue;
            }
        };
        seq += 1;
        // A sample without a source timestamp gets the time it is relayed.
        let source_ns = info
            .source_timestamp()
            .map_or_else(|| stamp_now().as_nanos(), |t| t.to_nanos());
        let att = attachment(seq, source_ns, info.publisher_gid().to_bytes16());
        let ok = out.put(cdr::encode(&msg), att).await.is_ok();
        let mut c = counts.borrow_mut();
        let c = c.entry(kind.leaf()).or_default();
        if ok {
            c.forwarded += 1;
        } else {
            c.failed += 1;
        }
    }
}

/// Opens the Zenoh session of `config` (timestamping on: an AdvancedPublisher's cache needs
/// it), and relays until `stop` resolves, on the current thread; `on_ready` is told the
/// session's id once every topic is relayed. The counts by topic.
pub fn run_local(
    uplink: &Uplink,
    ctx: &Context,
    mut config: zenoh::Config,
    rt: &tokio::runtime::Runtime,
    on_ready: impl FnOnce(&str),
    stop: impl std::future::Future<Output = ()>,
) -> Result<BTreeMap<&'static str, Counts>, UplinkError> {
    config
        .insert_json5("timestamping/enabled", "true")
        .map_err(|e| UplinkError::Zenoh(format!("timestamping/enabled: {e}")))?;
    // Zenoh opens and closes a session with tokio's `block_in_place`, which only a runtime
    // worker may call: not the thread of the `LocalSet` below.
    let session = rt
        .block_on(async { rt.spawn(async move { zenoh::open(config).await }).await })
        .map_err(|e| UplinkError::Zenoh(format!("opening the session: {e}")))?
        .map_err(zenoh_err("opening the session"))?;
    let local = tokio::task::LocalSet::new();
    let counts = local.block_on(rt, relay_until(uplink, ctx, &session, on_ready, stop));
    let closing = session.clone();
    let _ = rt.block_on(async { rt.spawn(async move { closing.close().await }).await });
    counts
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_attachment_is_rmw_zenohs_and_reads_back() {
        let gid = std::array::from_fn(|i| i as u8);
        let a = attachment(7, -3, gid).to_bytes().to_vec();
        // seq and timestamp as 8 little-endian bytes each, then the array's length and bytes.
        assert_eq!(a.len(), 8 + 8 + 1 + 16);
        assert_eq!(&a[..8], &7i64.to_le_bytes());
        assert_eq!(&a[8..16], &(-3i64).to_le_bytes());
        assert_eq!(a[16], 16);
        assert_eq!(&a[17..], &gid);
        let back: (i64, i64, [u8; 16]) = zenoh_ext::z_deserialize(&attachment(7, -3, gid)).unwrap();
        assert_eq!(back, (7, -3, gid));
    }
}
