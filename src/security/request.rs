//! What the environment and `--enclave` ask of DDS Security, as rcl reads them
//! (`rcl_get_security_options_from_environment`, `rcl_get_secure_root`), with one difference: a
//! value rcl would read as "off" without a word (`ROS_SECURITY_ENABLE=True`, `…STRATEGY=enforce`)
//! is refused. A plant that sets `True` means security; starting without it would be the worst
//! reading of that intent.

use std::collections::HashMap;
use std::path::PathBuf;

use crate::ros_args::RosArgsError;

/// What to do when security is enabled but the enclave is missing or incomplete.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Strategy {
    /// Refuse to start (`ROS_SECURITY_STRATEGY=Enforce`).
    Enforce,
    /// Start without security, with a warning (rcl's default).
    #[default]
    Permissive,
}

/// The security a node was asked for.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct SecurityRequest {
    /// `ROS_SECURITY_ENABLE=true`.
    pub enabled: bool,
    pub strategy: Strategy,
    /// `ROS_SECURITY_KEYSTORE`: the keystore's root (holding `enclaves/`).
    pub keystore: Option<PathBuf>,
    /// The enclave: `ROS_SECURITY_ENCLAVE_OVERRIDE`, else `--enclave`, else `/`.
    pub enclave: String,
}

impl SecurityRequest {
    /// Reads the variables from `env` (the CLI passes the process environment; empty counts as
    /// unset) and the `--enclave` argument.
    pub fn from_vars(
        env: &HashMap<String, String>,
        enclave_arg: Option<&str>,
    ) -> Result<Self, RosArgsError> {
        let get = |k: &str| env.get(k).map(|s| s.trim()).filter(|s| !s.is_empty());
        let bad = |name: &str, value: &str, reason: &str| RosArgsError::Env {
            name: name.into(),
            value: value.into(),
            reason: reason.into(),
        };
        let enabled = match get("ROS_SECURITY_ENABLE") {
            None | Some("false") => false,
            Some("true") => true,
            Some(v) => {
                return Err(bad(
                    "ROS_SECURITY_ENABLE",
                    v,
                    "must be `true` or `false` (rcl reads anything but `true` as off)",
                ))
            }
        };
        let strategy = match get("ROS_SECURITY_STRATEGY") {
            None | Some("Permissive") => Strategy::Permissive,
            Some("Enforce") => Strategy::Enforce,
            Some(v) => {
                return Err(bad(
                    "ROS_SECURITY_STRATEGY",
                    v,
                    "must be `Enforce` or `Permissive` (rcl reads anything but `Enforce` as Permissive)",
                ))
            }
        };
        let keystore = get("ROS_SECURITY_KEYSTORE").map(PathBuf::from);
        let enclave = match get("ROS_SECURITY_ENCLAVE_OVERRIDE") {
            Some(v) => {
                check_enclave_name(v).map_err(|r| bad("ROS_SECURITY_ENCLAVE_OVERRIDE", v, &r))?;
                v.to_string()
            }
            None => match enclave_arg {
                Some(v) => {
                    check_enclave_name(v).map_err(|reason| RosArgsError::BadValue {
                        flag: "--enclave".into(),
                        value: v.into(),
                        reason,
                    })?;
                    v.to_string()
                }
                None => "/".to_string(),
            },
        };
        Ok(SecurityRequest {
            enabled,
            strategy,
            keystore,
            enclave,
        })
    }

    /// The enclave's directory, `<keystore>/enclaves/<enclave>`, when a keystore is set.
    pub fn enclave_dir(&self) -> Option<PathBuf> {
        let ks = self.keystore.as_ref()?;
        let mut d = ks.join("enclaves");
        for part in self.enclave.split('/').filter(|p| !p.is_empty()) {
            d.push(part);
        }
        Some(d)
    }
}

/// Why `name` is not an enclave name: enclaves are absolute ROS names (`/`, `/plant/gearbox_7`),
/// each part `[A-Za-z0-9_]` and not starting with a digit, so that an enclave never leaves the
/// keystore (`/../..`).
pub fn check_enclave_name(name: &str) -> Result<(), String> {
    if !name.starts_with('/') {
        return Err("an enclave is an absolute name (starts with /)".into());
    }
    if name == "/" {
        return Ok(());
    }
    for part in name[1..].split('/') {
        if part.is_empty() {
            return Err("has an empty part (`//` or a trailing /)".into());
        }
        if let Some(c) = part
            .chars()
            .find(|c| !(c.is_ascii_alphanumeric() || *c == '_'))
        {
            return Err(format!(
                "part `{part}` has `{c}`: only letters, digits and _ are allowed"
            ));
        }
        if part.starts_with(|c: char| c.is_ascii_digit()) {
            return Err(format!("part `{part}` starts with a digit"));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn env(v: &[(&str, &str)]) -> HashMap<String, String> {
        v.iter()
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect()
    }

    #[test]
    fn off_by_default_and_read_as_rcl_reads_it() {
        let r = SecurityRequest::from_vars(&env(&[]), None).unwrap();
        assert_eq!(
            r,
            SecurityRequest {
                enclave: "/".into(),
                ..Default::default()
            }
        );
        assert_eq!(r.enclave_dir(), None);
        let r = SecurityRequest::from_vars(
            &env(&[
                ("ROS_SECURITY_ENABLE", "true"),
                ("ROS_SECURITY_STRATEGY", "Enforce"),
                ("ROS_SECURITY_KEYSTORE", "/ks"),
            ]),
            Some("/plant/gearbox_7"),
        )
        .unwrap();
        assert!(r.enabled);
        assert_eq!(r.strategy, Strategy::Enforce);
        assert_eq!(
            r.enclave_dir().unwrap(),
            PathBuf::from("/ks/enclaves/plant/gearbox_7")
        );
        // The override wins over --enclave, as in rcl.
        let r = SecurityRequest::from_vars(
            &env(&[
                ("ROS_SECURITY_KEYSTORE", "/ks"),
                ("ROS_SECURITY_ENCLAVE_OVERRIDE", "/other"),
            ]),
            Some("/plant"),
        )
        .unwrap();
        assert_eq!(
            r.enclave_dir().unwrap(),
            PathBuf::from("/ks/enclaves/other")
        );
        // The root enclave is the enclaves directory itself.
        let r =
            SecurityRequest::from_vars(&env(&[("ROS_SECURITY_KEYSTORE", "/ks")]), None).unwrap();
        assert_eq!(r.enclave_dir().unwrap(), PathBuf::from("/ks/enclaves"));
    }

    #[test]
    fn values_rcl_would_silently_read_as_off_are_refused_by_name() {
        for (k, v) in [
            ("ROS_SECURITY_ENABLE", "True"),
            ("ROS_SECURITY_ENABLE", "1"),
            ("ROS_SECURITY_STRATEGY", "enforce"),
            ("ROS_SECURITY_STRATEGY", "strict"),
            ("ROS_SECURITY_ENCLAVE_OVERRIDE", "relative"),
        ] {
            let e = SecurityRequest::from_vars(&env(&[(k, v)]), None)
                .unwrap_err()
                .to_string();
            assert!(e.contains(k) && e.contains(&format!("`{v}`")), "{e}");
        }
    }

    #[test]
    fn an_enclave_cannot_leave_the_keystore() {
        for bad in [
            "/../etc",
            "/a/../../b",
            "/a//b",
            "/a/",
            "/9lives",
            "/a b",
            "x",
        ] {
            let e = SecurityRequest::from_vars(&env(&[]), Some(bad))
                .unwrap_err()
                .to_string();
            assert!(e.contains("--enclave") && e.contains(bad), "{e}");
        }
        for good in ["/", "/gearbox_monitor", "/plant/gearbox_7"] {
            assert!(check_enclave_name(good).is_ok(), "{good}");
        }
    }
}
