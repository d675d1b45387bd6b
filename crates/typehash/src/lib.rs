//! REP 2016 type hashes (`RIHS01_<sha256 hex>`) of ROS 2 interfaces, computed from their
//! `.msg` / `.srv` text exactly as `rosidl_generator_type_description` does: the type
//! description (the type's fields, each with type id, capacity, string capacity and
//! nested type name, plus the sorted descriptions of every type it references) as
//! compact JSON with `", "` / `": "` separators, default values left out, hashed with
//! SHA-256.
//!
//! ROS 2 Jazzy endpoints announce it in their USER_DATA as `typehash=RIHS01_…;`; rmw
//! warns about every endpoint that carries none. [`Registry::standard`] holds the
//! interfaces this project's nodes use (copies of the upstream definitions in
//! `interfaces/`, and `msg/` of this repository); [`Registry::user_data_for_dds_type`]
//! gives the USER_DATA string for a DDS type name. Pure: no I/O.

mod msg;
mod sha256;

use std::collections::{BTreeMap, BTreeSet};

pub use sha256::{hex, sha256};

/// A definition could not be read or a type is unknown.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum Error {
    #[error("interface syntax: {0}")]
    Syntax(String),
    #[error("unknown type `{0}` (not in the registry)")]
    Unknown(String),
    #[error("type `{0}` defined twice")]
    Duplicate(String),
}

/// type_description_interfaces/msg/FieldType.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FieldType {
    pub type_id: u8,
    pub capacity: u64,
    pub string_capacity: u64,
    /// `pkg/msg/Type` for nested types, empty otherwise.
    pub nested_type_name: String,
}

/// type_description_interfaces/msg/Field (without its default value: not hashed).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Field {
    pub name: String,
    pub field_type: FieldType,
}

/// type_description_interfaces/msg/IndividualTypeDescription.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Individual {
    /// `pkg/msg/Type`, `pkg/srv/Type`, `pkg/srv/Type_Request`, …
    pub type_name: String,
    pub fields: Vec<Field>,
}

/// Individual type descriptions by type name.
#[derive(Debug, Clone, Default)]
pub struct Registry {
    types: BTreeMap<String, Vec<Field>>,
}

macro_rules! embedded {
    ($($pkg:literal $kind:literal $name:literal),* $(,)?) => {
        &[$(($pkg, $kind, $name, include_str!(concat!("../interfaces/", $pkg, "/", $kind, "/", $name, ".", $kind)))),*]
    };
}

/// Upstream definitions (ROS 2 Jazzy, see interfaces/README.md): package, kind, name, text.
const STANDARD: &[(&str, &str, &str, &str)] = embedded![
    "builtin_interfaces" "msg" "Time", "builtin_interfaces" "msg" "Duration",
    "std_msgs" "msg" "Header", "std_msgs" "msg" "Float64", "std_msgs" "msg" "Empty",
    "std_msgs" "msg" "Float64MultiArray", "std_msgs" "msg" "MultiArrayLayout",
    "std_msgs" "msg" "MultiArrayDimension",
    "geometry_msgs" "msg" "Point", "geometry_msgs" "msg" "PointStamped", "geometry_msgs" "msg" "Vector3",
    "geometry_msgs" "msg" "Wrench", "geometry_msgs" "msg" "WrenchStamped",
    "sensor_msgs" "msg" "JointState",
    "diagnostic_msgs" "msg" "DiagnosticArray", "diagnostic_msgs" "msg" "DiagnosticStatus",
    "diagnostic_msgs" "msg" "KeyValue",
    "rosgraph_msgs" "msg" "Clock",
    "service_msgs" "msg" "ServiceEventInfo",
    "std_srvs" "srv" "Trigger",
    "rcl_interfaces" "msg" "Log", "rcl_interfaces" "msg" "ParameterEvent", "rcl_interfaces" "msg" "Parameter",
    "rcl_interfaces" "msg" "ParameterValue", "rcl_interfaces" "msg" "ParameterDescriptor",
    "rcl_interfaces" "msg" "FloatingPointRange", "rcl_interfaces" "msg" "IntegerRange",
    "rcl_interfaces" "msg" "ListParametersResult", "rcl_interfaces" "msg" "SetParametersResult",
    "rcl_interfaces" "srv" "DescribeParameters", "rcl_interfaces" "srv" "GetParameterTypes",
    "rcl_interfaces" "srv" "GetParameters", "rcl_interfaces" "srv" "ListParameters",
    "rcl_interfaces" "srv" "SetParameters", "rcl_interfaces" "srv" "SetParametersAtomically",
    "rmw_dds_common" "msg" "Gid", "rmw_dds_common" "msg" "NodeEntitiesInfo",
    "rmw_dds_common" "msg" "ParticipantEntitiesInfo",
    "lifecycle_msgs" "msg" "State", "lifecycle_msgs" "msg" "Transition",
    "lifecycle_msgs" "msg" "TransitionDescription", "lifecycle_msgs" "msg" "TransitionEvent",
    "lifecycle_msgs" "srv" "ChangeState", "lifecycle_msgs" "srv" "GetState",
    "lifecycle_msgs" "srv" "GetAvailableStates", "lifecycle_msgs" "srv" "GetAvailableTransitions",
];

/// This repository's interface package (msg/).
const OWN: &[(&str, &str, &str, &str)] = &[
    ("hybrid_smc_msgs", "msg", "HybridSetpoint", include_str!("../../../msg/msg/HybridSetpoint.msg")),
    ("hybrid_smc_msgs", "msg", "ControllerState", include_str!("../../../msg/msg/ControllerState.msg")),
];

impl Registry {
    /// An empty registry.
    pub fn new() -> Self {
        Self::default()
    }

    /// The interfaces the project's nodes announce: the standard ones they use and
    /// `hybrid_smc_msgs`.
    /// (Err only if an embedded definition does not parse: tested.)
    pub fn standard() -> Result<Self, Error> {
        let mut r = Self::new();
        for (pkg, kind, name, text) in STANDARD.iter().chain(OWN) {
            if *kind == "srv" {
                r.add_srv(pkg, name, text)?
            } else {
                r.add_msg(pkg, name, text)?
            }
        }
        Ok(r)
    }

    fn insert(&mut self, list: Vec<Individual>) -> Result<(), Error> {
        if let Some(d) = list.iter().find(|i| self.types.contains_key(&i.type_name)) {
            return Err(Error::Duplicate(d.type_name.clone()));
        }
        for i in list {
            self.types.insert(i.type_name, i.fields);
        }
        Ok(())
    }

    /// Adds `pkg/msg/name` from its `.msg` text.
    pub fn add_msg(&mut self, pkg: &str, name: &str, text: &str) -> Result<(), Error> {
        self.insert(msg::parse_msg(pkg, name, text)?)
    }

    /// Adds `pkg/srv/name` and its `_Request`, `_Response`, `_Event` from its `.srv` text.
    pub fn add_srv(&mut self, pkg: &str, name: &str, text: &str) -> Result<(), Error> {
        self.insert(msg::parse_srv(pkg, name, text)?)
    }

    /// Every type name known.
    pub fn type_names(&self) -> impl Iterator<Item = &str> {
        self.types.keys().map(String::as_str)
    }

    /// The type and, sorted by name, every type it references (transitively).
    pub fn description(&self, type_name: &str) -> Result<(Individual, Vec<Individual>), Error> {
        let get = |n: &str| self.types.get(n).ok_or_else(|| Error::Unknown(n.to_string()));
        let top = Individual { type_name: type_name.to_string(), fields: get(type_name)?.clone() };
        let mut seen = BTreeSet::new();
        let mut queue: Vec<String> = nested(&top.fields);
        while let Some(n) = queue.pop() {
            if seen.insert(n.clone()) {
                queue.extend(nested(get(&n)?));
            }
        }
        let refs = seen.into_iter().map(|n| Ok(Individual { fields: get(&n)?.clone(), type_name: n })).collect::<Result<_, Error>>()?;
        Ok((top, refs))
    }

    /// The JSON that is hashed (rosidl_generator_type_description.calculate_type_hash).
    pub fn hashable_json(&self, type_name: &str) -> Result<String, Error> {
        let (top, refs) = self.description(type_name)?;
        let mut s = String::from("{\"type_description\": ");
        individual_json(&mut s, &top);
        s.push_str(", \"referenced_type_descriptions\": [");
        for (i, r) in refs.iter().enumerate() {
            if i > 0 {
                s.push_str(", ");
            }
            individual_json(&mut s, r);
        }
        s.push_str("]}");
        Ok(s)
    }

    /// `RIHS01_<64 hex>` of `pkg/msg/Type` (or `pkg/srv/Type…`).
    pub fn hash(&self, type_name: &str) -> Result<String, Error> {
        Ok(format!("RIHS01_{}", hex(&sha256(self.hashable_json(type_name)?.as_bytes()))))
    }

    /// The hash of the type a DDS type name carries (`pkg::msg::dds_::Type_`,
    /// `pkg::srv::dds_::Type_Request_`), `None` if not a ROS type or unknown.
    pub fn hash_for_dds_type(&self, dds_type: &str) -> Option<String> {
        self.hash(&ros_type_name(dds_type)?).ok()
    }

    /// The USER_DATA a ROS 2 Jazzy endpoint of this DDS type announces:
    /// `typehash=RIHS01_<hex>;` (rmw_dds_common::encode_type_hash_for_user_data_qos).
    pub fn user_data_for_dds_type(&self, dds_type: &str) -> Option<String> {
        self.hash_for_dds_type(dds_type).map(|h| format!("typehash={h};"))
    }
}

fn nested(fields: &[Field]) -> Vec<String> {
    fields.iter().map(|f| &f.field_type.nested_type_name).filter(|n| !n.is_empty()).cloned().collect()
}

/// `pkg::msg::dds_::Type_` → `pkg/msg/Type` (the ROS type of a DDS type name).
pub fn ros_type_name(dds_type: &str) -> Option<String> {
    let mut it = dds_type.split("::");
    let (pkg, kind, dds, name) = (it.next()?, it.next()?, it.next()?, it.next()?);
    if it.next().is_some() || dds != "dds_" || !matches!(kind, "msg" | "srv" | "action") || pkg.is_empty() {
        return None;
    }
    let name = name.strip_suffix('_').filter(|n| !n.is_empty())?;
    Some(format!("{pkg}/{kind}/{name}"))
}

fn json_string(s: &mut String, v: &str) {
    s.push('"');
    for c in v.chars() {
        match c {
            '"' => s.push_str("\\\""),
            '\\' => s.push_str("\\\\"),
            c if (c as u32) < 0x20 || (c as u32) > 0x7e => s.push_str(&format!("\\u{:04x}", c as u32)),
            c => s.push(c),
        }
    }
    s.push('"');
}

fn individual_json(s: &mut String, i: &Individual) {
    s.push_str("{\"type_name\": ");
    json_string(s, &i.type_name);
    s.push_str(", \"fields\": [");
    for (k, f) in i.fields.iter().enumerate() {
        if k > 0 {
            s.push_str(", ");
        }
        s.push_str("{\"name\": ");
        json_string(s, &f.name);
        let t = &f.field_type;
        s.push_str(&format!(
            ", \"type\": {{\"type_id\": {}, \"capacity\": {}, \"string_capacity\": {}, \"nested_type_name\": ",
            t.type_id, t.capacity, t.string_capacity
        ));
        json_string(s, &t.nested_type_name);
        s.push_str("}}");
    }
    s.push_str("]}");
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dds_names_map_to_ros_names() {
        assert_eq!(ros_type_name("sensor_msgs::msg::dds_::JointState_").as_deref(), Some("sensor_msgs/msg/JointState"));
        assert_eq!(ros_type_name("std_srvs::srv::dds_::Trigger_Request_").as_deref(), Some("std_srvs/srv/Trigger_Request"));
        assert_eq!(ros_type_name("DCPSParticipant"), None);
        assert_eq!(ros_type_name("a::msg::dds_::_"), None);
        assert_eq!(ros_type_name("a::b::dds_::T_"), None);
    }

    #[test]
    fn field_types_follow_rosidl() {
        let f = |t: &str| msg::field_type("p", t, t).unwrap();
        assert_eq!((f("float64[]").type_id, f("float64[]").capacity), (155, 0));
        assert_eq!((f("char[16]").type_id, f("char[16]").capacity), (51, 16));
        let b = f("string<=256");
        assert_eq!((b.type_id, b.string_capacity), (21, 256));
        let n = f("Gid[<=3]");
        assert_eq!((n.type_id, n.capacity, n.nested_type_name.as_str()), (97, 3, "p/msg/Gid"));
        assert_eq!(f("Header").nested_type_name, "std_msgs/msg/Header");
        assert_eq!(f("builtin_interfaces/Time").nested_type_name, "builtin_interfaces/msg/Time");
        assert!(msg::field_type("p", "float64[x]", "").is_err());
        assert!(msg::field_type("p", "a/b/c", "").is_err());
    }

    #[test]
    fn constants_and_defaults_are_not_fields() {
        let f = msg::fields("p", "uint8 A=1 # c\nbool x false\n  # only a comment\nstring s\n").unwrap();
        assert_eq!(f.iter().map(|f| f.name.as_str()).collect::<Vec<_>>(), ["x", "s"]);
        let e = msg::fields("p", "# nothing\nuint8 K=3\n").unwrap();
        assert_eq!(e[0].name, "structure_needs_at_least_one_member");
    }

    #[test]
    fn unknown_references_are_errors() {
        let mut r = Registry::new();
        r.add_msg("p", "A", "q/B b\n").unwrap();
        assert_eq!(r.hash("p/msg/A"), Err(Error::Unknown("q/msg/B".into())));
        assert_eq!(r.add_msg("p", "A", "int8 x\n"), Err(Error::Duplicate("p/msg/A".into())));
    }

    #[test]
    fn every_embedded_type_hashes() {
        let r = Registry::standard().unwrap();
        let names: Vec<String> = r.type_names().map(str::to_string).collect();
        assert!(names.len() > 50, "{}", names.len());
        for n in names {
            let h = r.hash(&n).unwrap();
            assert!(h.starts_with("RIHS01_") && h.len() == 71, "{n}: {h}");
        }
    }
}
