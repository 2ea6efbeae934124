//! Making a keystore as `ros2 security create_keystore` and `create_enclave` lay it out, with the
//! `openssl` crate (no ROS tools needed):
//!
//! ```text
//! <keystore>/public/ca.cert.pem                 one CA for both roles (sros2's default),
//!           /public/{identity,permissions}_ca.cert.pem -> ca.cert.pem
//!           /private/ca.key.pem                 and its key (keep it off the plant network)
//!           /private/{identity,permissions}_ca.key.pem -> ca.key.pem
//!           /enclaves/governance.{xml,p7s}      the domain's rules, signed
//!           /enclaves/<enclave>/cert.pem, key.pem            the enclave's identity
//!           /enclaves/<enclave>/permissions.{xml,p7s}        its grant, signed
//!           /enclaves/<enclave>/{identity_ca.cert.pem, permissions_ca.cert.pem, governance.p7s}
//!                                                            links to the shared files
//! ```
//!
//! Keys are ECDSA P-256, signatures SHA-256, documents S/MIME (`openssl smime -sign -text`), as
//! sros2 and the DDS Security builtin plugins expect. Times come in from the caller (Unix seconds).

use std::path::{Path, PathBuf};

use openssl::asn1::{Asn1Integer, Asn1Time};
use openssl::bn::{BigNum, MsbOption};
use openssl::ec::{EcGroup, EcKey};
use openssl::hash::MessageDigest;
use openssl::nid::Nid;
use openssl::pkcs7::{Pkcs7, Pkcs7Flags};
use openssl::pkey::{PKey, Private};
use openssl::stack::Stack;
use openssl::x509::extension::{BasicConstraints, KeyUsage};
use openssl::x509::{X509Builder, X509NameBuilder, X509};

use super::policy::{governance_xml, permissions_xml, Grant, Protection, Rules};
use super::request::check_enclave_name;

/// How long certificates and grants made here are valid [days].
pub const VALIDITY_DAYS: i64 = 3650;
/// The CA's common name (sros2's).
pub const CA_NAME: &str = "sros2CA";

/// Why a keystore or enclave could not be made.
#[derive(Debug, thiserror::Error)]
pub enum KeystoreError {
    #[error("{path}: {reason}")]
    Io { path: PathBuf, reason: String },
    #[error("openssl: {0}")]
    Openssl(#[from] openssl::error::ErrorStack),
    #[error("enclave `{name}`: {reason}")]
    Enclave { name: String, reason: String },
    #[error(transparent)]
    Policy(#[from] super::policy::PolicyError),
    #[error("{0} is not a keystore (no public/ca.cert.pem, private/ca.key.pem, enclaves/governance.p7s): make one with `gearbox_monitor keystore create`")]
    NotAKeystore(PathBuf),
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> KeystoreError + '_ {
    move |e| KeystoreError::Io {
        path: path.to_path_buf(),
        reason: e.to_string(),
    }
}

fn write(path: &Path, bytes: &[u8]) -> Result<(), KeystoreError> {
    std::fs::write(path, bytes).map_err(io(path))
}

/// A relative symbolic link `dst -> src`, replacing what is there.
fn link(src: &Path, dst: &Path) -> Result<(), KeystoreError> {
    let _ = std::fs::remove_file(dst);
    std::os::unix::fs::symlink(src, dst).map_err(io(dst))
}

fn key() -> Result<PKey<Private>, KeystoreError> {
    let group = EcGroup::from_curve_name(Nid::X9_62_PRIME256V1)?;
    Ok(PKey::from_ec_key(EcKey::generate(&group)?)?)
}

fn serial() -> Result<Asn1Integer, KeystoreError> {
    let mut bn = BigNum::new()?;
    bn.rand(64, MsbOption::MAYBE_ZERO, false)?;
    Ok(bn.to_asn1_integer()?)
}

/// A certificate for `cn` and `key`, signed by (`issuer`, `issuer_key`), or self-signed as a CA.
fn certificate(
    cn: &str,
    key: &PKey<Private>,
    issuer: Option<(&X509, &PKey<Private>)>,
    now: i64,
) -> Result<X509, KeystoreError> {
    let mut name = X509NameBuilder::new()?;
    name.append_entry_by_nid(Nid::COMMONNAME, cn)?;
    let name = name.build();
    let mut b = X509Builder::new()?;
    b.set_version(2)?;
    let (sn, nb, na) = (
        serial()?,
        Asn1Time::from_unix(now)?,
        Asn1Time::from_unix(now + VALIDITY_DAYS * 86_400)?,
    );
    b.set_serial_number(&sn)?;
    b.set_subject_name(&name)?;
    b.set_pubkey(key)?;
    b.set_not_before(&nb)?;
    b.set_not_after(&na)?;
    match issuer {
        None => {
            b.set_issuer_name(&name)?;
            b.append_extension(BasicConstraints::new().critical().ca().build()?)?;
            // digitalSignature too: the CA signs the S/MIME documents (smimesign purpose).
            let usage = KeyUsage::new()
                .digital_signature()
                .key_cert_sign()
                .crl_sign()
                .build()?;
            b.append_extension(usage)?;
            b.sign(key, MessageDigest::sha256())?;
        }
        Some((ca, ca_key)) => {
            b.set_issuer_name(ca.subject_name())?;
            b.append_extension(BasicConstraints::new().critical().build()?)?;
            b.append_extension(KeyUsage::new().digital_signature().build()?)?;
            b.sign(ca_key, MessageDigest::sha256())?;
        }
    }
    Ok(b.build())
}

/// `openssl smime -sign -text`: the document, signed by the permissions CA, detached, S/MIME.
fn smime_sign(doc: &[u8], ca: &X509, ca_key: &PKey<Private>) -> Result<Vec<u8>, KeystoreError> {
    let flags = Pkcs7Flags::TEXT | Pkcs7Flags::DETACHED;
    let none: Stack<X509> = Stack::new()?;
    let p7 = Pkcs7::sign(ca, ca_key, &none, doc, flags)?;
    Ok(p7.to_smime(doc, flags)?)
}

fn iso(t: i64) -> String {
    chrono::DateTime::from_timestamp(t, 0)
        .unwrap_or_default()
        .format("%Y-%m-%dT%H:%M:%S")
        .to_string()
}

/// The CA of the keystore at `root`.
fn load_ca(root: &Path) -> Result<(X509, PKey<Private>), KeystoreError> {
    let cert = root.join("public/ca.cert.pem");
    let key = root.join("private/ca.key.pem");
    if !cert.is_file() || !key.is_file() || !root.join("enclaves/governance.p7s").is_file() {
        return Err(KeystoreError::NotAKeystore(root.to_path_buf()));
    }
    let c = X509::from_pem(&std::fs::read(&cert).map_err(io(&cert))?)?;
    let k = PKey::private_key_from_pem(&std::fs::read(&key).map_err(io(&key))?)?;
    Ok((c, k))
}

/// Makes a keystore at `root` for DDS domain `domain` with `protection`, at Unix time `now` [s].
/// An existing keystore's CA is kept (as sros2 does); its governance is rewritten.
pub fn create_keystore(
    root: &Path,
    domain: u16,
    protection: Protection,
    now: i64,
) -> Result<(), KeystoreError> {
    for d in ["public", "private", "enclaves"] {
        let p = root.join(d);
        std::fs::create_dir_all(&p).map_err(io(&p))?;
    }
    let (cert_path, key_path) = (
        root.join("public/ca.cert.pem"),
        root.join("private/ca.key.pem"),
    );
    let (ca, ca_key) = if cert_path.is_file() && key_path.is_file() {
        let c = X509::from_pem(&std::fs::read(&cert_path).map_err(io(&cert_path))?)?;
        let k = PKey::private_key_from_pem(&std::fs::read(&key_path).map_err(io(&key_path))?)?;
        (c, k)
    } else {
        let k = key()?;
        let c = certificate(CA_NAME, &k, None, now)?;
        write(&key_path, &k.private_key_to_pem_pkcs8()?)?;
        restrict(&key_path)?;
        write(&cert_path, &c.to_pem()?)?;
        (c, k)
    };
    for role in ["identity_ca", "permissions_ca"] {
        link(
            Path::new("ca.cert.pem"),
            &root.join(format!("public/{role}.cert.pem")),
        )?;
        link(
            Path::new("ca.key.pem"),
            &root.join(format!("private/{role}.key.pem")),
        )?;
    }
    let gov = governance_xml(domain, protection);
    write(&root.join("enclaves/governance.xml"), gov.as_bytes())?;
    write(
        &root.join("enclaves/governance.p7s"),
        &smime_sign(gov.as_bytes(), &ca, &ca_key)?,
    )?;
    Ok(())
}

fn restrict(p: &Path) -> Result<(), KeystoreError> {
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(p, std::fs::Permissions::from_mode(0o600)).map_err(io(p))
}

/// Makes (or remakes) enclave `name` in the keystore at `root`: a key and certificate for it,
/// and its permissions under `rules`, signed. Returns the enclave's directory.
pub fn create_enclave(
    root: &Path,
    name: &str,
    rules: &Rules,
    domain: u16,
    now: i64,
) -> Result<PathBuf, KeystoreError> {
    check_enclave_name(name).map_err(|reason| KeystoreError::Enclave {
        name: name.into(),
        reason,
    })?;
    let (ca, ca_key) = load_ca(root)?;
    let parts: Vec<&str> = name.split('/').filter(|p| !p.is_empty()).collect();
    let mut dir = root.join("enclaves");
    dir.extend(&parts);
    std::fs::create_dir_all(&dir).map_err(io(&dir))?;
    let up: PathBuf = std::iter::repeat_n("..", parts.len() + 1).collect();
    for role in ["identity_ca", "permissions_ca"] {
        let f = format!("{role}.cert.pem");
        link(&up.join("public").join(&f), &dir.join(&f))?;
    }
    let gov_up: PathBuf = std::iter::repeat_n("..", parts.len()).collect();
    link(&gov_up.join("governance.p7s"), &dir.join("governance.p7s"))?;
    let k = key()?;
    let cert = certificate(name, &k, Some((&ca, &ca_key)), now)?;
    let key_path = dir.join("key.pem");
    write(&key_path, &k.private_key_to_pem_pkcs8()?)?;
    restrict(&key_path)?;
    write(&dir.join("cert.pem"), &cert.to_pem()?)?;
    let xml = permissions_xml(&Grant {
        enclave: name.into(),
        domain,
        not_before: iso(now),
        not_after: iso(now + VALIDITY_DAYS * 86_400),
        rules: rules.clone(),
    })?;
    write(&dir.join("permissions.xml"), xml.as_bytes())?;
    write(
        &dir.join("permissions.p7s"),
        &smime_sign(xml.as_bytes(), &ca, &ca_key)?,
    )?;
    Ok(dir)
}

/// Why the enclave in `dir` cannot authenticate with its key: `key.pem` is not the private key of
/// `cert.pem` (their public keys differ). RustDDS loads such a pair and starts, but then signs every
/// handshake with a key that the certificate it sends does not vouch for: no peer ever
/// authenticates it, and nothing says why. `None` when they match, and when either file does not
/// parse: RustDDS refuses those at start-up, in its own words.
pub fn key_mismatch(dir: &Path) -> Option<String> {
    let cert = X509::from_pem(&std::fs::read(dir.join("cert.pem")).ok()?).ok()?;
    let key = PKey::private_key_from_pem(&std::fs::read(dir.join("key.pem")).ok()?).ok()?;
    let cert_key = cert.public_key().ok()?;
    (!key.public_eq(&cert_key)).then(|| {
        "key.pem is not the private key of cert.pem (its public key is not the certificate's): \
         key.pem from another enclave?"
            .to_string()
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::security::enclave::ENCLAVE_FILES;
    use openssl::x509::store::X509StoreBuilder;

    #[test]
    fn a_keystore_in_the_sros2_layout_whose_signatures_verify() {
        let root = std::env::temp_dir().join(format!("gm_keystore_{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&root);
        let now = 1_790_000_000; // 2026-09-21: certificates valid from then
        create_keystore(&root, 5, Protection::Encrypt, now).unwrap();
        let dir = create_enclave(&root, "/plant/gm", &Rules::AllowAll, 5, now).unwrap();
        assert_eq!(dir, root.join("enclaves/plant/gm"));
        for f in ENCLAVE_FILES {
            assert!(dir.join(f).is_file(), "{f}");
        }
        // The identity chains to the CA.
        let ca = X509::from_pem(&std::fs::read(dir.join("identity_ca.cert.pem")).unwrap()).unwrap();
        let cert = X509::from_pem(&std::fs::read(dir.join("cert.pem")).unwrap()).unwrap();
        assert!(cert.verify(&ca.public_key().unwrap()).unwrap());
        let cn = cert
            .subject_name()
            .entries_by_nid(Nid::COMMONNAME)
            .next()
            .unwrap();
        assert_eq!(cn.data().to_string().unwrap(), "/plant/gm");
        // The permissions verify against the permissions CA, and a changed byte does not.
        let mut store = X509StoreBuilder::new().unwrap();
        store.add_cert(ca.clone()).unwrap();
        let store = store.build();
        let smime = std::fs::read(dir.join("permissions.p7s")).unwrap();
        let (p7, content) = Pkcs7::from_smime(&smime).unwrap();
        let content = content.unwrap();
        let mut out = Vec::new();
        let certs = Stack::new().unwrap();
        p7.verify(
            &certs,
            &store,
            Some(&content),
            Some(&mut out),
            Pkcs7Flags::TEXT,
        )
        .unwrap();
        assert!(String::from_utf8(out)
            .unwrap()
            .contains("<subject_name>CN=/plant/gm"));
        let mut tampered = content.clone();
        let i = tampered.iter().position(|b| *b == b'D').unwrap(); // DENY
        tampered[i] = b'A';
        assert!(p7
            .verify(&certs, &store, Some(&tampered), None, Pkcs7Flags::TEXT)
            .is_err());
        // An enclave name that would leave the keystore is refused.
        let e = create_enclave(&root, "/../x", &Rules::AllowAll, 5, now).unwrap_err();
        assert!(e.to_string().contains("/../x"), "{e}");
        let e = create_enclave(&root.join("nope"), "/x", &Rules::AllowAll, 5, now).unwrap_err();
        assert!(e.to_string().contains("is not a keystore"), "{e}");
        std::fs::remove_dir_all(&root).unwrap();
    }

    #[test]
    fn a_key_of_another_enclave_is_found_out() {
        let root = std::env::temp_dir().join(format!("gm_keystore_key_{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&root);
        let now = 1_790_000_000;
        create_keystore(&root, 5, Protection::Encrypt, now).unwrap();
        let a = create_enclave(&root, "/a", &Rules::AllowAll, 5, now).unwrap();
        let b = create_enclave(&root, "/b", &Rules::AllowAll, 5, now).unwrap();
        assert_eq!(key_mismatch(&a), None);
        std::fs::copy(b.join("key.pem"), a.join("key.pem")).unwrap();
        let why = key_mismatch(&a).expect("a key that is not the certificate's");
        assert!(why.contains("key.pem") && why.contains("cert.pem"), "{why}");
        // Enforce refuses the enclave, naming the file; Permissive runs without security.
        use crate::security::{resolve, Resolved, SecurityRequest, Strategy};
        let req = |strategy| SecurityRequest {
            enabled: true,
            strategy,
            keystore: Some(root.clone()),
            enclave: "/a".into(),
        };
        let e = resolve(&req(Strategy::Enforce), true).unwrap_err();
        assert!(
            e.why.contains("enclave `/a`") && e.why.contains("key.pem is not"),
            "{e}"
        );
        match resolve(&req(Strategy::Permissive), true).unwrap() {
            Resolved::Unsecured { why } => assert!(why.contains("key.pem is not"), "{why}"),
            r => panic!("{r:?}"),
        }
        // What does not parse is left to RustDDS.
        std::fs::write(a.join("key.pem"), "x").unwrap();
        assert_eq!(key_mismatch(&a), None);
        std::fs::remove_dir_all(&root).unwrap();
    }
}
