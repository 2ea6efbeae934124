//! The ROS interfaces the node speaks, as data: their `.msg`/`.srv` text, their type
//! descriptions and their RIHS01 type hashes (REP 2011), computed here from the text as Jazzy's
//! rosidl computes them (tests/it/node/type_hashes.rs checks every one against the hashes
//! rosidl wrote for the same files). The node puts the hashes on its endpoints and answers
//! `~/get_type_description` from them (docs/design.md §ROS graph).
//!
//! Our own `gearbox_monitor_msgs` are the files of `msg/msg/`; the standard ones are Jazzy's
//! files, copied unchanged into `src/interfaces/defs/` (Apache-2.0, from ros2/rcl_interfaces (composition_interfaces among them),
//! ros2/common_interfaces, ros2/rmw_dds_common; the type hashes depend on them being exact).

pub mod description;
pub mod parse;

use std::collections::BTreeMap;
use std::sync::OnceLock;

pub use description::{
    full_description, type_hash, Field, FieldType, IndividualTypeDescription, TypeDescription,
    TypeSource,
};
pub use parse::{parse_interface, InterfaceKind, ParseError};

/// One interface file: `pkg/kind/name` and its text.
#[derive(Debug, Clone, Copy)]
pub struct Source {
    pub package: &'static str,
    pub kind: InterfaceKind,
    pub name: &'static str,
    pub text: &'static str,
}

impl Source {
    /// `pkg/msg/Name` or `pkg/srv/Name`.
    pub fn type_name(&self) -> String {
        format!("{}/{}/{}", self.package, self.kind.as_str(), self.name)
    }
}

macro_rules! standard {
    ($($pkg:literal $kind:ident $name:literal),* $(,)?) => {
        &[$(Source {
            package: $pkg,
            kind: standard!(@kind $kind),
            name: $name,
            text: include_str!(concat!("defs/", $pkg, "/", stringify!($kind), "/", $name, ".",
                stringify!($kind))),
        }),*]
    };
    (@kind msg) => { InterfaceKind::Msg };
    (@kind srv) => { InterfaceKind::Srv };
}

macro_rules! ours {
    ($($name:literal),* $(,)?) => {
        &[$(Source {
            package: "gearbox_monitor_msgs",
            kind: InterfaceKind::Msg,
            name: $name,
            text: include_str!(concat!("../../msg/msg/", $name, ".msg")),
        }),*]
    };
}

/// Every interface the node uses, and every one those refer to.
pub const SOURCES: &[&[Source]] = &[
    ours!(
        "Alert",
        "AlarmState",
        "Calibration",
        "Diagnosis",
        "DiagnosisHypothesis",
        "Keyphasor",
        "Measurement",
        "OrderTrack",
        "PosteriorSummary",
        "Prediction",
        "ShaftSpeed",
        "UncertainParameter",
        "VectorAlert",
        "Waveform",
    ),
    standard!(
        "builtin_interfaces" msg "Duration",
        "builtin_interfaces" msg "Time",
        "composition_interfaces" srv "ListNodes",
        "composition_interfaces" srv "LoadNode",
        "composition_interfaces" srv "UnloadNode",
        "diagnostic_msgs" msg "DiagnosticArray",
        "diagnostic_msgs" msg "DiagnosticStatus",
        "diagnostic_msgs" msg "KeyValue",
        "lifecycle_msgs" msg "State",
        "lifecycle_msgs" msg "Transition",
        "lifecycle_msgs" msg "TransitionDescription",
        "lifecycle_msgs" msg "TransitionEvent",
        "lifecycle_msgs" srv "ChangeState",
        "lifecycle_msgs" srv "GetAvailableStates",
        "lifecycle_msgs" srv "GetAvailableTransitions",
        "lifecycle_msgs" srv "GetState",
        "rcl_interfaces" msg "FloatingPointRange",
        "rcl_interfaces" msg "IntegerRange",
        "rcl_interfaces" msg "ListParametersResult",
        "rcl_interfaces" msg "Log",
        "rcl_interfaces" msg "Parameter",
        "rcl_interfaces" msg "ParameterDescriptor",
        "rcl_interfaces" msg "ParameterEvent",
        "rcl_interfaces" msg "ParameterType",
        "rcl_interfaces" msg "ParameterValue",
        "rcl_interfaces" msg "SetParametersResult",
        "rcl_interfaces" srv "DescribeParameters",
        "rcl_interfaces" srv "GetParameterTypes",
        "rcl_interfaces" srv "GetParameters",
        "rcl_interfaces" srv "ListParameters",
        "rcl_interfaces" srv "SetParameters",
        "rcl_interfaces" srv "SetParametersAtomically",
        "rmw_dds_common" msg "Gid",
        "rmw_dds_common" msg "NodeEntitiesInfo",
        "rmw_dds_common" msg "ParticipantEntitiesInfo",
        "rosgraph_msgs" msg "Clock",
        "service_msgs" msg "ServiceEventInfo",
        "std_msgs" msg "Empty",
        "std_msgs" msg "Float64",
        "std_msgs" msg "Header",
        "std_srvs" srv "Trigger",
        "type_description_interfaces" msg "Field",
        "type_description_interfaces" msg "FieldType",
        "type_description_interfaces" msg "IndividualTypeDescription",
        "type_description_interfaces" msg "KeyValue",
        "type_description_interfaces" msg "TypeDescription",
        "type_description_interfaces" msg "TypeSource",
        "type_description_interfaces" srv "GetTypeDescription",
    ),
];

/// A type with its full description, its hash and its sources.
#[derive(Debug, Clone)]
pub struct Interface {
    pub description: TypeDescription,
    /// `RIHS01_` and 64 hex digits.
    pub hash: String,
    /// The type's own source and those of every type it refers to, in the description's order.
    pub sources: Vec<TypeSource>,
}

/// Every type of [`SOURCES`] (and the request, response and event types of each service), by
/// name: `pkg/msg/Name`, `pkg/srv/Name`, `pkg/srv/Name_Request`, …
#[derive(Debug, Clone)]
pub struct Interfaces {
    by_name: BTreeMap<String, Interface>,
}

/// Why the interfaces do not build (a test keeps this from happening to [`SOURCES`]).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum InterfacesError {
    #[error(transparent)]
    Parse(#[from] ParseError),
    #[error(transparent)]
    Unknown(#[from] description::UnknownType),
}

impl Interfaces {
    /// The interfaces of `sources`.
    pub fn from_sources(sources: &[Source]) -> Result<Self, InterfacesError> {
        let mut individual = BTreeMap::new();
        let mut own_source = BTreeMap::new();
        for s in sources {
            let types = parse_interface(s.package, s.kind, s.name, s.text)?;
            for (i, t) in types.iter().enumerate() {
                // A service file's text is the service's; its request, response and event
                // types are implicit in it.
                let source = match (s.kind, i) {
                    (InterfaceKind::Msg, _) => ("msg", s.text),
                    (InterfaceKind::Srv, 0) => ("srv", s.text),
                    (InterfaceKind::Srv, _) => ("implicit", ""),
                };
                own_source.insert(t.type_name.clone(), source);
            }
            individual.extend(types.into_iter().map(|t| (t.type_name.clone(), t)));
        }
        let mut by_name = BTreeMap::new();
        for name in individual.keys() {
            let description = full_description(name, &individual)?;
            let sources = std::iter::once(&description.type_description)
                .chain(&description.referenced_type_descriptions)
                .map(|t| {
                    let (encoding, text) = own_source[t.type_name.as_str()];
                    TypeSource {
                        type_name: t.type_name.clone(),
                        encoding: encoding.into(),
                        raw_file_contents: text.into(),
                    }
                })
                .collect();
            let hash = type_hash(&description);
            by_name.insert(
                name.clone(),
                Interface {
                    description,
                    hash,
                    sources,
                },
            );
        }
        Ok(Interfaces { by_name })
    }

    /// The node's interfaces, [`SOURCES`], built once.
    pub fn known() -> &'static Interfaces {
        static KNOWN: OnceLock<Interfaces> = OnceLock::new();
        KNOWN.get_or_init(|| {
            let all: Vec<Source> = SOURCES.iter().flat_map(|s| s.iter().copied()).collect();
            // SOURCES is fixed at compile time and tested: it always builds.
            Interfaces::from_sources(&all).expect("SOURCES build (tested)")
        })
    }

    /// The type `pkg/msg/Name` (or a service's).
    pub fn get(&self, type_name: &str) -> Option<&Interface> {
        self.by_name.get(type_name)
    }

    /// Every type, by name.
    pub fn iter(&self) -> impl Iterator<Item = (&str, &Interface)> {
        self.by_name.iter().map(|(k, v)| (k.as_str(), v))
    }

    /// The type whose hash an endpoint of DDS type `dds_type` carries: `pkg::msg::dds_::Name_`
    /// is `pkg/msg/Name`; a service's `pkg::srv::dds_::Name_Request_` and `Name_Response_` are
    /// both the service `pkg/srv/Name`, as rmw has it.
    pub fn for_dds_type(&self, dds_type: &str) -> Option<&Interface> {
        self.by_name.get(&ros_type_name(dds_type)?)
    }
}

/// The ROS type name of a DDS type name (`std_msgs::msg::dds_::Empty_` → `std_msgs/msg/Empty`;
/// `…::srv::dds_::Name_Request_` → `…/srv/Name`).
pub fn ros_type_name(dds_type: &str) -> Option<String> {
    let mut parts = dds_type.split("::");
    let (pkg, kind, dds, name) = (parts.next()?, parts.next()?, parts.next()?, parts.next()?);
    if dds != "dds_" || parts.next().is_some() {
        return None;
    }
    let name = name.strip_suffix('_')?;
    let name = match kind {
        "msg" => name,
        "srv" => name
            .strip_suffix("_Request")
            .or_else(|| name.strip_suffix("_Response"))?,
        _ => return None,
    };
    Some(format!("{pkg}/{kind}/{name}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_source_parses_and_every_type_it_refers_to_is_known() {
        let all: Vec<Source> = SOURCES.iter().flat_map(|s| s.iter().copied()).collect();
        let i = Interfaces::from_sources(&all).unwrap();
        // Each service is four types.
        let services = all.iter().filter(|s| s.kind == InterfaceKind::Srv).count();
        assert_eq!(i.iter().count(), all.len() + 3 * services);
        for (name, t) in i.iter() {
            assert_eq!(t.description.type_description.type_name, name);
            assert_eq!(
                t.sources.len(),
                1 + t.description.referenced_type_descriptions.len()
            );
        }
        // Leaving a referenced type out is an error that names it.
        let without_time: Vec<Source> = all.into_iter().filter(|s| s.name != "Time").collect();
        let err = Interfaces::from_sources(&without_time).unwrap_err();
        assert!(
            err.to_string().contains("builtin_interfaces/msg/Time"),
            "{err}"
        );
    }

    #[test]
    fn the_hash_of_std_msgs_empty_is_the_published_one() {
        // std_msgs/msg/Empty as Jazzy publishes it (its share/std_msgs/msg/Empty.json).
        let h = &Interfaces::known().get("std_msgs/msg/Empty").unwrap().hash;
        assert_eq!(
            h,
            "RIHS01_20b625256f32d5dbc0d04fee44f43c41e51c70d3502f84b4a08e7a9c26a96312"
        );
    }

    #[test]
    fn dds_type_names_map_to_ros_types_and_a_service_endpoint_to_its_service() {
        assert_eq!(
            ros_type_name("std_msgs::msg::dds_::Empty_").as_deref(),
            Some("std_msgs/msg/Empty")
        );
        let k = Interfaces::known();
        let name = |i: &Interface| i.description.type_description.type_name.clone();
        let req = k
            .for_dds_type("rcl_interfaces::srv::dds_::GetParameters_Request_")
            .unwrap();
        let resp = k
            .for_dds_type("rcl_interfaces::srv::dds_::GetParameters_Response_")
            .unwrap();
        assert_eq!(
            (name(req), name(resp)),
            ("rcl_interfaces/srv/GetParameters".into(), name(req))
        );
        assert_eq!(
            resp.hash,
            k.get("rcl_interfaces/srv/GetParameters").unwrap().hash
        );
        for bad in [
            "std_msgs/msg/Empty",
            "std_msgs::msg::Empty_",
            "a::action::dds_::X_",
            "",
        ] {
            assert_eq!(ros_type_name(bad), None, "{bad}");
        }
        assert!(k.for_dds_type("nosuch_msgs::msg::dds_::Thing_").is_none());
    }
}
