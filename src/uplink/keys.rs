//! Where a site's topics land on Zenoh: rmw_zenoh's key expressions and graph tokens
//! (docs/design.md §Sites). Pure: names in, strings out.
//!
//! rmw_zenoh (ros2/rmw_zenoh, `liveliness_utils.cpp`) puts a topic's samples on
//! `<domain>/<topic without its slashes>/<DDS type name>/<type hash>` and announces each node and
//! publisher with a liveliness token
//! `@ros2_lv/<domain>/<zid>/<nid>/<id>/<NN|MP>/<enclave>/<namespace>/<node>[/<topic>/<type>/<hash>/<qos>]`,
//! every name in it mangled (`/` → `%`). The uplink republishes a site's topics under the site's
//! name as one more namespace level, so that sites whose gearboxes share names stay apart at the
//! centre, and so that a router's access control can give each site its own key space.

/// A gearbox's topic that a site sends to the centre.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Forwarded {
    /// `~/prediction`: the band at every speed sample (a stream: a lost sample is not resent).
    Prediction,
    /// `~/alarm`: the alarm state, latched (the state in force reaches a late joiner).
    Alarm,
    /// `~/alert`: the early warning, latched.
    Alert,
    /// `~/diagnosis`: what is wrong, latched.
    Diagnosis,
}

impl Forwarded {
    pub const ALL: [Forwarded; 4] = [
        Forwarded::Prediction,
        Forwarded::Alarm,
        Forwarded::Alert,
        Forwarded::Diagnosis,
    ];

    /// The topic under the node: `~/<leaf>`.
    pub fn leaf(self) -> &'static str {
        match self {
            Forwarded::Prediction => "prediction",
            Forwarded::Alarm => "alarm",
            Forwarded::Alert => "alert",
            Forwarded::Diagnosis => "diagnosis",
        }
    }

    /// Its message, `gearbox_monitor_msgs/msg/<message>`.
    pub fn message(self) -> &'static str {
        match self {
            Forwarded::Prediction => "Prediction",
            Forwarded::Alarm => "AlarmState",
            Forwarded::Alert => "Alert",
            Forwarded::Diagnosis => "Diagnosis",
        }
    }

    /// Transient-local (latched) in DDS, and so on Zenoh: a publisher cache of [`Self::depth`].
    pub fn latched(self) -> bool {
        self != Forwarded::Prediction
    }

    /// The history depth of the node's writer (src/host/setup.rs) [-].
    pub fn depth(self) -> usize {
        if self.latched() {
            1
        } else {
            100
        }
    }

    /// The rmw QoS of the topic (reliable in every case).
    pub fn qos(self) -> Qos {
        Qos {
            transient_local: self.latched(),
            depth: self.depth(),
        }
    }
}

/// The QoS that rmw_zenoh writes into a publisher's token: reliable, keep-last, the rest
/// rmw's defaults.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Qos {
    pub transient_local: bool,
    /// [-]
    pub depth: usize,
}

/// rmw_zenoh's default history depth, which its tokens leave out (`qos.cpp`) [-].
pub const RMW_ZENOH_DEFAULT_DEPTH: usize = 42;

impl Qos {
    /// rmw_zenoh's `qos_to_keyexpr`: `reliability:durability:history,depth:deadline s,ns:lifespan
    /// s,ns:liveliness,lease s,ns`, each field empty where it equals rmw_zenoh's default profile
    /// (reliable, volatile, keep-last 42, infinite deadline, lifespan and lease, automatic
    /// liveliness); the numbers are rmw's enum values (TRANSIENT_LOCAL = 1).
    pub fn chunk(self) -> String {
        let durability = if self.transient_local { "1" } else { "" };
        let depth = if self.depth == RMW_ZENOH_DEFAULT_DEPTH {
            String::new()
        } else {
            self.depth.to_string()
        };
        format!(":{durability}:,{depth}:,:,:,,")
    }
}

/// A ROS name in a key chunk: `/` → `%` (rmw_zenoh's `mangle_name`); the root `/` is `%`.
pub fn mangle(name: &str) -> String {
    name.replace('/', "%")
}

/// `/site` + `node` ("/line1/gb01/gearbox_monitor" → "/plant_a/line1/gb01/gearbox_monitor").
pub fn at_site(site: &str, fqn: &str) -> String {
    format!("/{site}{fqn}")
}

/// The DDS type name of `gearbox_monitor_msgs/msg/<message>`.
pub fn dds_type(message: &str) -> String {
    format!("gearbox_monitor_msgs::msg::dds_::{message}_")
}

/// The key of a topic's samples: `<domain>/<topic without its slashes>/<type>/<hash>`.
pub fn data_key(domain: u16, topic: &str, dds_type: &str, hash: &str) -> String {
    format!("{domain}/{}/{dds_type}/{hash}", topic.trim_matches('/'))
}

/// Who a token speaks for: the session, the node's and the entity's ids in it.
#[derive(Debug, Clone, Copy)]
pub struct TokenIds<'a> {
    /// The Zenoh session's id, as Zenoh prints it.
    pub zid: &'a str,
    /// [-]
    pub node: u64,
    /// [-]
    pub entity: u64,
}

/// A node's token (`NN`), in the root enclave.
pub fn node_token(domain: u16, ids: TokenIds, namespace: &str, node: &str) -> String {
    format!(
        "@ros2_lv/{domain}/{}/{}/{}/NN/%/{}/{}",
        ids.zid,
        ids.node,
        ids.entity,
        mangle(namespace),
        mangle(node)
    )
}

/// The fully qualified name of a topic and its type, hash and QoS.
#[derive(Debug, Clone, Copy)]
pub struct TopicInfo<'a> {
    pub topic: &'a str,
    pub dds_type: &'a str,
    pub hash: &'a str,
    pub qos: Qos,
}

/// A publisher's token (`MP`) of node `node` in `namespace`.
pub fn publisher_token(
    domain: u16,
    ids: TokenIds,
    namespace: &str,
    node: &str,
    t: TopicInfo,
) -> String {
    format!(
        "@ros2_lv/{domain}/{}/{}/{}/MP/%/{}/{}/{}/{}/{}/{}",
        ids.zid,
        ids.node,
        ids.entity,
        mangle(namespace),
        mangle(node),
        mangle(t.topic),
        mangle(t.dds_type),
        mangle(t.hash),
        t.qos.chunk()
    )
}

/// A node's namespace and name from its fully qualified name ("/a/b/n" → ("/a/b", "n"),
/// "/n" → ("/", "n")); `None` for a name that is not absolute or ends in `/`.
pub fn split_fqn(fqn: &str) -> Option<(&str, &str)> {
    let (ns, node) = fqn.rsplit_once('/')?;
    if !fqn.starts_with('/') || node.is_empty() {
        return None;
    }
    Some((if ns.is_empty() { "/" } else { ns }, node))
}

#[cfg(test)]
mod tests {
    use super::*;

    // rmw_zenoh's own example (its docs and nano-ros' protocol tests): `0/chatter/
    // std_msgs::msg::dds_::String_/RIHS01_…`, and tokens `@ros2_lv/0/<zid>/0/11/MP/%/%/<node>/
    // %chatter/…`.
    #[test]
    fn keys_are_rmw_zenohs_with_the_site_as_the_first_namespace() {
        let topic = at_site("plant_a", "/line1/gb01/gearbox_monitor/prediction");
        assert_eq!(topic, "/plant_a/line1/gb01/gearbox_monitor/prediction");
        let ty = dds_type("Prediction");
        assert_eq!(ty, "gearbox_monitor_msgs::msg::dds_::Prediction_");
        assert_eq!(
            data_key(0, &topic, &ty, "RIHS01_ab"),
            "0/plant_a/line1/gb01/gearbox_monitor/prediction/gearbox_monitor_msgs::msg::dds_::Prediction_/RIHS01_ab"
        );
        assert_eq!(
            data_key(7, "/chatter", "std_msgs::msg::dds_::String_", "h"),
            "7/chatter/std_msgs::msg::dds_::String_/h"
        );
    }

    #[test]
    fn tokens_mangle_every_name_and_say_the_qos_against_rmws_defaults() {
        let ids = TokenIds {
            zid: "a1b2",
            node: 0,
            entity: 11,
        };
        assert_eq!(
            node_token(0, ids, "/plant_a/line1", "gearbox_monitor"),
            "@ros2_lv/0/a1b2/0/11/NN/%/%plant_a%line1/gearbox_monitor"
        );
        assert_eq!(
            node_token(0, ids, "/", "n"),
            "@ros2_lv/0/a1b2/0/11/NN/%/%/n"
        );
        let t = TopicInfo {
            topic: "/plant_a/gearbox_monitor/alarm",
            dds_type: "gearbox_monitor_msgs::msg::dds_::AlarmState_",
            hash: "RIHS01_00",
            qos: Forwarded::Alarm.qos(),
        };
        assert_eq!(
            publisher_token(0, ids, "/plant_a", "gearbox_monitor", t),
            "@ros2_lv/0/a1b2/0/11/MP/%/%plant_a/gearbox_monitor/%plant_a%gearbox_monitor%alarm/\
             gearbox_monitor_msgs::msg::dds_::AlarmState_/RIHS01_00/:1:,1:,:,:,,"
        );
        // rmw_zenoh's default profile writes nothing but the delimiters; rmw's default depth
        // (10) is not rmw_zenoh's (42), so it is written (as ros2-client's own Zenoh backend
        // writes it too: `encode_qos(&keep_last(10))` is "::,10:,:,:,,").
        let with_depth = |depth| Qos {
            transient_local: false,
            depth,
        };
        assert_eq!(with_depth(42).chunk(), "::,:,:,:,,");
        assert_eq!(with_depth(10).chunk(), "::,10:,:,:,,");
        assert_eq!(Forwarded::Prediction.qos().chunk(), "::,100:,:,:,,");
    }

    #[test]
    fn a_node_name_splits_into_namespace_and_name() {
        assert_eq!(
            split_fqn("/line1/gb01/gearbox_monitor"),
            Some(("/line1/gb01", "gearbox_monitor"))
        );
        assert_eq!(
            split_fqn("/gearbox_monitor"),
            Some(("/", "gearbox_monitor"))
        );
        assert_eq!(split_fqn("gearbox_monitor"), None);
        assert_eq!(split_fqn("/line1/"), None);
    }

    #[test]
    fn every_forwarded_topic_has_a_known_type_with_a_hash() {
        let known = crate::interfaces::Interfaces::known();
        for f in Forwarded::ALL {
            let i = known
                .for_dds_type(&dds_type(f.message()))
                .unwrap_or_else(|| panic!("{f:?}: no interface"));
            assert!(
                i.hash.starts_with("RIHS01_") && i.hash.len() == 71,
                "{}",
                i.hash
            );
        }
    }
}
