//! An enclave on disk: the six files a secure participant needs (the names rmw_dds_common uses),
//! checked before DDS starts. What is missing is said by name, and so is a key.pem that is not the
//! private key of cert.pem (RustDDS would start with it and then never authenticate, silently);
//! what is otherwise present but wrong (a certificate another CA signed, a tampered document) is
//! RustDDS's to find when it validates the identity and permissions, and the node reports its
//! words.

use std::path::{Path, PathBuf};

use super::request::{SecurityRequest, Strategy};

/// The files of an enclave, in the order a reader would check them.
pub const ENCLAVE_FILES: [&str; 6] = [
    "identity_ca.cert.pem",
    "cert.pem",
    "key.pem",
    "permissions_ca.cert.pem",
    "governance.p7s",
    "permissions.p7s",
];

/// A complete enclave directory.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Enclave {
    /// The enclave's name (`/gearbox_monitor`).
    pub name: String,
    pub dir: PathBuf,
}

/// What the node does about security.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Resolved {
    /// Not asked for (`ROS_SECURITY_ENABLE` unset or `false`).
    Off,
    /// Authenticated, access-controlled and encrypted as the enclave's documents say.
    Secure(Enclave),
    /// Asked for under `Permissive`, but not possible: runs without security, and says why.
    Unsecured { why: String },
}

/// Why a node under `ROS_SECURITY_STRATEGY=Enforce` must not start.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("DDS Security is enforced (ROS_SECURITY_STRATEGY=Enforce) but {why}; refusing to start")]
pub struct EnclaveError {
    pub why: String,
}

/// Decides from `req` and the files on disk. `supported` is false in a build without the
/// `security` feature.
pub fn resolve(req: &SecurityRequest, supported: bool) -> Result<Resolved, EnclaveError> {
    if !req.enabled {
        return Ok(Resolved::Off);
    }
    match check(req, supported) {
        Ok(e) => Ok(Resolved::Secure(e)),
        Err(why) => match req.strategy {
            Strategy::Enforce => Err(EnclaveError { why }),
            Strategy::Permissive => Ok(Resolved::Unsecured { why }),
        },
    }
}

fn check(req: &SecurityRequest, supported: bool) -> Result<Enclave, String> {
    if !supported {
        return Err("this gearbox_monitor was built without the `security` feature".into());
    }
    let dir = req
        .enclave_dir()
        .ok_or("ROS_SECURITY_KEYSTORE is not set".to_string())?;
    if !dir.is_dir() {
        return Err(format!(
            "enclave `{}` has no directory {} (make one with `gearbox_monitor keystore enclave`)",
            req.enclave,
            dir.display()
        ));
    }
    let missing: Vec<&str> = ENCLAVE_FILES
        .iter()
        .copied()
        .filter(|f| !readable(&dir.join(f)))
        .collect();
    if !missing.is_empty() {
        return Err(format!(
            "enclave `{}` ({}) lacks {}",
            req.enclave,
            dir.display(),
            missing.join(", ")
        ));
    }
    // A key that is not the certificate's would start and then never authenticate, silently.
    #[cfg(feature = "security")]
    if let Some(why) = super::keystore::key_mismatch(&dir) {
        return Err(format!(
            "enclave `{}` ({}): {why}",
            req.enclave,
            dir.display()
        ));
    }
    Ok(Enclave {
        name: req.enclave.clone(),
        dir,
    })
}

fn readable(p: &Path) -> bool {
    p.is_file() && std::fs::File::open(p).is_ok()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn req(enabled: bool, strategy: Strategy, ks: Option<&Path>) -> SecurityRequest {
        SecurityRequest {
            enabled,
            strategy,
            keystore: ks.map(Path::to_path_buf),
            enclave: "/gm".into(),
        }
    }

    #[test]
    fn enforce_refuses_and_permissive_warns_naming_what_is_missing() {
        let ks = std::env::temp_dir().join(format!("gm_enclave_{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&ks);
        assert_eq!(
            resolve(&req(false, Strategy::Enforce, None), true),
            Ok(Resolved::Off)
        );
        let e = resolve(&req(true, Strategy::Enforce, None), true).unwrap_err();
        assert!(
            e.to_string().contains("ROS_SECURITY_KEYSTORE is not set"),
            "{e}"
        );
        let e = resolve(&req(true, Strategy::Enforce, Some(&ks)), true).unwrap_err();
        assert!(
            e.why.contains("has no directory") && e.why.contains("enclaves/gm"),
            "{e}"
        );
        let dir = ks.join("enclaves/gm");
        std::fs::create_dir_all(&dir).unwrap();
        for f in ENCLAVE_FILES.iter().filter(|f| **f != "key.pem") {
            std::fs::write(dir.join(f), "x").unwrap();
        }
        let e = resolve(&req(true, Strategy::Enforce, Some(&ks)), true).unwrap_err();
        assert!(e.why.ends_with("lacks key.pem"), "{e}");
        match resolve(&req(true, Strategy::Permissive, Some(&ks)), true).unwrap() {
            Resolved::Unsecured { why } => assert!(why.ends_with("lacks key.pem"), "{why}"),
            r => panic!("{r:?}"),
        }
        std::fs::write(dir.join("key.pem"), "x").unwrap();
        assert_eq!(
            resolve(&req(true, Strategy::Enforce, Some(&ks)), true),
            Ok(Resolved::Secure(Enclave {
                name: "/gm".into(),
                dir: dir.clone()
            }))
        );
        let e = resolve(&req(true, Strategy::Enforce, Some(&ks)), false).unwrap_err();
        assert!(e.why.contains("without the `security` feature"), "{e}");
        std::fs::remove_dir_all(&ks).unwrap();
    }
}
