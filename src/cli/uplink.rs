//! `gearbox_monitor uplink`: a site's gearboxes seen at a central site over Zenoh
//! (`src/uplink`, docs/design.md §Sites). Reads the arguments and the Zenoh configuration file,
//! makes the DDS context from the environment (domain, discovery range, DDS Security), and relays
//! until SIGINT, SIGTERM or SIGHUP; then prints what it relayed as JSON on stdout.

use std::collections::HashMap;
use std::path::PathBuf;

use anyhow::Context;

use super::fleet::{gearbox_fqn, read_fleet};
use super::out::{say, tell};
use crate::ros_args::RosEnv;
use crate::uplink::bridge::{run_local, Uplink};
use crate::uplink::keys::split_fqn;

/// `uplink --site S (--node FQN … | --fleet F) [--zenoh-config F] [--connect E …] [--cfg K:V …]`.
#[derive(Debug, clap::Args)]
pub struct UplinkArgs {
    /// The site's name: the first namespace level of its topics at the centre, and the user
    /// its router's access control knows it by (letters, digits, `_`).
    #[arg(long)]
    pub site: String,
    /// A gearbox monitor to relay, by fully qualified node name, e.g.
    /// /line1/gb01/gearbox_monitor (repeatable).
    #[arg(long = "node")]
    pub nodes: Vec<String>,
    /// Every gearbox of this fleet file (`run --fleet`), beside any --node.
    #[arg(long)]
    pub fleet: Option<PathBuf>,
    /// A Zenoh configuration file (JSON5, as zenohd reads), e.g. config/zenoh/uplink.json5:
    /// mode, endpoints, credentials. Without it, Zenoh's defaults (a peer, scouting by multicast).
    #[arg(long)]
    pub zenoh_config: Option<PathBuf>,
    /// A router to connect to, e.g. tcp/192.0.2.1:7447 (repeatable; replaces the file's).
    #[arg(long)]
    pub connect: Vec<String>,
    /// One setting over the file, as zenohd's `--cfg`: `KEY:VALUE`, VALUE in JSON5, e.g.
    /// 'transport/auth/usrpwd/user:"plant_a"' (repeatable).
    #[arg(long = "cfg")]
    pub cfg: Vec<String>,
}

/// A site name: one ROS name token, so that it is a namespace level and a key chunk.
fn check_site(site: &str) -> anyhow::Result<()> {
    let mut chars = site.chars();
    let first_ok = chars
        .next()
        .is_some_and(|c| c.is_ascii_alphabetic() || c == '_');
    if !first_ok || !chars.all(|c| c.is_ascii_alphanumeric() || c == '_') {
        anyhow::bail!(
            "--site `{site}`: needs letters, digits and `_`, not starting with a digit \
             (it becomes a namespace level and a Zenoh key chunk)"
        );
    }
    Ok(())
}

/// The nodes of `--node` and of the fleet file, in order, each checked.
fn nodes_of(args: &UplinkArgs) -> anyhow::Result<Vec<String>> {
    let mut nodes = args.nodes.clone();
    if let Some(path) = &args.fleet {
        for g in &read_fleet(path)?.gearboxes {
            nodes.push(gearbox_fqn(g)?);
        }
    }
    if nodes.is_empty() {
        anyhow::bail!("no gearbox to relay: give --node /namespace/name or --fleet FLEET.yaml");
    }
    for n in &nodes {
        if split_fqn(n).is_none() {
            anyhow::bail!("--node `{n}`: not a fully qualified node name (/namespace/name)");
        }
    }
    Ok(nodes)
}

/// The Zenoh configuration: the file (or Zenoh's defaults), `--connect`, then each `--cfg`.
fn zenoh_config(args: &UplinkArgs) -> anyhow::Result<zenoh::Config> {
    let mut c = match &args.zenoh_config {
        Some(p) => zenoh::Config::from_file(p)
            .map_err(|e| anyhow::anyhow!("--zenoh-config {}: {e}", p.display()))?,
        None => zenoh::Config::default(),
    };
    if !args.connect.is_empty() {
        let endpoints = serde_json::to_string(&args.connect)?;
        c.insert_json5("connect/endpoints", &endpoints)
            .map_err(|e| anyhow::anyhow!("--connect {}: {e}", args.connect.join(" ")))?;
    }
    for kv in &args.cfg {
        let (k, v) = kv
            .split_once(':')
            .with_context(|| format!("--cfg `{kv}`: needs KEY:VALUE"))?;
        c.insert_json5(k, v)
            .map_err(|e| anyhow::anyhow!("--cfg `{kv}`: {e}"))?;
    }
    Ok(c)
}

pub fn run(args: &UplinkArgs) -> anyhow::Result<()> {
    check_site(&args.site)?;
    let nodes = nodes_of(args)?;
    let config = zenoh_config(args)?;
    let env: HashMap<String, String> = std::env::vars().collect();
    let ros_env = RosEnv::from_vars(&env).context("the ROS environment")?;
    let security = crate::security::SecurityRequest::from_vars(&env, None)?;
    let security = crate::security::resolve(&security, cfg!(feature = "security"))?;
    let ctx = crate::host::context_for(&ros_env, &security)?;
    let uplink = Uplink {
        site: args.site.clone(),
        domain: ros_env.domain_id,
        nodes,
    };
    let rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .context("starting the tokio runtime")?;
    let stop = rt.block_on(async { super::process::stop_signal() })?;
    let n = uplink.nodes.len();
    let counts = run_local(
        &uplink,
        &ctx,
        config,
        &rt,
        |zid| {
            tell!(
                "gearbox_uplink: ready: {n} gearbox(es) of site {} on Zenoh as {zid}",
                uplink.site
            )
        },
        async {
            let sig = stop.await;
            tell!("gearbox_uplink: {sig}: stopping");
        },
    )?;
    say!("{}", serde_json::to_string(&counts)?);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_site_name_is_one_name_token() {
        assert!(check_site("plant_a").is_ok());
        assert!(check_site("_x1").is_ok());
        for bad in ["", "1plant", "plant/a", "plant-a", "pl*", "@adv"] {
            let e = check_site(bad).unwrap_err().to_string();
            assert!(e.contains(&format!("`{bad}`")), "{e}");
        }
    }
}
