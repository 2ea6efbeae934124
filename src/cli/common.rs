//! Pieces every subcommand shares: loading the configuration, preparing the output folder.

use std::path::{Path, PathBuf};

use anyhow::Context;

use crate::calibration::CalibrationStore;
use crate::config::Config;
use crate::response::rotor::RotorSetup;

/// The configuration from `path`, or the built-in default (the paper's system) without one.
pub fn load_config(path: Option<&Path>) -> anyhow::Result<Config> {
    match path {
        None => Ok(Config::default_builtin()),
        Some(p) => {
            let text = std::fs::read_to_string(p)
                .with_context(|| format!("cannot read config file {}", p.display()))?;
            Config::from_yaml_str(&text).with_context(|| format!("config file {}", p.display()))
        }
    }
}

/// Creates `dir` (and parents) and returns it.
pub fn output_dir(dir: &Path) -> anyhow::Result<PathBuf> {
    std::fs::create_dir_all(dir)
        .with_context(|| format!("cannot create output folder {}", dir.display()))?;
    Ok(dir.to_path_buf())
}

/// Writes `text` to `dir/name` and returns the path.
pub fn write_file(dir: &Path, name: &str, text: &str) -> anyhow::Result<PathBuf> {
    let path = dir.join(name);
    std::fs::write(&path, text).with_context(|| format!("cannot write {}", path.display()))?;
    Ok(path)
}

/// The configured rotor, its parametric system and load, with the transmission-error order
/// overridden by `--order` when given.
pub fn rotor_setup(cfg: &Config, order: Option<f64>) -> anyhow::Result<RotorSetup> {
    let setup = RotorSetup::from_config(cfg).context("building the rotor model")?;
    match order {
        Some(o) => setup.with_order(o).context("--order"),
        None => Ok(setup),
    }
}

/// The calibration file `node.calibration.file` of `cfg`, relative to the config file's folder
/// when it is a relative path (`None` when it is empty).
pub fn calibration_path(cfg: &Config, config_path: Option<&Path>) -> Option<PathBuf> {
    let f = &cfg.node.calibration.file;
    if f.is_empty() {
        return None;
    }
    let p = Path::new(f);
    Some(match config_path.and_then(|c| c.parent()) {
        Some(dir) if p.is_relative() => dir.join(p),
        _ => p.to_path_buf(),
    })
}

/// Reads a calibration file (`calibration.json`, as `calibrate` or a node writes it).
pub fn read_store(path: &Path) -> anyhow::Result<CalibrationStore> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("cannot read calibration file {}", path.display()))?;
    CalibrationStore::from_json(&text)
        .with_context(|| format!("calibration file {}", path.display()))
}
