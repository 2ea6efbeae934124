//! The calibration file of a gearbox (read at start-up, written atomically at every change) and
//! the node's own echoes on the uncertain-parameter topics, recognised. No DDS.

use std::collections::HashMap;
use std::path::Path;

use crate::calibration::CalibrationStore;
use crate::node::band::UncertainParameter;

/// Reads the calibration file; `Ok(None)` when it does not exist.
pub fn read_store(path: &Path) -> Result<Option<CalibrationStore>, String> {
    match std::fs::read_to_string(path) {
        Ok(text) => CalibrationStore::from_json(&text)
            .map(Some)
            .map_err(|e| format!("calibration file {}: {e}", path.display())),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
        Err(e) => Err(format!(
            "cannot read calibration file {}: {e}",
            path.display()
        )),
    }
}

/// Writes the calibration file atomically (a temporary file beside it, synced, then renamed), so
/// that a crash leaves the old file or the new one, never half of one.
pub fn write_store(path: &Path, store: &CalibrationStore) -> Result<(), String> {
    use std::io::Write as _;
    let tmp = path.with_extension("json.tmp");
    let write = || -> std::io::Result<()> {
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir)?;
        }
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(store.to_json().as_bytes())?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    };
    write().map_err(|e| format!("cannot write calibration file {}: {e}", path.display()))
}

/// What the node last published on each uncertain-parameter topic, to recognise its own echoes
/// (a node's subscription may receive its own publication).
#[derive(Debug, Default)]
pub struct Echoes {
    published: HashMap<UncertainParameter, (f64, f64)>,
}

impl Echoes {
    /// Remembers a publication of (scale, deviation) on the topic of `p`.
    pub fn published(&mut self, p: UncertainParameter, scale: f64, deviation: f64) {
        self.published.insert(p, (scale, deviation));
    }

    /// Whether an update received on the topic of `p` is the node's own publication (and forgets
    /// it: the same values sent later by someone else count).
    pub fn is_echo(&mut self, p: UncertainParameter, scale: f64, deviation: f64) -> bool {
        if self.published.get(&p) == Some(&(scale, deviation)) {
            self.published.remove(&p);
            true
        } else {
            false
        }
    }
}
