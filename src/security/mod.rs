//! DDS Security as ROS 2 sets it up (SROS2): which enclave of which keystore a participant uses,
//! whether it must ([`Strategy::Enforce`]) or may ([`Strategy::Permissive`]) run without one, and
//! the keystore itself, in the layout `ros2 security create_keystore` / `create_enclave` makes.
//!
//! - [`request`]: `ROS_SECURITY_ENABLE`, `ROS_SECURITY_STRATEGY`, `ROS_SECURITY_KEYSTORE`,
//!   `ROS_SECURITY_ENCLAVE_OVERRIDE` and `--enclave`, read as rcl reads them, but a value rcl would
//!   silently take as "off" (`True`, `enforce`) is refused, naming the variable and the value;
//! - [`enclave`]: the enclave directory and its six files, checked before DDS starts, so a missing
//!   file is reported by name rather than as a failed handshake;
//! - [`policy`]: the governance and permissions documents (XML), from sros2's defaults or from
//!   topic lists;
//! - [`keystore`] (feature `security`): CAs, enclave certificates and keys, and S/MIME-signed
//!   documents, made with the `openssl` crate (`gearbox_monitor keystore`).
//!
//! The participant is built with RustDDS's builtin plugins (authentication PKI-DH, access control
//! from the signed permissions, AES-GCM-GMAC cryptography) in `crate::host::dds::context_for`.
//! docs/design.md §Security.

pub mod enclave;
#[cfg(feature = "security")]
pub mod keystore;
pub mod policy;
pub mod request;

pub use enclave::{resolve, Enclave, EnclaveError, Resolved};
pub use request::{SecurityRequest, Strategy};
