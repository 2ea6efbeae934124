//! Type hashes and type descriptions, as rcl has them since Iron (REP 2011): every endpoint the
//! Context makes carries its type's RIHS01 hash (`typehash=RIHS01_…;` in USER_DATA, read by
//! `ros2 topic info -v`), and the node serves `~/get_type_description`
//! (`type_description_interfaces/srv/GetTypeDescription`) for the types it uses. The hashes
//! and descriptions come from [`crate::interfaces`].

use std::collections::BTreeMap;
use std::sync::{Arc, Mutex};

use futures::StreamExt;
use ros2_client::dds::TypeHashes;
use ros2_client::{Name, Node, ServiceMapping, ServiceTypeName};
use serde::{Deserialize, Serialize};

use crate::interfaces::{Interface, Interfaces, TypeDescription, TypeSource};
use crate::msgs::KeyValue;

/// The types the node's endpoints use, by hash: what `~/get_type_description` answers for
/// (rcl's node type cache). Filled as the Context makes endpoints.
#[derive(Clone, Default)]
pub struct TypesInUse {
    by_hash: Arc<Mutex<BTreeMap<String, &'static Interface>>>,
}

impl TypesInUse {
    /// The Context's lookup: the hash of a DDS type name, recording the type as in use.
    pub fn lookup(&self) -> TypeHashes {
        let by_hash = self.by_hash.clone();
        Arc::new(move |dds_type: &str| {
            let i = Interfaces::known().for_dds_type(dds_type)?;
            by_hash
                .lock()
                .unwrap_or_else(|e| e.into_inner())
                .insert(i.hash.clone(), i);
            Some(i.hash.clone())
        })
    }

    /// The answer to a request, as rcl gives it.
    pub fn answer(&self, req: &GetTypeDescriptionRequest) -> GetTypeDescriptionResponse {
        let fail = |why: &str| GetTypeDescriptionResponse {
            successful: false,
            failure_reason: why.into(),
            ..GetTypeDescriptionResponse::default()
        };
        if !is_rihs01(&req.type_hash) {
            return fail("Failed to parse type hash");
        }
        let found = self
            .by_hash
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .get(&req.type_hash)
            .copied();
        let Some(i) = found else {
            return fail("Type not currently in use by this node");
        };
        if !req.type_name.is_empty() && req.type_name != i.description.type_description.type_name {
            return fail("Type name does not match the type of this hash");
        }
        GetTypeDescriptionResponse {
            successful: true,
            failure_reason: String::new(),
            type_description: i.description.clone(),
            type_sources: if req.include_type_sources {
                i.sources.clone()
            } else {
                Vec::new()
            },
            extra_information: Vec::new(),
        }
    }
}

fn is_rihs01(h: &str) -> bool {
    h.strip_prefix("RIHS01_").is_some_and(|hex| {
        hex.len() == 64
            && hex
                .bytes()
                .all(|b| b.is_ascii_digit() || (b'a'..=b'f').contains(&b))
    })
}

/// `type_description_interfaces/srv/GetTypeDescription` request.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct GetTypeDescriptionRequest {
    pub type_name: String,
    pub type_hash: String,
    pub include_type_sources: bool,
}

/// `type_description_interfaces/srv/GetTypeDescription` response.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct GetTypeDescriptionResponse {
    pub successful: bool,
    pub failure_reason: String,
    pub type_description: TypeDescription,
    pub type_sources: Vec<TypeSource>,
    /// `type_description_interfaces/msg/KeyValue[]`: the same two strings as
    /// diagnostic_msgs' KeyValue, so the same bytes.
    pub extra_information: Vec<KeyValue>,
}

impl ros2_client::Message for GetTypeDescriptionRequest {}
impl ros2_client::Message for GetTypeDescriptionResponse {}

/// Serves `<fqn>/get_type_description` on `node` from `types` (no event loop: the answer
/// depends on nothing else). An error names the service.
pub fn serve_type_description(
    node: &mut Node,
    fqn: &str,
    types: TypesInUse,
) -> Result<tokio::task::JoinHandle<()>, String> {
    let name = format!("{}/get_type_description", fqn.trim_end_matches('/'));
    let n = Name::parse(&name).map_err(|e| format!("service name {name}: {e:?}"))?;
    let ty = ServiceTypeName::new("type_description_interfaces", "GetTypeDescription");
    let qos = crate::host::qos::reliable_qos(10);
    let server = node
        .create_server::<GetTypeDescriptionRequest, GetTypeDescriptionResponse>(
            ServiceMapping::Enhanced,
            &n,
            &ty,
            qos.clone(),
            qos,
        )
        .map_err(|e| format!("service {name}: {e:?}"))?;
    Ok(tokio::task::spawn_local(async move {
        let mut requests = std::pin::pin!(server.receive_request_stream());
        while let Some(r) = requests.next().await {
            let Ok((id, req)) = r else { continue };
            crate::host::service::respond(&server, id, types.answer(&req)).await;
        }
    }))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn request(type_name: &str, type_hash: &str, sources: bool) -> GetTypeDescriptionRequest {
        GetTypeDescriptionRequest {
            type_name: type_name.into(),
            type_hash: type_hash.into(),
            include_type_sources: sources,
        }
    }

    #[test]
    fn only_the_types_of_the_nodes_endpoints_are_described() {
        let types = TypesInUse::default();
        let lookup = types.lookup();
        let prediction = lookup("gearbox_monitor_msgs::msg::dds_::Prediction_").unwrap();
        let params = lookup("rcl_interfaces::srv::dds_::GetParameters_Request_").unwrap();
        assert!(lookup("nosuch::msg::dds_::Thing_").is_none());
        let r = types.answer(&request(
            "gearbox_monitor_msgs/msg/Prediction",
            &prediction,
            true,
        ));
        assert!(r.successful, "{}", r.failure_reason);
        let d = &r.type_description;
        assert_eq!(
            d.type_description.type_name,
            "gearbox_monitor_msgs/msg/Prediction"
        );
        assert_eq!(
            r.type_sources.len(),
            1 + d.referenced_type_descriptions.len()
        );
        assert_eq!(r.type_sources[0].encoding, "msg");
        assert!(r.type_sources[0].raw_file_contents.contains("float64"));
        // Without sources; a service by its hash.
        let r = types.answer(&request("", &params, false));
        assert!(r.successful && r.type_sources.is_empty());
        assert_eq!(
            r.type_description.type_description.type_name,
            "rcl_interfaces/srv/GetParameters"
        );
        // A known type no endpoint uses, a malformed hash, a name that is not the hash's.
        let time = &Interfaces::known()
            .get("builtin_interfaces/msg/Time")
            .unwrap()
            .hash;
        let r = types.answer(&request("builtin_interfaces/msg/Time", time, false));
        assert_eq!(
            (r.successful, r.failure_reason.as_str()),
            (false, "Type not currently in use by this node")
        );
        let r = types.answer(&request("x", "RIHS01_xyz", false));
        assert_eq!(r.failure_reason, "Failed to parse type hash");
        let r = types.answer(&request("std_msgs/msg/Empty", &prediction, false));
        assert!(!r.successful);
    }
}
