//! The two XML documents of DDS Security that a keystore signs: the domain's governance (sros2's
//! default: no unauthenticated participants, discovery and liveliness encrypted, every topic
//! access-controlled and encrypted) and an enclave's permissions (a grant to the enclave's subject
//! name, allowing topics by their DDS names, default DENY). Pure text; [`super::keystore`] signs.
//!
//! ROS names map to DDS topic names as rmw does: a topic `/shaft_speed` is `rt/shaft_speed`; a
//! service `/gm/acknowledge` is `rq/gm/acknowledgeRequest` and `rr/gm/acknowledgeReply`.

/// Topics every ROS 2 participant made by ros2-client writes or reads, whatever the policy: the
/// graph (`ros_discovery_info`), parameter events and the log.
const GRAPH_PUBLISH: [&str; 3] = ["ros_discovery_info", "rt/parameter_events", "rt/rosout"];
const GRAPH_SUBSCRIBE: [&str; 1] = ["ros_discovery_info"];

/// What an enclave may do, in ROS names.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Rules {
    /// Every topic and service (sros2's default policy for a new enclave).
    AllowAll,
    /// Only these, besides the graph topics every node needs.
    Listed {
        /// Topics it may publish.
        publish: Vec<String>,
        /// Topics it may subscribe to.
        subscribe: Vec<String>,
        /// Services it may call.
        call: Vec<String>,
        /// Services it may serve.
        serve: Vec<String>,
    },
}

/// A permissions grant.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Grant {
    /// The enclave's name, which is its certificate's common name (`/gearbox_monitor`).
    pub enclave: String,
    /// DDS domain the grant is for [-].
    pub domain: u16,
    /// Validity, as `YYYY-MM-DDThh:mm:ss` UTC: the certificate's.
    pub not_before: String,
    pub not_after: String,
    pub rules: Rules,
}

/// Why a name cannot go into a permissions document.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{what} `{name}`: {reason}")]
pub struct PolicyError {
    pub what: &'static str,
    pub name: String,
    pub reason: String,
}

/// Checks a ROS name (wildcards `*`, `?` allowed) for a permissions document.
fn check(what: &'static str, name: &str) -> Result<(), PolicyError> {
    let bad = |reason: &str| PolicyError {
        what,
        name: name.into(),
        reason: reason.into(),
    };
    if !name.starts_with('/') {
        return Err(bad("must be an absolute ROS name (starts with /)"));
    }
    if let Some(c) = name
        .chars()
        .find(|c| !(c.is_ascii_alphanumeric() || "_/*?".contains(*c)))
    {
        return Err(bad(&format!(
            "`{c}` is not allowed (letters, digits, _, / and the wildcards * ?)"
        )));
    }
    Ok(())
}

/// The DDS topic names (publish, subscribe) these rules allow, sorted, without repeats.
pub fn dds_topics(rules: &Rules) -> Result<(Vec<String>, Vec<String>), PolicyError> {
    let (mut publish, mut subscribe): (Vec<String>, Vec<String>) = match rules {
        Rules::AllowAll => {
            let all = vec!["rq/*Request".into(), "rr/*Reply".into(), "rt/*".into()];
            (all.clone(), all)
        }
        Rules::Listed {
            publish: p,
            subscribe: s,
            call,
            serve,
        } => {
            let (mut pb, mut sb) = (Vec::new(), Vec::new());
            for t in p {
                check("topic to publish", t)?;
                pb.push(format!("rt{t}"));
            }
            for t in s {
                check("topic to subscribe to", t)?;
                sb.push(format!("rt{t}"));
            }
            for c in call {
                check("service to call", c)?;
                pb.push(format!("rq{c}Request"));
                sb.push(format!("rr{c}Reply"));
            }
            for c in serve {
                check("service to serve", c)?;
                pb.push(format!("rr{c}Reply"));
                sb.push(format!("rq{c}Request"));
            }
            (pb, sb)
        }
    };
    publish.extend(GRAPH_PUBLISH.iter().map(|s| s.to_string()));
    subscribe.extend(GRAPH_SUBSCRIBE.iter().map(|s| s.to_string()));
    for v in [&mut publish, &mut subscribe] {
        v.sort();
        v.dedup();
    }
    Ok((publish, subscribe))
}

/// The permissions document of `grant` (OMG DDS Security 1.1, omg_shared_ca_permissions.xsd), as
/// sros2's permissions.xsl lays it out.
pub fn permissions_xml(grant: &Grant) -> Result<String, PolicyError> {
    let (publish, subscribe) = dds_topics(&grant.rules)?;
    let list = |ts: &[String]| {
        ts.iter()
            .map(|t| format!("            <topic>{t}</topic>\n"))
            .collect::<String>()
    };
    Ok(format!(
        r#"<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_permissions.xsd">
  <permissions>
    <grant name="{enclave}">
      <subject_name>CN={enclave}</subject_name>
      <validity>
        <not_before>{nb}</not_before>
        <not_after>{na}</not_after>
      </validity>
      <allow_rule>
        <domains>
          <id>{domain}</id>
        </domains>
        <publish>
          <topics>
{publish}          </topics>
        </publish>
        <subscribe>
          <topics>
{subscribe}          </topics>
        </subscribe>
      </allow_rule>
      <default>DENY</default>
    </grant>
  </permissions>
</dds>
"#,
        enclave = grant.enclave,
        nb = grant.not_before,
        na = grant.not_after,
        domain = grant.domain,
        publish = list(&publish),
        subscribe = list(&subscribe),
    ))
}

/// How a domain's traffic is protected, beyond authentication and access control (which both
/// kinds enforce: no unauthenticated participant joins, every topic is access-controlled).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Protection {
    /// sros2's default governance: discovery, liveliness and data encrypted, RTPS messages signed.
    #[default]
    Encrypt,
    /// Everything signed (AES-GMAC), nothing encrypted: a participant without the keys can neither
    /// forge nor alter a message, but can read it (a packet capture stays legible).
    Sign,
    /// No cryptographic transform: only authenticated participants whose permissions grant a
    /// topic are matched on it, but the bytes on the wire are in clear and unprotected.
    None,
}

impl Protection {
    fn kinds(self) -> (&'static str, &'static str) {
        match self {
            Protection::Encrypt => ("ENCRYPT", "SIGN"),
            Protection::Sign => ("SIGN", "SIGN"),
            Protection::None => ("NONE", "NONE"),
        }
    }
}

/// The governance document for `domain`: sros2's default (policy/defaults/dds/governance.xml)
/// under [`Protection::Encrypt`]; the same rules with every protection kind SIGN, or NONE, under
/// the other two.
pub fn governance_xml(domain: u16, protection: Protection) -> String {
    let (e, rtps) = protection.kinds();
    format!(
        r#"<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_governance.xsd">
  <domain_access_rules>
    <domain_rule>
      <domains>
        <id>{domain}</id>
      </domains>
      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>
      <enable_join_access_control>true</enable_join_access_control>
      <discovery_protection_kind>{e}</discovery_protection_kind>
      <liveliness_protection_kind>{e}</liveliness_protection_kind>
      <rtps_protection_kind>{rtps}</rtps_protection_kind>
      <topic_access_rules>
        <topic_rule>
          <topic_expression>*</topic_expression>
          <enable_discovery_protection>true</enable_discovery_protection>
          <enable_liveliness_protection>true</enable_liveliness_protection>
          <enable_read_access_control>true</enable_read_access_control>
          <enable_write_access_control>true</enable_write_access_control>
          <metadata_protection_kind>{e}</metadata_protection_kind>
          <data_protection_kind>{e}</data_protection_kind>
        </topic_rule>
      </topic_access_rules>
    </domain_rule>
  </domain_access_rules>
</dds>
"#
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn s(v: &[&str]) -> Vec<String> {
        v.iter().map(|x| x.to_string()).collect()
    }

    #[test]
    fn ros_names_map_to_dds_topics_as_rmw_names_them() {
        let (p, s_) = dds_topics(&Rules::Listed {
            publish: s(&["/shaft_speed"]),
            subscribe: s(&["/gearbox_monitor/prediction"]),
            call: s(&["/gearbox_monitor/acknowledge"]),
            serve: vec![],
        })
        .unwrap();
        assert_eq!(
            p,
            s(&[
                "ros_discovery_info",
                "rq/gearbox_monitor/acknowledgeRequest",
                "rt/parameter_events",
                "rt/rosout",
                "rt/shaft_speed"
            ])
        );
        assert_eq!(
            s_,
            s(&[
                "ros_discovery_info",
                "rr/gearbox_monitor/acknowledgeReply",
                "rt/gearbox_monitor/prediction"
            ])
        );
        let (p, _) = dds_topics(&Rules::AllowAll).unwrap();
        assert!(p.contains(&"rt/*".to_string()) && p.contains(&"rq/*Request".to_string()));
    }

    #[test]
    fn names_that_could_break_the_document_are_refused() {
        for bad in ["shaft_speed", "/a<b", "/a&b", "/a\"b", "/a b"] {
            let e = dds_topics(&Rules::Listed {
                publish: s(&[bad]),
                subscribe: vec![],
                call: vec![],
                serve: vec![],
            })
            .unwrap_err();
            assert_eq!(e.name, bad);
            assert!(e.to_string().contains("topic to publish"), "{e}");
        }
    }

    #[test]
    fn the_permissions_document_grants_to_the_enclave_and_denies_the_rest() {
        let x = permissions_xml(&Grant {
            enclave: "/gm".into(),
            domain: 7,
            not_before: "2026-01-01T00:00:00".into(),
            not_after: "2036-01-01T00:00:00".into(),
            rules: Rules::AllowAll,
        })
        .unwrap();
        for part in [
            "<grant name=\"/gm\">",
            "<subject_name>CN=/gm</subject_name>",
            "<id>7</id>",
            "<topic>rt/*</topic>",
            "<default>DENY</default>",
            "<not_after>2036-01-01T00:00:00</not_after>",
        ] {
            assert!(x.contains(part), "{part} in {x}");
        }
        let g = governance_xml(7, Protection::Encrypt);
        assert!(g.contains("<allow_unauthenticated_participants>false"));
        assert!(
            g.contains("<data_protection_kind>ENCRYPT<")
                && g.contains("<rtps_protection_kind>SIGN<")
        );
        let g = governance_xml(7, Protection::Sign);
        assert!(
            g.contains("<data_protection_kind>SIGN<") && !g.contains("ENCRYPT"),
            "{g}"
        );
        let g = governance_xml(7, Protection::None);
        assert!(g.contains("<allow_unauthenticated_participants>false"));
        assert!(g.contains("<enable_read_access_control>true<"));
        assert!(!g.contains("ENCRYPT") && !g.contains("SIGN"), "{g}");
    }
}
