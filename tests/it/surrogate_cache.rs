//! The surrogate cache and the sharing of builds (src/cli/surrogate_cache.rs,
//! src/surrogate/prepared.rs): a restored builder answers exactly as the built one did; a
//! corrupt, foreign or doctored file is refused with its reason and the model rebuilt; one
//! build serves every gearbox of a model.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use gearbox_monitor::cli::surrogate_cache::{
    cache_path, cached_node_builder, fingerprint, Origin, Shelf,
};
use gearbox_monitor::config::Config;
use gearbox_monitor::node::band::{BandModel, BandModelBuilder};
use gearbox_monitor::units;
use serde_json::Value;
use sha2::{Digest, Sha256};

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!(
        "gearbox_monitor_cache_{}_{name}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// Every band (and every vector shape) of `a` and `b` at 400 speeds across the range, equal
/// to the bit.
fn same_answers(a: &dyn BandModelBuilder, b: &dyn BandModelBuilder, cfg: &Config) {
    let s = gearbox_monitor::cli::bands::node_settings(cfg, 11).unwrap();
    let params = s.uncertain_params();
    let (ma, mb) = (a.build(&params, 1).unwrap(), b.build(&params, 1).unwrap());
    let (lo, hi) = (
        units::rpm(cfg.surrogate.speed_range_rpm.start),
        units::rpm(cfg.surrogate.speed_range_rpm.stop),
    );
    for k in 0..400 {
        let w = lo + (hi - lo) * k as f64 / 399.0;
        let (x, y) = (ma.predict(w), mb.predict(w));
        for (u, v) in [
            (x.mean, y.mean),
            (x.std, y.std),
            (x.lower, y.lower),
            (x.upper, y.upper),
        ] {
            assert_eq!(u.to_bits(), v.to_bits(), "at {w} rad/s: {x:?} vs {y:?}");
        }
        if let (Some(p), Some(q)) = (ma.vector_shape(), mb.vector_shape()) {
            assert_eq!(p.at(w), q.at(w), "shape at {w} rad/s");
        }
    }
    assert!(in_range(&ma, lo, hi));
    assert_eq!(ma.vector_shape().is_some(), mb.vector_shape().is_some());
}

fn in_range(m: &Arc<dyn BandModel>, lo: f64, hi: f64) -> bool {
    m.predict(0.5 * (lo + hi)).in_range
}

/// Rewrites the payload of the cache file at `path` with `edit` and gives it a matching SHA-256
/// (a doctored file, not a damaged one).
fn doctor(path: &Path, edit: impl FnOnce(&mut Value)) {
    let mut f: Value = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    let mut payload: Value = serde_json::from_str(f["payload"].as_str().unwrap()).unwrap();
    edit(&mut payload);
    let text = serde_json::to_string(&payload).unwrap();
    let sum: String = Sha256::digest(text.as_bytes())
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect();
    f["payload"] = Value::String(text);
    f["payload_sha256"] = Value::String(sum);
    std::fs::write(path, serde_json::to_string(&f).unwrap()).unwrap();
}

#[test]
fn a_restored_builder_answers_as_the_built_one_and_bad_files_are_refused_and_rebuilt() {
    let cfg = Config::default_builtin();
    let d = dir("restore");
    let (built, _, o) = cached_node_builder(&cfg, Some(&d)).unwrap();
    let path = cache_path(&d, &fingerprint(&cfg));
    assert_eq!(
        o,
        Origin::Built {
            written: Ok(path.clone())
        }
    );
    let (restored, _, o) = cached_node_builder(&cfg, Some(&d)).unwrap();
    assert_eq!(o, Origin::Cache(path.clone()));
    same_answers(&built, &restored, &cfg);
    // Every tracked channel too.
    assert_eq!(built.channels.len(), restored.channels.len());
    assert!(!built.channels.is_empty());
    for ((_, a), (_, b)) in built.channels.iter().zip(&restored.channels) {
        same_answers(&**a, &**b, &cfg);
    }

    // Damaged: one digit of the payload changed, its checksum not.
    let text = std::fs::read_to_string(&path).unwrap();
    let k = text.find("base_grid").unwrap() + 13;
    let mut damaged = text.clone().into_bytes();
    damaged[k] = if damaged[k] == b'7' { b'8' } else { b'7' };
    std::fs::write(&path, &damaged).unwrap();
    let (_, _, o) = cached_node_builder(&cfg, Some(&d)).unwrap();
    match &o {
        Origin::Refused {
            reason, written, ..
        } => {
            assert!(reason.contains("SHA-256"), "{reason}");
            assert_eq!(written, &Ok(path.clone()));
        }
        other => panic!("{other:?}"),
    }
    // ... and written sound again.
    assert_eq!(
        cached_node_builder(&cfg, Some(&d)).unwrap().2,
        Origin::Cache(path.clone())
    );

    // Doctored with a matching checksum: a grid that goes backwards, a band that is not finite.
    doctor(&path, |p| p["main"]["base_grid"][3] = Value::from(1.0));
    let o = cached_node_builder(&cfg, Some(&d)).unwrap().2;
    assert!(
        matches!(&o, Origin::Refused { reason, .. } if reason.contains("base grid")),
        "{o:?}"
    );
    doctor(&path, |p| {
        p["channels"][0][1]["builds"][0]["shape"]["centre"]
            .as_array_mut()
            .unwrap()
            .pop();
    });
    let o = cached_node_builder(&cfg, Some(&d)).unwrap().2;
    assert!(
        matches!(&o, Origin::Refused { reason, .. } if reason.contains("shape centre")),
        "{o:?}"
    );

    // Foreign: the file of another model under this model's name.
    let mut other = cfg.clone();
    other.surrogate.seed += 1;
    assert_ne!(fingerprint(&other), fingerprint(&cfg));
    let (_, _, o) = cached_node_builder(&other, Some(&d)).unwrap();
    let theirs = cache_path(&d, &fingerprint(&other));
    assert_eq!(
        o,
        Origin::Built {
            written: Ok(theirs.clone())
        }
    );
    std::fs::copy(&theirs, &path).unwrap();
    let o = cached_node_builder(&cfg, Some(&d)).unwrap().2;
    assert!(
        matches!(&o, Origin::Refused { reason, .. } if reason.contains("of model")),
        "{o:?}"
    );
    // Not a cache file at all.
    std::fs::write(&path, "{\"surrogate\": 1}").unwrap();
    let o = cached_node_builder(&cfg, Some(&d)).unwrap().2;
    assert!(
        matches!(&o, Origin::Refused { reason, .. } if reason.contains("not a cache file")),
        "{o:?}"
    );
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn gearboxes_of_one_model_share_one_builder_and_one_build_others_get_their_own() {
    let shelf = Shelf::new(None);
    let cfg = Config::default_builtin();
    let (a, sa, oa) = shelf.get(&cfg).unwrap();
    let (b, _, ob) = shelf.get(&cfg).unwrap();
    assert_eq!(oa, Origin::Uncached);
    assert_eq!(ob, Origin::Shared);
    assert!(Arc::ptr_eq(&a, &b));
    // One build in memory for both gearboxes' surrogates.
    let p = sa.uncertain_params();
    let (x, y) = (
        a.builder
            .prepare(&p.intervals(), &p.excitation_interval())
            .unwrap(),
        b.builder
            .prepare(&p.intervals(), &p.excitation_interval())
            .unwrap(),
    );
    assert!(Arc::ptr_eq(&x.surrogate, &y.surrogate));
    // A gearbox whose alarm settings differ shares the model; one whose model differs does not.
    let mut alarm = cfg.clone();
    alarm.node.alarm.margin *= 2.0;
    assert!(Arc::ptr_eq(&shelf.get(&alarm).unwrap().0, &a));
    let mut other = cfg.clone();
    other.node.uncertain.bearing_damping.deviation *= 0.5;
    let (c, _, oc) = shelf.get(&other).unwrap();
    assert_eq!(oc, Origin::Uncached);
    assert!(!Arc::ptr_eq(&c, &a));
    assert_eq!(shelf.models(), 2);
    // A model that cannot be built is an error and is not kept.
    let mut bad = cfg.clone();
    bad.surrogate.speed_range_rpm.start = bad.surrogate.speed_range_rpm.stop * 2.0;
    assert!(shelf.get(&bad).is_err());
    assert_eq!(shelf.models(), 2);
}
