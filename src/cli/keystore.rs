//! `gearbox_monitor keystore`: a DDS Security keystore in the layout of `ros2 security`, for
//! plants without the ROS tools and for the tests ([`crate::security::keystore`]).
//!
//! ```text
//! gearbox_monitor keystore create  KEYSTORE [--domain N]
//! gearbox_monitor keystore enclave KEYSTORE /gearbox_monitor [--domain N]
//!     [--publish /topic]... [--subscribe /topic]... [--call /srv]... [--serve /srv]...
//! ```
//!
//! An enclave without lists may use every topic and service (sros2's default policy). With
//! lists, only those, besides the graph topics every node writes or reads.

use std::path::PathBuf;

use clap::{Args, Subcommand};

use crate::security::keystore::{create_enclave, create_keystore};
use crate::security::policy::{Protection, Rules};

#[derive(Debug, Args)]
pub struct KeystoreArgs {
    #[command(subcommand)]
    pub command: KeystoreCommand,
}

#[derive(Debug, Subcommand)]
pub enum KeystoreCommand {
    /// A keystore: one CA for identities and permissions, and the signed governance.
    Create {
        /// The keystore's root (ROS_SECURITY_KEYSTORE).
        keystore: PathBuf,
        /// DDS domain of the governance (default: ROS_DOMAIN_ID, else 0).
        #[arg(long)]
        domain: Option<u16>,
        /// encrypt: sros2's governance (discovery and data encrypted, RTPS signed); sign:
        /// everything signed, nothing encrypted; none: authentication and access control only,
        /// bytes in clear (README §DDS Security).
        #[arg(long, value_enum, default_value_t = ProtectionArg::Encrypt)]
        protection: ProtectionArg,
    },
    /// An enclave: its key and certificate, and its signed permissions.
    Enclave {
        /// The keystore's root (ROS_SECURITY_KEYSTORE).
        keystore: PathBuf,
        /// The enclave's name (`--enclave` of the node; `/` is the default enclave).
        enclave: String,
        /// DDS domain of the grant (default: ROS_DOMAIN_ID, else 0).
        #[arg(long)]
        domain: Option<u16>,
        /// A topic it may publish (absolute ROS name; * and ? are wildcards).
        #[arg(long)]
        publish: Vec<String>,
        /// A topic it may subscribe to.
        #[arg(long)]
        subscribe: Vec<String>,
        /// A service it may call.
        #[arg(long)]
        call: Vec<String>,
        /// A service it may serve.
        #[arg(long)]
        serve: Vec<String>,
    },
}

/// `--protection` of `keystore create`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum ProtectionArg {
    Encrypt,
    Sign,
    None,
}

impl From<ProtectionArg> for Protection {
    fn from(p: ProtectionArg) -> Self {
        match p {
            ProtectionArg::Encrypt => Protection::Encrypt,
            ProtectionArg::Sign => Protection::Sign,
            ProtectionArg::None => Protection::None,
        }
    }
}

fn domain(given: Option<u16>) -> anyhow::Result<u16> {
    if let Some(d) = given {
        return Ok(d);
    }
    let vars: std::collections::HashMap<String, String> = std::env::vars().collect();
    Ok(crate::ros_args::RosEnv::from_vars(&vars)?.domain_id)
}

fn now() -> i64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_secs() as i64)
        .unwrap_or(0)
}

pub fn run(args: &KeystoreArgs) -> anyhow::Result<()> {
    match &args.command {
        KeystoreCommand::Create {
            keystore,
            domain: d,
            protection,
        } => {
            let d = domain(*d)?;
            create_keystore(keystore, d, (*protection).into(), now())?;
            crate::cli::out::say!(
                "keystore {} (domain {d}, {}): CA in public/ca.cert.pem, its key in private/ (keep it off the plant network)",
                keystore.display(),
                match protection {
                    ProtectionArg::Encrypt => "discovery and data encrypted",
                    ProtectionArg::Sign => "discovery and data signed, NOT encrypted: readable on the wire, but not forgeable",
                    ProtectionArg::None => "authenticated and access-controlled, but NOT encrypted: bytes in clear on the wire",
                }
            );
        }
        KeystoreCommand::Enclave {
            keystore,
            enclave,
            domain: d,
            publish,
            subscribe,
            call,
            serve,
        } => {
            let d = domain(*d)?;
            let listed = !(publish.is_empty()
                && subscribe.is_empty()
                && call.is_empty()
                && serve.is_empty());
            let rules = if listed {
                Rules::Listed {
                    publish: publish.clone(),
                    subscribe: subscribe.clone(),
                    call: call.clone(),
                    serve: serve.clone(),
                }
            } else {
                Rules::AllowAll
            };
            let dir = create_enclave(keystore, enclave, &rules, d, now())?;
            crate::cli::out::say!(
                "enclave {enclave} in {} (domain {d}, {}): run the node with ROS_SECURITY_KEYSTORE={} ROS_SECURITY_ENABLE=true ROS_SECURITY_STRATEGY=Enforce … --ros-args --enclave {enclave}",
                dir.display(),
                if listed { "the listed topics and services" } else { "every topic and service" },
                keystore.display()
            );
        }
    }
    Ok(())
}
