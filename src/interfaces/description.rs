//! Type descriptions and their RIHS01 hash (REP 2011), as `type_description_interfaces` defines
//! them: the structs are that package's messages (CDR is positional: fields in `.msg` order), so
//! the same values answer `~/get_type_description` and are hashed.

use std::collections::{BTreeMap, BTreeSet};

use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

/// `type_description_interfaces/msg/FieldType`.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct FieldType {
    /// FieldType's `FIELD_TYPE_*` id: the value type, plus 48 for an array, 96 for a bounded
    /// and 144 for an unbounded sequence.
    pub type_id: u8,
    /// The array size or the sequence bound (0: none).
    pub capacity: u64,
    /// A bounded string's bound (0: none).
    pub string_capacity: u64,
    /// A nested type's name, `pkg/msg/Name` (empty for a primitive).
    pub nested_type_name: String,
}

/// `type_description_interfaces/msg/Field`.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct Field {
    pub name: String,
    #[serde(rename = "type")]
    pub field_type: FieldType,
    /// The default value as text, empty without one (not hashed).
    pub default_value: String,
}

/// `type_description_interfaces/msg/IndividualTypeDescription`.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct IndividualTypeDescription {
    /// `pkg/msg/Name`, `pkg/srv/Name`, `pkg/srv/Name_Request`, …
    pub type_name: String,
    pub fields: Vec<Field>,
}

/// `type_description_interfaces/msg/TypeDescription`: a type and every type it refers to,
/// directly or not, sorted by name.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct TypeDescription {
    pub type_description: IndividualTypeDescription,
    pub referenced_type_descriptions: Vec<IndividualTypeDescription>,
}

/// `type_description_interfaces/msg/TypeSource`.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct TypeSource {
    pub type_name: String,
    /// `msg`, `srv`, or `implicit` for the types a service file defines without text of their own.
    pub encoding: String,
    pub raw_file_contents: String,
}

/// A nested type that no known interface defines.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{referenced_by} refers to {missing}, which no known interface defines")]
pub struct UnknownType {
    pub missing: String,
    pub referenced_by: String,
}

/// The full description of `type_name` from the individual descriptions in `known`
/// (rosidl_generator_type_description's `extract_full_type_description`).
pub fn full_description(
    type_name: &str,
    known: &BTreeMap<String, IndividualTypeDescription>,
) -> Result<TypeDescription, UnknownType> {
    let lookup = |name: &str, by: &str| {
        known.get(name).ok_or_else(|| UnknownType {
            missing: name.into(),
            referenced_by: by.into(),
        })
    };
    let top = lookup(type_name, type_name)?;
    let mut referenced = BTreeSet::new();
    let mut queue: Vec<(String, String)> = nested_names(top)
        .map(|n| (n, top.type_name.clone()))
        .collect();
    while let Some((name, by)) = queue.pop() {
        if referenced.insert(name.clone()) {
            let t = lookup(&name, &by)?;
            queue.extend(nested_names(t).map(|n| (n, name.clone())));
        }
    }
    Ok(TypeDescription {
        type_description: top.clone(),
        referenced_type_descriptions: referenced
            .iter()
            .map(|n| known[n.as_str()].clone())
            .collect(),
    })
}

fn nested_names(t: &IndividualTypeDescription) -> impl Iterator<Item = String> + '_ {
    t.fields
        .iter()
        .map(|f| f.field_type.nested_type_name.clone())
        .filter(|n| !n.is_empty())
}

/// The RIHS01 hash of a full description, `RIHS01_` and 64 hex digits: SHA-256 of its JSON
/// without the default values, written as Python's `json.dumps` with `separators=(', ', ': ')`
/// writes it (rosidl_generator_type_description's `calculate_type_hash`; rcl hashes the same
/// text).
pub fn type_hash(description: &TypeDescription) -> String {
    let digest = Sha256::digest(hashable_json(description).as_bytes());
    let hex: String = digest.iter().map(|b| format!("{b:02x}")).collect();
    format!("RIHS01_{hex}")
}

/// The text that is hashed.
pub fn hashable_json(d: &TypeDescription) -> String {
    fn text(s: &str) -> String {
        // ASCII names (rosidl's are identifiers and '/'); serde_json escapes as json.dumps does.
        serde_json::to_string(s).unwrap_or_default()
    }
    fn individual(t: &IndividualTypeDescription) -> String {
        let fields: Vec<String> = t
            .fields
            .iter()
            .map(|f| {
                let ft = &f.field_type;
                format!(
                    "{{\"name\": {}, \"type\": {{\"type_id\": {}, \"capacity\": {}, \
                     \"string_capacity\": {}, \"nested_type_name\": {}}}}}",
                    text(&f.name),
                    ft.type_id,
                    ft.capacity,
                    ft.string_capacity,
                    text(&ft.nested_type_name)
                )
            })
            .collect();
        format!(
            "{{\"type_name\": {}, \"fields\": [{}]}}",
            text(&t.type_name),
            fields.join(", ")
        )
    }
    let referenced: Vec<String> = d
        .referenced_type_descriptions
        .iter()
        .map(individual)
        .collect();
    format!(
        "{{\"type_description\": {}, \"referenced_type_descriptions\": [{}]}}",
        individual(&d.type_description),
        referenced.join(", ")
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn individual(name: &str, nested: &[&str]) -> IndividualTypeDescription {
        IndividualTypeDescription {
            type_name: name.into(),
            fields: nested
                .iter()
                .enumerate()
                .map(|(i, n)| Field {
                    name: format!("f{i}"),
                    field_type: FieldType {
                        type_id: 1,
                        nested_type_name: (*n).into(),
                        ..FieldType::default()
                    },
                    default_value: "7".into(),
                })
                .collect(),
        }
    }

    #[test]
    fn a_full_description_holds_every_type_reached_once_sorted_by_name() {
        let known: BTreeMap<String, IndividualTypeDescription> = [
            individual("p/msg/Top", &["p/msg/B", "p/msg/A"]),
            individual("p/msg/A", &["p/msg/C"]),
            individual("p/msg/B", &["p/msg/C", "p/msg/A"]),
            individual("p/msg/C", &[]),
            individual("p/msg/Unused", &[]),
        ]
        .into_iter()
        .map(|t| (t.type_name.clone(), t))
        .collect();
        let d = full_description("p/msg/Top", &known).unwrap();
        let names: Vec<&str> = d
            .referenced_type_descriptions
            .iter()
            .map(|t| t.type_name.as_str())
            .collect();
        assert_eq!(names, ["p/msg/A", "p/msg/B", "p/msg/C"]);
        let err = full_description(
            "p/msg/B",
            &BTreeMap::from([("p/msg/B".to_string(), known["p/msg/B"].clone())]),
        )
        .unwrap_err();
        assert_eq!(err.referenced_by, "p/msg/B");
    }

    #[test]
    fn the_hashed_text_leaves_out_default_values_and_matches_json_dumps_spacing() {
        let d = TypeDescription {
            type_description: individual("p/msg/T", &["p/msg/U"]),
            referenced_type_descriptions: vec![individual("p/msg/U", &[])],
        };
        let j = hashable_json(&d);
        assert!(!j.contains("default_value"), "{j}");
        assert_eq!(
            j,
            "{\"type_description\": {\"type_name\": \"p/msg/T\", \"fields\": [{\"name\": \"f0\", \
             \"type\": {\"type_id\": 1, \"capacity\": 0, \"string_capacity\": 0, \
             \"nested_type_name\": \"p/msg/U\"}}]}, \"referenced_type_descriptions\": \
             [{\"type_name\": \"p/msg/U\", \"fields\": []}]}"
        );
        // The JSON reads back as the description (defaults aside): it is valid JSON.
        let v: serde_json::Value = serde_json::from_str(&j).unwrap();
        assert_eq!(
            v["type_description"]["fields"][0]["type"]["nested_type_name"],
            "p/msg/U"
        );
        // SHA-256 of the text: a default value does not change it, a field does.
        let h = type_hash(&d);
        assert!(h.starts_with("RIHS01_") && h.len() == 7 + 64, "{h}");
        let mut other = d.clone();
        other.type_description.fields[0].default_value = "8".into();
        assert_eq!(type_hash(&other), h);
        other.type_description.fields[0].field_type.capacity = 1;
        assert_ne!(type_hash(&other), h);
    }
}
