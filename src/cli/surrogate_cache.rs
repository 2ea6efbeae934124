//! The surrogate cache on disk, and the shelf of builders a container shares (docs/design.md
//! §Fleet).
//!
//! A model is known by its **fingerprint**: the SHA-256 of everything its builder is made from
//! (the `model`, `response`, `surrogate`, `tracking` and `calibration` sections and the node's
//! `uncertain` intervals, as the program renders them, exact to the last bit of every number)
//! and of the program's version and cache format. Two gearboxes of one fingerprint share one
//! builder and its builds; each keeps its own settings, calibration, band and state.
//!
//! The cache file `DIR/<fingerprint>.surrogate.json` holds the builder's snapshot
//! (`src/surrogate/prepared.rs`): the refined grids and the remembered builds of the measured
//! channel and of every tracked channel. It is trusted only when its format, version and
//! fingerprint are this program's and this model's, its payload's SHA-256 is the one it
//! carries, and every number passes the builder's own checks; otherwise it is refused, with
//! the reason, and the model is built and the file written again (atomically: a temporary file,
//! then a rename).

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

use anyhow::Context;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use super::bands::{node_builder, node_settings};
use crate::calibration::CalibrationOptions;
use crate::config::Config;
use crate::node::band::BandModelBuilder;
use crate::node::rotor::RotorNodeBuilder;
use crate::node::NodeSettings;
use crate::surrogate::{BuilderSnapshot, RotorBandBuilder};

/// What the file says it is.
const FORMAT: &str = "gearbox_monitor surrogate cache";
/// Bumped whenever what a snapshot means changes.
const VERSION: u32 = 1;

/// The fingerprint of `cfg`'s model: 64 hex digits.
pub fn fingerprint(cfg: &Config) -> String {
    let inputs = format!(
        "{FORMAT} {VERSION} {}\nmodel {:?}\nresponse {:?}\nsurrogate {:?}\nuncertain {:?}\ntracking {:?}\ncalibration {:?}",
        env!("CARGO_PKG_VERSION"),
        cfg.model,
        cfg.response,
        cfg.surrogate,
        cfg.node.uncertain,
        cfg.tracking,
        cfg.calibration,
    );
    hex(&Sha256::digest(inputs.as_bytes()))
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

/// The file as written.
#[derive(Serialize, Deserialize)]
struct CacheFile {
    format: String,
    version: u32,
    program: String,
    fingerprint: String,
    payload_sha256: String,
    /// [`Payload`] as JSON text, hashed as it stands.
    payload: String,
}

/// What the builder knows beyond its configuration.
#[derive(Serialize, Deserialize)]
struct Payload {
    main: BuilderSnapshot,
    channels: Vec<(String, BuilderSnapshot)>,
}

/// Where the cache of `fingerprint` lives in `dir`.
pub fn cache_path(dir: &Path, fingerprint: &str) -> PathBuf {
    dir.join(format!("{fingerprint}.surrogate.json"))
}

/// Where a builder came from.
#[derive(Debug, Clone, PartialEq)]
pub enum Origin {
    /// Built now, and written to the cache file (or why it could not be).
    Built { written: Result<PathBuf, String> },
    /// Built now, with no cache.
    Uncached,
    /// Restored from this cache file.
    Cache(PathBuf),
    /// The cache file was refused (why), so built and written again.
    Refused {
        path: PathBuf,
        reason: String,
        written: Result<PathBuf, String>,
    },
    /// Another gearbox of the same model built or restored it.
    Shared,
}

impl Origin {
    /// One line for the log.
    pub fn describe(&self) -> String {
        let w = |w: &Result<PathBuf, String>| match w {
            Ok(p) => format!("cached in {}", p.display()),
            Err(e) => format!("not cached: {e}"),
        };
        match self {
            Origin::Built { written } => format!("built, {}", w(written)),
            Origin::Uncached => "built".into(),
            Origin::Cache(p) => format!("from the cache {}", p.display()),
            Origin::Refused {
                path,
                reason,
                written,
            } => format!(
                "cache {} refused ({reason}): rebuilt, {}",
                path.display(),
                w(written)
            ),
            Origin::Shared => "shared with a gearbox of the same model".into(),
        }
    }
}

/// The builder of `cfg` (what `run` serves) and its node settings: restored from `dir`'s cache
/// when that holds a sound file of this model, else built (and written there).
pub fn cached_node_builder(
    cfg: &Config,
    dir: Option<&Path>,
) -> anyhow::Result<(RotorNodeBuilder, NodeSettings, Origin)> {
    let fp = fingerprint(cfg);
    let mut refused = None;
    if let Some(dir) = dir {
        let path = cache_path(dir, &fp);
        if path.exists() {
            match read_cache(&path, &fp).and_then(|p| restore(cfg, p)) {
                Ok(b) => {
                    let s = node_settings(cfg, b.builder.monitored_node())?;
                    return Ok((b, s, Origin::Cache(path)));
                }
                Err(reason) => refused = Some((path, reason)),
            }
        }
    }
    let (b, s) = node_builder(cfg)?;
    // The builds the node asks for first (the measured channel and every tracked one, for the
    // configured parameters), made now so that they are remembered and cached.
    let params = s.uncertain_params();
    BandModelBuilder::build(&b, &params, 0).map_err(anyhow::Error::msg)?;
    for (info, c) in &b.channels {
        BandModelBuilder::build(&**c, &params, 0)
            .map_err(anyhow::Error::msg)
            .with_context(|| format!("tracked channel `{}`", info.name))?;
    }
    let origin = match dir {
        None => Origin::Uncached,
        Some(dir) => {
            let written = write_cache(dir, &fp, &b);
            match refused {
                Some((path, reason)) => Origin::Refused {
                    path,
                    reason,
                    written,
                },
                None => Origin::Built { written },
            }
        }
    };
    Ok((b, s, origin))
}

/// The payload of the cache file at `path`, if it is a sound file of `fingerprint`.
fn read_cache(path: &Path, fingerprint: &str) -> Result<Payload, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("cannot read it: {e}"))?;
    let f: CacheFile = serde_json::from_str(&text).map_err(|e| format!("not a cache file: {e}"))?;
    if f.format != FORMAT || f.version != VERSION {
        return Err(format!(
            "format `{}` version {}: this program reads `{FORMAT}` version {VERSION}",
            f.format, f.version
        ));
    }
    if f.fingerprint != fingerprint {
        return Err(format!(
            "it is of model {}, not {fingerprint}",
            f.fingerprint
        ));
    }
    let sum = hex(&Sha256::digest(f.payload.as_bytes()));
    if sum != f.payload_sha256 {
        return Err(format!(
            "payload SHA-256 {sum}, the file says {}",
            f.payload_sha256
        ));
    }
    serde_json::from_str(&f.payload).map_err(|e| format!("payload: {e}"))
}

/// The builder of `cfg` from `p`, every number checked.
fn restore(cfg: &Config, p: Payload) -> Result<RotorNodeBuilder, String> {
    let builder = RotorBandBuilder::restored(cfg, p.main)
        .map_err(|e| e.to_string())?
        .map_err(|e| format!("measured channel: {e}"))?;
    if p.channels.len() != cfg.tracking.channels.len() {
        return Err(format!(
            "{} tracked channels, the configuration has {}",
            p.channels.len(),
            cfg.tracking.channels.len()
        ));
    }
    let mut snaps = p.channels.into_iter();
    let channels = RotorNodeBuilder::tracked_channels_with(cfg, |ch| {
        let (name, snap) = snaps.next().expect("counted above");
        if name != ch.name {
            return Err(format!(
                "channel `{name}` where the configuration has `{}`",
                ch.name
            ));
        }
        RotorBandBuilder::channel_restored(cfg, ch, snap)
            .map_err(|e| e.to_string())?
            .map_err(|e| format!("channel `{name}`: {e}"))
    })?;
    Ok(RotorNodeBuilder {
        builder,
        calibration: CalibrationOptions::from_config(&cfg.calibration),
        channels,
    })
}

/// Writes `b`'s snapshot as the cache of `fingerprint` in `dir`; the path, or why not.
fn write_cache(dir: &Path, fingerprint: &str, b: &RotorNodeBuilder) -> Result<PathBuf, String> {
    let payload = Payload {
        main: b.builder.snapshot(),
        channels: b
            .channels
            .iter()
            .map(|(i, c)| (i.name.clone(), c.snapshot()))
            .collect(),
    };
    let payload = serde_json::to_string(&payload).map_err(|e| e.to_string())?;
    let file = CacheFile {
        format: FORMAT.into(),
        version: VERSION,
        program: env!("CARGO_PKG_VERSION").into(),
        fingerprint: fingerprint.into(),
        payload_sha256: hex(&Sha256::digest(payload.as_bytes())),
        payload,
    };
    let text = serde_json::to_string(&file).map_err(|e| e.to_string())?;
    std::fs::create_dir_all(dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    let path = cache_path(dir, fingerprint);
    let tmp = dir.join(format!(".{fingerprint}.{}.tmp", std::process::id()));
    std::fs::write(&tmp, text).map_err(|e| format!("cannot write {}: {e}", tmp.display()))?;
    std::fs::rename(&tmp, &path)
        .map_err(|e| format!("cannot rename to {}: {e}", path.display()))?;
    Ok(path)
}

/// The builders of a container, one per fingerprint, each built (or restored) once: a second
/// gearbox of a model waits for the first one's build instead of repeating it. A failed build
/// is not kept (the next gearbox of that model tries again).
#[derive(Default)]
pub struct Shelf {
    dir: Option<PathBuf>,
    models: Mutex<HashMap<String, Arc<Model>>>,
}

/// One model's builder, once built; its lock is held while it is being built.
type Model = Mutex<Option<Arc<RotorNodeBuilder>>>;

impl Shelf {
    /// A shelf caching on disk in `dir` (none: in memory only).
    pub fn new(dir: Option<PathBuf>) -> Self {
        Shelf {
            dir,
            models: Mutex::default(),
        }
    }

    /// The shared builder of `cfg`'s model and this gearbox's settings, and where the builder
    /// came from.
    pub fn get(
        &self,
        cfg: &Config,
    ) -> anyhow::Result<(Arc<RotorNodeBuilder>, NodeSettings, Origin)> {
        let fp = fingerprint(cfg);
        let entry = self
            .models
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .entry(fp)
            .or_default()
            .clone();
        let mut slot = entry.lock().unwrap_or_else(|e| e.into_inner());
        if let Some(b) = &*slot {
            let s = node_settings(cfg, b.builder.monitored_node())?;
            return Ok((b.clone(), s, Origin::Shared));
        }
        let (b, s, origin) = cached_node_builder(cfg, self.dir.as_deref())?;
        let b = Arc::new(b);
        *slot = Some(b.clone());
        Ok((b, s, origin))
    }

    /// How many models it holds [-].
    pub fn models(&self) -> usize {
        self.models
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .values()
            .filter(|m| m.lock().map(|s| s.is_some()).unwrap_or(false))
            .count()
    }
}
