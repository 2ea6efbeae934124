//! The fleet file of a container (`gearbox_monitor run --fleet FLEET.yaml`, docs/fleet.md):
//!
//! ```yaml
//! name: ComponentManager        # the container's node name (optional)
//! namespace: /                  # and namespace (optional)
//! surrogate_cache: cache/       # surrogates kept by fingerprint (optional; relative to this file)
//! workers: 2                    # threads of the shared worker pool (optional)
//! start_nice: 19                # nice while it starts, 0 = unchanged (optional; docs/fleet.md)
//! gearboxes:
//!   - {name: gearbox_monitor, namespace: /line1/gb01, config: gb01.yaml, params: {alarm.margin: 0.12}}
//!   - {namespace: /line1/gb02}  # the built-in configuration, its node name
//! ```
//!
//! `config` (relative to this file) and `params` (`-p` overrides, in order) are optional.
//! Pure: the file's text in, the gearboxes out; every error names the entry and the field.

use std::path::{Path, PathBuf};

use serde::Deserialize;

use crate::ros_args::{yaml_to_param, ParamValue};

/// One gearbox of the fleet.
#[derive(Debug, Clone, PartialEq)]
pub struct FleetGearbox {
    pub name: Option<String>,
    pub namespace: Option<String>,
    /// Resolved against the fleet file's folder.
    pub config: Option<PathBuf>,
    pub params: Vec<(String, ParamValue)>,
}

/// The fleet file.
#[derive(Debug, Clone, PartialEq)]
pub struct Fleet {
    pub name: String,
    pub namespace: String,
    pub surrogate_cache: Option<PathBuf>,
    /// [-]
    pub workers: usize,
    /// The nice value the container starts at, until every gearbox serves; 0 leaves the
    /// priority alone (`src/cli/priority.rs`) [-].
    pub start_nice: i32,
    pub gearboxes: Vec<FleetGearbox>,
}

/// The container's node name when the file gives none (rclcpp_components' own).
pub const DEFAULT_NAME: &str = "ComponentManager";
/// Worker threads when the file gives none [-].
pub const DEFAULT_WORKERS: usize = 2;
/// The start-up nice when the file gives none [-]: a restart among running containers then
/// takes the cores they leave (docs/fleet.md, "A restart at low priority").
pub const DEFAULT_START_NICE: i32 = 19;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Raw {
    name: Option<String>,
    namespace: Option<String>,
    surrogate_cache: Option<PathBuf>,
    workers: Option<usize>,
    start_nice: Option<i64>,
    gearboxes: Vec<RawGearbox>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawGearbox {
    name: Option<String>,
    namespace: Option<String>,
    config: Option<PathBuf>,
    #[serde(default)]
    params: serde_yaml_ng::Mapping,
}

/// Why a fleet file was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FleetError {
    #[error("fleet file: {0}")]
    Yaml(String),
    #[error("fleet file: gearboxes[{index}].params.{key}: {reason}")]
    Param {
        index: usize,
        key: String,
        reason: String,
    },
    #[error("fleet file: workers = {0}: needs 1 to 64")]
    Workers(usize),
    #[error("fleet file: start_nice = {0}: needs 0 (unchanged) to 19")]
    StartNice(i64),
}

impl Fleet {
    /// The fleet of `text`; relative paths are taken from `dir` (the file's folder).
    pub fn parse(text: &str, dir: &Path) -> Result<Self, FleetError> {
        crate::ros_args::yaml_depth::check(text).map_err(|e| FleetError::Yaml(e.to_string()))?;
        let raw: Raw =
            serde_yaml_ng::from_str(text).map_err(|e| FleetError::Yaml(e.to_string()))?;
        let workers = raw.workers.unwrap_or(DEFAULT_WORKERS);
        if !(1..=64).contains(&workers) {
            return Err(FleetError::Workers(workers));
        }
        let start_nice = raw.start_nice.unwrap_or(DEFAULT_START_NICE.into());
        if !(0..=19).contains(&start_nice) {
            return Err(FleetError::StartNice(start_nice));
        }
        let at = |p: PathBuf| if p.is_absolute() { p } else { dir.join(p) };
        let gearboxes = raw
            .gearboxes
            .into_iter()
            .enumerate()
            .map(|(index, g)| {
                let params = g
                    .params
                    .iter()
                    .map(|(k, v)| {
                        let key = match k {
                            serde_yaml_ng::Value::String(s) => s.clone(),
                            other => format!("{other:?}"),
                        };
                        yaml_to_param(v)
                            .map(|v| (key.clone(), v))
                            .map_err(|reason| FleetError::Param { index, key, reason })
                    })
                    .collect::<Result<Vec<_>, _>>()?;
                Ok(FleetGearbox {
                    name: g.name,
                    namespace: g.namespace,
                    config: g.config.map(at),
                    params,
                })
            })
            .collect::<Result<Vec<_>, FleetError>>()?;
        Ok(Fleet {
            name: raw.name.unwrap_or_else(|| DEFAULT_NAME.into()),
            namespace: raw.namespace.unwrap_or_else(|| "/".into()),
            surrogate_cache: raw.surrogate_cache.map(at),
            workers,
            start_nice: start_nice as i32,
            gearboxes,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_fleet_reads_as_its_entries_say_relative_paths_from_the_files_folder() {
        let f = Fleet::parse(
            "surrogate_cache: cache\ngearboxes:\n  - {name: gearbox_monitor, namespace: /line1/gb01, config: gb01.yaml, params: {alarm.margin: 0.12, alarm.on_delay: 2}}\n  - {namespace: /line1/gb02}\n",
            Path::new("/plant"),
        )
        .unwrap();
        assert_eq!(f.name, DEFAULT_NAME);
        assert_eq!(f.workers, DEFAULT_WORKERS);
        assert_eq!(f.start_nice, DEFAULT_START_NICE);
        assert_eq!(f.surrogate_cache, Some(PathBuf::from("/plant/cache")));
        assert_eq!(f.gearboxes.len(), 2);
        let g = &f.gearboxes[0];
        assert_eq!(g.config, Some(PathBuf::from("/plant/gb01.yaml")));
        assert_eq!(
            g.params,
            vec![
                ("alarm.margin".into(), ParamValue::Double(0.12)),
                ("alarm.on_delay".into(), ParamValue::Integer(2))
            ]
        );
        assert_eq!(f.gearboxes[1].name, None);
        assert_eq!(f.gearboxes[1].config, None);
    }

    #[test]
    fn a_bad_fleet_file_names_the_entry_and_field() {
        let e = Fleet::parse(
            "gearboxes:\n  - {namespace: /a}\n  - {namespace: /b, params: {alarm.margin: null}}\n",
            Path::new("."),
        )
        .unwrap_err();
        assert!(
            matches!(&e, FleetError::Param { index: 1, key, .. } if key == "alarm.margin"),
            "{e}"
        );
        let e = Fleet::parse("gearboxes:\n  - {namspace: /a}\n", Path::new(".")).unwrap_err();
        assert!(e.to_string().contains("namspace"), "{e}");
        let e = Fleet::parse("workers: 0\ngearboxes: []\n", Path::new(".")).unwrap_err();
        assert_eq!(e, FleetError::Workers(0));
        for bad in [-1, 20] {
            let e = Fleet::parse(
                &format!("start_nice: {bad}\ngearboxes: []\n"),
                Path::new("."),
            )
            .unwrap_err();
            assert_eq!(e, FleetError::StartNice(bad));
            assert!(
                e.to_string().contains(&format!("start_nice = {bad}")),
                "{e}"
            );
        }
        let f = Fleet::parse("start_nice: 0\ngearboxes: []\n", Path::new(".")).unwrap();
        assert_eq!(f.start_nice, 0);
    }
}
